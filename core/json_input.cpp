// Typed reading of JSON input. Nothing here lets a nlohmann exception escape from a
// typed read: every access checks the type first.
#include "core/json_input.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "core/run_files.h"

namespace clothcmp {

namespace {

using nlohmann::json;

// Shown strings and tokens are cut to this many bytes.
constexpr std::size_t kMaxShown = 40;

// Cuts text to at most kMaxShown bytes without splitting a UTF-8 sequence.
std::string shorten(std::string_view text) {
  if (text.size() <= kMaxShown) return std::string(text);
  std::size_t end = kMaxShown;
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  return std::string(text.substr(0, end)) + "...";
}

std::string in_quotes(std::string_view text) {
  std::string out = "\"";
  out += shorten(text);
  out += '"';
  return out;
}

// A JSON pointer as a dotted field name: "/failure/step" -> "failure.step".
std::string dotted(std::string_view pointer) {
  std::string out;
  for (std::size_t i = 0; i < pointer.size(); ++i) {
    const char c = pointer[i];
    if (c == '/') {
      if (i > 0) out += '.';
    } else if (c == '~' && i + 1 < pointer.size()) {
      out += pointer[++i] == '1' ? '/' : '~';
    } else {
      out += c;
    }
  }
  return out;
}

// What an integer read expected. An upper bound of INT_MAX or more is a limit of the
// type, not of the meaning, and goes unsaid unless the value is beyond it.
std::string integer_range_text(long long lo, long long hi, bool value_above) {
  if (hi >= INT_MAX && !value_above) return "an integer >= " + std::to_string(lo);
  return "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

std::string choice_text(std::span<const std::string_view> choices) {
  std::string out = choices.size() == 1 ? "" : "one of ";
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) out += ", ";
    out += '"';
    out += choices[i];
    out += '"';
  }
  return out;
}

// The integer a JSON number stands for, when it is one within [lo, hi]; a whole number
// written with a fraction or an exponent (50.0, 5e1) only when `whole_numbers` is set.
bool integer_value(const json& value, long long lo, long long hi, bool whole_numbers,
                   long long& out) {
  if (value.is_number_unsigned()) {
    const auto n = value.get<json::number_unsigned_t>();
    if (n > static_cast<json::number_unsigned_t>(LLONG_MAX)) return false;
    out = static_cast<long long>(n);
  } else if (value.is_number_integer()) {
    out = value.get<json::number_integer_t>();
  } else if (value.is_number_float() && whole_numbers) {
    const double x = value.get<double>();
    if (!(std::isfinite(x) && x == std::floor(x) && x >= static_cast<double>(lo) &&
          x <= static_cast<double>(hi))) {
      return false;
    }
    out = static_cast<long long>(x);
  } else {
    return false;
  }
  return out >= lo && out <= hi;
}

// A byte offset (from 0) as "line L, column C (byte B)", lines and columns from 1.
std::string text_position(std::string_view text, std::size_t byte) {
  byte = std::min(byte, text.size());
  std::size_t line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < byte; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(byte - line_start + 1) +
         " (byte " + std::to_string(byte) + ")";
}

// nlohmann's SAX interface, building the document like json::parse does, plus:
// duplicate keys are refused, nesting is bounded, and an error remembers the JSON
// path of the value being read.
class DocumentBuilder {
 public:
  DocumentBuilder(json& root, std::string_view text, std::size_t max_nesting)
      : root_(root), text_(text), max_nesting_(max_nesting) {}

  bool null() { return put(json(nullptr)); }
  bool boolean(bool value) { return put(json(value)); }
  bool number_integer(json::number_integer_t value) { return put(json(value)); }
  bool number_unsigned(json::number_unsigned_t value) { return put(json(value)); }
  bool number_float(json::number_float_t value, const json::string_t&) { return put(json(value)); }
  bool string(json::string_t& value) { return put(json(std::move(value))); }
  bool binary(json::binary_t&) { return refuse("/", "JSON text", "binary data"); }
  bool start_object(std::size_t) { return open(json::object()); }
  bool start_array(std::size_t) { return open(json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  bool key(json::string_t& name) {
    Frame& frame = stack_.back();
    if (frame.value->contains(name)) {
      frame.key = std::move(name);
      return refuse(current_path(), "each key once in an object",
                    "a second " + in_quotes(frame.key));
    }
    frame.key = std::move(name);
    return true;
  }

  bool parse_error(std::size_t position, const std::string& last_token,
                   const json::exception& error) {
    if (error.id == 406) {  // number overflow: a literal too large for a double
      return refuse(current_path(), "a finite number",
                    shorten(last_token) + " (beyond the range of a double)");
    }
    // nlohmann's text is "[json.exception.parse_error.N] parse error at line L, column C:
    // DETAIL"; keep DETAIL and give the position ourselves.
    std::string_view detail = error.what();
    if (const auto at = detail.find("column "); at != std::string_view::npos) {
      if (const auto colon = detail.find(": ", at); colon != std::string_view::npos) {
        detail.remove_prefix(colon + 2);
      }
    }
    // `position` counts the bytes read, the offending one included.
    const std::size_t offset = position > 0 ? position - 1 : 0;
    return refuse("/", "valid JSON",
                  "an error at " + text_position(text_, offset) + ": " + std::string(detail));
  }

  bool failed() const { return !error_path_.empty(); }
  const std::string& error_path() const { return error_path_; }
  const std::string& error_expected() const { return error_expected_; }
  const std::string& error_got() const { return error_got_; }

 private:
  struct Frame {
    json* value;
    std::string key;  // objects: the key whose value is being read
  };

  // Inserts a value where the parser is and returns it (the root when nothing is open).
  json* place(json&& value) {
    if (stack_.empty()) {
      root_ = std::move(value);
      return &root_;
    }
    Frame& frame = stack_.back();
    if (frame.value->is_object()) {
      json& slot = (*frame.value)[frame.key];
      slot = std::move(value);
      return &slot;
    }
    frame.value->push_back(std::move(value));
    return &frame.value->back();
  }

  bool put(json&& value) {
    place(std::move(value));
    return true;
  }

  bool open(json&& container) {
    if (stack_.size() >= max_nesting_) {
      return refuse(current_path(), "at most " + std::to_string(max_nesting_) + " nested levels",
                    "deeper nesting");
    }
    json* value = place(std::move(container));
    stack_.push_back(Frame{value, {}});
    return true;
  }

  bool close() {
    stack_.pop_back();
    return true;
  }

  // The path of the value about to be read: the open containers and, innermost, the
  // current key or the next array index.
  std::string current_path() const {
    std::string path;
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      const Frame& frame = stack_[i];
      path += '/';
      if (frame.value->is_object()) {
        path += json_pointer_token(frame.key);
      } else {
        const bool innermost = i + 1 == stack_.size();
        const std::size_t size = frame.value->size();
        path += std::to_string(innermost ? size : size - 1);
      }
    }
    return path.empty() ? "/" : path;
  }

  bool refuse(std::string path, std::string expected, std::string got) {
    error_path_ = std::move(path);
    error_expected_ = std::move(expected);
    error_got_ = std::move(got);
    return false;
  }

  json& root_;
  std::string_view text_;
  std::size_t max_nesting_;
  std::vector<Frame> stack_;
  std::string error_path_;
  std::string error_expected_;
  std::string error_got_;
};

}  // namespace

// ---- NumberRange ----

bool NumberRange::contains(double x) const {
  if (!std::isfinite(x)) return false;
  const bool low_ok = lo_open ? x > lo : x >= lo;
  const bool high_ok = hi_open ? x < hi : x <= hi;
  return low_ok && high_ok;
}

std::string NumberRange::text() const {
  const bool bounded_low = std::isfinite(lo);
  const bool bounded_high = std::isfinite(hi);
  if (bounded_low && bounded_high) {
    return std::string("a number in ") + (lo_open ? "(" : "[") + format_double(lo) + ", " +
           format_double(hi) + (hi_open ? ")" : "]");
  }
  if (bounded_low) return std::string("a number ") + (lo_open ? "> " : ">= ") + format_double(lo);
  if (bounded_high) return std::string("a number ") + (hi_open ? "< " : "<= ") + format_double(hi);
  return "a finite number";
}

// ---- JsonInput ----

JsonInput::JsonInput(std::string source, JsonInputOptions options)
    : source_(std::move(source)), options_(options) {}

std::string JsonInput::where(std::string_view path) const {
  if (path.empty() || path == "/") return "/";
  if (options_.paths == PathStyle::field) return "field \"" + dotted(path) + "\"";
  return std::string(path);
}

void JsonInput::fail(std::string_view path, std::string_view expected, std::string_view got) const {
  fail_with(path, "expected " + std::string(expected) + ", got " + std::string(got));
}

void JsonInput::fail_with(std::string_view path, std::string_view message) const {
  const std::string text = one_line(source_ + ": " + where(path) + ": " + std::string(message));
  if (options_.raise != nullptr) options_.raise(text);
  throw BadInput(text);
}

void JsonInput::missing(std::string_view path, std::string_view expected) const {
  if (options_.paths == PathStyle::field) {
    fail_with(path, "missing (expected " + std::string(expected) + ")");
  }
  fail(path, expected, "nothing (the key is missing)");
}

double JsonInput::number(const json& value, const std::string& path, NumberRange range) const {
  if (!value.is_number()) fail(path, range.text(), describe_json(value));
  const double x = value.get<double>();
  if (!range.contains(x)) fail(path, range.text(), describe_json(value));
  return x;
}

long long JsonInput::integer(const json& value, const std::string& path, long long lo,
                             long long hi) const {
  long long out = 0;
  if (!integer_value(value, lo, hi, options_.whole_numbers_are_integers, out)) {
    const bool above = value.is_number() && value.get<double>() > static_cast<double>(hi);
    fail(path, integer_range_text(lo, hi, above), describe_json(value));
  }
  return out;
}

bool JsonInput::boolean(const json& value, const std::string& path) const {
  if (!value.is_boolean()) fail(path, "true or false", describe_json(value));
  return value.get<bool>();
}

const std::string& JsonInput::text(const json& value, const std::string& path) const {
  if (!value.is_string()) fail(path, "a string", describe_json(value));
  return value.get_ref<const std::string&>();
}

Vec3 JsonInput::vec3(const json& value, const std::string& path) const {
  if (!value.is_array() || value.size() != 3) {
    fail(path, "an array of 3 numbers", describe_json(value));
  }
  Vec3 out;
  for (int i = 0; i < 3; ++i) {
    out[i] = number(value[static_cast<std::size_t>(i)], path + "/" + std::to_string(i),
                    NumberRange::any());
  }
  return out;
}

std::size_t JsonInput::choice(const json& value, const std::string& path,
                              std::span<const std::string_view> choices) const {
  if (value.is_string()) {
    const auto& text = value.get_ref<const std::string&>();
    for (std::size_t i = 0; i < choices.size(); ++i) {
      if (text == choices[i]) return i;
    }
  }
  fail(path, choice_text(choices), describe_json(value));
}

const json& JsonInput::array(const json& value, const std::string& path,
                             std::size_t max_size) const {
  if (!value.is_array() || value.size() > max_size) {
    fail(path, "an array of at most " + std::to_string(max_size) + " elements",
         describe_json(value));
  }
  return value;
}

void JsonInput::object(const json& value, const std::string& path,
                       std::span<const std::string_view> known) const {
  if (!value.is_object()) fail(path, "an object", describe_json(value));
  if (known.empty()) return;
  for (auto it = value.begin(); it != value.end(); ++it) {
    const std::string& key = it.key();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    const std::string best = closest_name(key, known);
    const std::string key_path = path + "/" + json_pointer_token(key);
    if (!best.empty()) fail_with(key_path, "unknown key; did you mean \"" + best + "\"?");
    fail_with(key_path, "unknown key; expected " + choice_text(known));
  }
}

// ---- JsonObject ----

JsonObject::JsonObject(const JsonInput& input, const json& value, std::string path,
                       std::span<const std::string_view> known)
    : input_(input), value_(value), path_(std::move(path)) {
  input_.object(value_, path_, known);
}

std::string JsonObject::path_of(std::string_view key) const {
  return path_ + "/" + json_pointer_token(key);
}

const json* JsonObject::find(std::string_view key) const {
  const auto it = value_.find(std::string(key));
  return it == value_.end() ? nullptr : &*it;
}

const json& JsonObject::require(std::string_view key, std::string_view expected) const {
  const json* value = find(key);
  if (value == nullptr) input_.missing(path_of(key), expected);
  return *value;
}

double JsonObject::number(std::string_view key, NumberRange range) const {
  return input_.number(require(key, range.text()), path_of(key), range);
}

double JsonObject::number_or_null(std::string_view key) const {
  const json& value = require(key, "a number or null");
  if (value.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!value.is_number()) input_.fail(path_of(key), "a number or null", describe_json(value));
  return value.get<double>();
}

long long JsonObject::integer(std::string_view key, long long lo, long long hi) const {
  return input_.integer(require(key, "an integer"), path_of(key), lo, hi);
}

bool JsonObject::boolean(std::string_view key) const {
  return input_.boolean(require(key, "true or false"), path_of(key));
}

std::string JsonObject::text(std::string_view key) const {
  return input_.text(require(key, "a string"), path_of(key));
}

const json& JsonObject::array(std::string_view key, std::size_t max_size) const {
  return input_.array(require(key, "an array"), path_of(key), max_size);
}

JsonObject JsonObject::object(std::string_view key, std::span<const std::string_view> known) const {
  return JsonObject(input_, require(key, "an object"), path_of(key), known);
}

void JsonObject::read(std::string_view key, double& out, NumberRange range) const {
  if (const json* value = find(key)) out = input_.number(*value, path_of(key), range);
}

void JsonObject::read(std::string_view key, int& out, long long lo, long long hi) const {
  if (const json* value = find(key)) {
    out = static_cast<int>(input_.integer(*value, path_of(key), lo, hi));
  }
}

void JsonObject::read(std::string_view key, bool& out) const {
  if (const json* value = find(key)) out = input_.boolean(*value, path_of(key));
}

void JsonObject::read(std::string_view key, Vec3& out) const {
  if (const json* value = find(key)) out = input_.vec3(*value, path_of(key));
}

// ---- free functions ----

std::string describe_json(const json& value) {
  switch (value.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return value.get<bool>() ? "true" : "false";
    case json::value_t::number_integer:
      return std::to_string(value.get<json::number_integer_t>());
    case json::value_t::number_unsigned:
      return std::to_string(value.get<json::number_unsigned_t>());
    case json::value_t::number_float:
      return format_double(value.get<double>());
    case json::value_t::string:
      return in_quotes(value.get_ref<const std::string&>());
    case json::value_t::array: {
      const bool flat = value.size() <= 4 &&
                        std::none_of(value.begin(), value.end(),
                                     [](const json& element) { return element.is_structured(); });
      if (flat) {
        std::string out = "[";
        for (std::size_t i = 0; i < value.size(); ++i) {
          if (i > 0) out += ", ";
          out += describe_json(value[i]);
        }
        return out + "]";
      }
      return "an array of " + std::to_string(value.size()) +
             (value.size() == 1 ? " element" : " elements");
    }
    case json::value_t::object:
      return value.empty() ? "{}" : "an object";
    case json::value_t::binary:
    case json::value_t::discarded:
      break;
  }
  return "an unexpected value";
}

std::string json_pointer_token(std::string_view key) {
  std::string out;
  for (const char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::string one_line(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (byte < 0x20 || byte == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", byte);
      out += hex;
    } else {
      out += c;
    }
  }
  return out;
}

json parse_json(const std::string& text, const JsonInput& input, std::size_t max_nesting) {
  // nlohmann stops at a NUL byte as if the text ended there; no valid JSON holds one.
  if (const auto nul = text.find('\0'); nul != std::string::npos) {
    input.fail("/", "valid JSON", "a NUL byte at " + text_position(text, nul));
  }
  json document;
  DocumentBuilder builder(document, text, max_nesting);
  const bool ok = json::sax_parse(text, &builder, json::input_format_t::json,
                                  /*strict=*/true, /*ignore_comments=*/false);
  if (!ok || builder.failed()) {
    if (!builder.failed()) input.fail("/", "valid JSON", "text it could not parse");
    input.fail(builder.error_path(), builder.error_expected(), builder.error_got());
  }
  return document;
}

}  // namespace clothcmp
