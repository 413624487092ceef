// Scene loading and validation. Every failure is a SceneError with one line:
// "FILE: JSON_PATH: expected WHAT, got WHAT", JSON_PATH being a JSON pointer
// (RFC 6901) into the file, "/" for the document itself. The loader must survive
// any input (it is fuzzed): JSON is parsed through a SAX handler that builds the
// document itself, so that a number overflowing a double is reported at its path and
// a duplicate key is caught, and nothing here lets a nlohmann exception escape.
#include "core/scene.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string_view>
#include <utility>

#include "core/run_files.h"
#include "core/text.h"
#include "core/timing.h"

namespace clothcmp {

namespace {

using nlohmann::json;

// A grid of more points than this is refused before anything is allocated.
constexpr long long kMaxGridPoints = 1LL << 24;
// Scenes are shallow; refusing deep nesting keeps every later pass bounded.
constexpr std::size_t kMaxNesting = 64;
// Shown strings and tokens are cut to this many bytes.
constexpr std::size_t kMaxShown = 40;

// Messages are one line whatever the file name or the keys contain.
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

// RFC 6901: "~" and "/" inside a key are escaped.
std::string pointer_token(std::string_view key) {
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

// What a value is, for the "got" half of a message; short and never recursive.
std::string describe(const json& value) {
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
          out += describe(value[i]);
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
  explicit DocumentBuilder(json& root) : root_(root) {}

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

  void set_text(std::string_view text) { text_ = text; }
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
    if (stack_.size() >= kMaxNesting) {
      return refuse(current_path(), "at most " + std::to_string(kMaxNesting) + " nested levels",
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
        path += pointer_token(frame.key);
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
  std::vector<Frame> stack_;
  std::string error_path_;
  std::string error_expected_;
  std::string error_got_;
};

// Allowed values of a real number: lo < x or lo <= x, x < hi or x <= hi.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Range any() { return {}; }
  static Range above(double lo) { return {lo, Range{}.hi, true, false}; }
  static Range at_least(double lo) { return {lo, Range{}.hi, false, false}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }

  bool contains(double x) const {
    if (!std::isfinite(x)) return false;
    const bool low_ok = lo_open ? x > lo : x >= lo;
    const bool high_ok = hi_open ? x < hi : x <= hi;
    return low_ok && high_ok;
  }

  std::string text() const {
    const bool bounded_low = std::isfinite(lo);
    const bool bounded_high = std::isfinite(hi);
    if (bounded_low && bounded_high) {
      return std::string("a number in ") + (lo_open ? "(" : "[") + format_double(lo) + ", " +
             format_double(hi) + (hi_open ? ")" : "]");
    }
    if (bounded_low) return std::string("a number ") + (lo_open ? "> " : ">= ") + format_double(lo);
    if (bounded_high)
      return std::string("a number ") + (hi_open ? "< " : "<= ") + format_double(hi);
    return "a finite number";
  }
};

std::string integer_range_text(long long lo, long long hi) {
  if (hi >= INT_MAX) return "an integer >= " + std::to_string(lo);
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

// Reads typed values out of the document, failing with a SceneError that names the
// file and the JSON path.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}
  const std::string& source() const { return source_; }

  [[noreturn]] void fail(std::string_view path, std::string_view expected,
                         std::string_view got) const {
    fail_with(path, "expected " + std::string(expected) + ", got " + std::string(got));
  }

  [[noreturn]] void fail_with(std::string_view path, std::string_view message) const {
    const std::string where = path.empty() ? "/" : std::string(path);
    throw SceneError(one_line(source_ + ": " + where + ": " + std::string(message)));
  }

  double number(const json& value, const std::string& path, Range range) const {
    if (!value.is_number()) fail(path, range.text(), describe(value));
    const double x = value.get<double>();
    if (!range.contains(x)) fail(path, range.text(), describe(value));
    return x;
  }

  // JSON does not tell 50 from 50.0: a number with no fractional part is an integer.
  long long integer(const json& value, const std::string& path, long long lo, long long hi) const {
    const std::string expected = integer_range_text(lo, hi);
    if (value.is_number_unsigned()) {
      const auto n = value.get<json::number_unsigned_t>();
      if (n <= static_cast<json::number_unsigned_t>(LLONG_MAX) && static_cast<long long>(n) >= lo &&
          static_cast<long long>(n) <= hi) {
        return static_cast<long long>(n);
      }
    } else if (value.is_number_integer()) {
      const auto n = value.get<json::number_integer_t>();
      if (n >= lo && n <= hi) return n;
    } else if (value.is_number_float()) {
      const double x = value.get<double>();
      if (std::isfinite(x) && x == std::floor(x) && x >= static_cast<double>(lo) &&
          x <= static_cast<double>(hi)) {
        return static_cast<long long>(x);
      }
    }
    fail(path, expected, describe(value));
  }

  bool boolean(const json& value, const std::string& path) const {
    if (!value.is_boolean()) fail(path, "true or false", describe(value));
    return value.get<bool>();
  }

  Vec3 vec3(const json& value, const std::string& path) const {
    if (!value.is_array() || value.size() != 3) {
      fail(path, "an array of 3 numbers", describe(value));
    }
    Vec3 out;
    for (int i = 0; i < 3; ++i) {
      out[i] =
          number(value[static_cast<std::size_t>(i)], path + "/" + std::to_string(i), Range::any());
    }
    return out;
  }

  std::size_t choice(const json& value, const std::string& path,
                     std::span<const std::string_view> choices) const {
    if (value.is_string()) {
      const auto& text = value.get_ref<const std::string&>();
      for (std::size_t i = 0; i < choices.size(); ++i) {
        if (text == choices[i]) return i;
      }
    }
    fail(path, choice_text(choices), describe(value));
  }

  // Checks that `value` is an object whose keys are all in `known`.
  void object(const json& value, const std::string& path,
              std::span<const std::string_view> known) const {
    if (!value.is_object()) fail(path, "an object", describe(value));
    for (auto it = value.begin(); it != value.end(); ++it) {
      const std::string& key = it.key();
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      const std::string best = closest_name(key, known);
      const std::string key_path = path + "/" + pointer_token(key);
      if (!best.empty()) fail_with(key_path, "unknown key; did you mean \"" + best + "\"?");
      fail_with(key_path, "unknown key; expected " + choice_text(known));
    }
  }

 private:
  std::string source_;
};

// One JSON object of the scene: its keys checked on construction, then read key by key.
// A key that is absent leaves the default in place.
class Section {
 public:
  Section(const Reader& reader, const json& value, std::string path,
          std::span<const std::string_view> known)
      : reader_(reader), value_(value), path_(std::move(path)) {
    reader_.object(value_, path_, known);
  }

  const json* find(std::string_view key) const {
    const auto it = value_.find(std::string(key));
    return it == value_.end() ? nullptr : &*it;
  }
  std::string path_of(std::string_view key) const { return path_ + "/" + pointer_token(key); }
  const std::string& path() const { return path_; }
  const Reader& reader() const { return reader_; }

  // A key that must be present.
  const json& require(std::string_view key, std::string_view expected) const {
    const json* value = find(key);
    if (value == nullptr) reader_.fail(path_of(key), expected, "nothing (the key is missing)");
    return *value;
  }

  void read(std::string_view key, double& out, Range range) const {
    if (const json* value = find(key)) out = reader_.number(*value, path_of(key), range);
  }
  void read(std::string_view key, int& out, long long lo, long long hi) const {
    if (const json* value = find(key)) {
      out = static_cast<int>(reader_.integer(*value, path_of(key), lo, hi));
    }
  }
  void read(std::string_view key, bool& out) const {
    if (const json* value = find(key)) out = reader_.boolean(*value, path_of(key));
  }
  void read(std::string_view key, Vec3& out) const {
    if (const json* value = find(key)) out = reader_.vec3(*value, path_of(key));
  }

 private:
  const Reader& reader_;
  const json& value_;
  std::string path_;
};

constexpr std::string_view kTopKeys[] = {"cloth",   "sphere",     "plane",     "spheres",
                                         "planes",  "simulation", "mycloth",   "bullet",
                                         "compare", "sweep",      "stability", "comment"};
constexpr std::string_view kClothKeys[] = {"width",
                                           "height",
                                           "num_width_points",
                                           "num_height_points",
                                           "thickness",
                                           "orientation",
                                           "density",
                                           "ks",
                                           "damping",
                                           "enable_structural",
                                           "enable_shearing",
                                           "enable_bending",
                                           "pinned",
                                           "initial_velocity"};
constexpr std::string_view kSphereKeys[] = {"origin", "radius", "friction"};
constexpr std::string_view kPlaneKeys[] = {"point", "normal", "friction"};
constexpr std::string_view kSimulationKeys[] = {"frames_per_second", "steps_per_frame", "dt",
                                                "duration", "gravity"};
constexpr std::string_view kMyClothKeys[] = {
    "integrator",    "damping_model", "friction_model", "deformation_cap", "deformation_cap_ratio",
    "bending_scale", "self_collision"};
constexpr std::string_view kIntegrators[] = {"verlet", "symplectic_euler", "implicit_euler",
                                             "xpbd"};
constexpr std::string_view kStepLaws[] = {"per_step", "per_second"};
constexpr std::string_view kBulletKeys[] = {
    "dt",        "substeps_per_frame", "position_iterations", "margin",
    "sdf_voxel", "contact_hardness",   "deformable_mode",     "klst_calibration"};
constexpr std::string_view kDeformableModes[] = {"explicit", "implicit"};
constexpr std::string_view kKlstCalibrations[] = {"fit", "formula"};
constexpr std::string_view kCompareKeys[] = {"frames", "runs", "refine", "regress"};
constexpr std::string_view kRegressKeys[] = {"every_frames",          "state_every_frames",
                                             "short_horizon",         "tight_relative",
                                             "time_tolerance_frames", "picture_channel_tolerance",
                                             "picture_max_outside",   "picture_width",
                                             "picture_height",        "classes"};
constexpr std::string_view kToleranceClasses[] = {"exact", "tight", "measured", "report-only"};
constexpr std::string_view kStabilityKeys[] = {
    "energy_growth", "max_strain",         "overstretch_strain", "max_penetration",
    "escape_margin", "stop_on_tunnelling", "forensic_states",    "check_every_steps"};

const Range kFriction = Range::closed(0.0, 1.0);

void read_pins(const Section& cloth, ClothDef& out) {
  const json* pins = cloth.find("pinned");
  if (pins == nullptr) return;
  const Reader& reader = cloth.reader();
  const std::string path = cloth.path_of("pinned");
  if (!pins->is_array()) reader.fail(path, "an array of [x, y] grid coordinates", describe(*pins));
  out.pinned.clear();
  out.pinned.reserve(pins->size());
  for (std::size_t i = 0; i < pins->size(); ++i) {
    const json& pin = (*pins)[i];
    const std::string pin_path = path + "/" + std::to_string(i);
    if (!pin.is_array() || pin.size() != 2) {
      reader.fail(pin_path, "an [x, y] pair of grid coordinates", describe(pin));
    }
    const long long x = reader.integer(pin[0], pin_path + "/0", 0, out.num_width_points - 1);
    const long long y = reader.integer(pin[1], pin_path + "/1", 0, out.num_height_points - 1);
    out.pinned.push_back({static_cast<int>(x), static_cast<int>(y)});
  }
}

ClothDef read_cloth(const Section& cloth) {
  const Reader& reader = cloth.reader();
  ClothDef out;
  cloth.read("width", out.width, Range::above(0.0));
  cloth.read("height", out.height, Range::above(0.0));
  cloth.read("num_width_points", out.num_width_points, 1, kMaxGridPoints);
  cloth.read("num_height_points", out.num_height_points, 1, kMaxGridPoints);
  const long long points =
      static_cast<long long>(out.num_width_points) * static_cast<long long>(out.num_height_points);
  const std::string grid = std::to_string(out.num_width_points) + " x " +
                           std::to_string(out.num_height_points) + " = " + std::to_string(points);
  if (points < 2) reader.fail(cloth.path(), "at least 2 grid points", grid);
  if (points > kMaxGridPoints) {
    reader.fail(cloth.path(), "at most " + std::to_string(kMaxGridPoints) + " grid points", grid);
  }
  cloth.read("thickness", out.thickness, Range::at_least(0.0));
  if (const json* value = cloth.find("orientation")) {
    out.orientation =
        static_cast<Orientation>(reader.integer(*value, cloth.path_of("orientation"), 0, 1));
  }
  cloth.read("density", out.density, Range::above(0.0));
  cloth.read("ks", out.ks, Range::above(0.0));
  cloth.read("damping", out.damping, Range::closed(0.0, 100.0));
  cloth.read("enable_structural", out.enable_structural);
  cloth.read("enable_shearing", out.enable_shearing);
  cloth.read("enable_bending", out.enable_bending);
  read_pins(cloth, out);
  cloth.read("initial_velocity", out.initial_velocity);

  // Each range may be fine and the product still overflow or underflow.
  const double point_mass = out.width * out.height * out.density / static_cast<double>(points);
  if (!(std::isfinite(point_mass) && point_mass > 0.0)) {
    reader.fail(cloth.path_of("density"),
                "width*height*density/points to be a finite point mass > 0",
                format_double(point_mass) + " kg");
  }
  return out;
}

SphereDef read_sphere(const Section& sphere) {
  const Reader& reader = sphere.reader();
  SphereDef out;
  out.origin =
      reader.vec3(sphere.require("origin", "an array of 3 numbers"), sphere.path_of("origin"));
  out.radius = reader.number(sphere.require("radius", Range::above(0.0).text()),
                             sphere.path_of("radius"), Range::above(0.0));
  out.friction = reader.number(sphere.require("friction", kFriction.text()),
                               sphere.path_of("friction"), kFriction);
  return out;
}

PlaneDef read_plane(const Section& plane) {
  const Reader& reader = plane.reader();
  PlaneDef out;
  out.point = reader.vec3(plane.require("point", "an array of 3 numbers"), plane.path_of("point"));
  const json& normal_value = plane.require("normal", "a non-zero array of 3 numbers");
  const Vec3 normal = reader.vec3(normal_value, plane.path_of("normal"));
  // Scaled by its largest component first, so that neither 1e-200 nor 1e200
  // components underflow or overflow the norm.
  const double largest = normal.cwiseAbs().maxCoeff();
  if (!(largest > 0.0)) {
    reader.fail(plane.path_of("normal"), "a non-zero vector", describe(normal_value));
  }
  out.normal = (normal / largest).normalized();
  out.friction = reader.number(plane.require("friction", kFriction.text()),
                               plane.path_of("friction"), kFriction);
  return out;
}

template <typename Def, typename ReadOne>
void read_collider_list(const Section& top, std::string_view key,
                        std::span<const std::string_view> keys, ReadOne read_one,
                        std::vector<Def>& out) {
  const json* list = top.find(key);
  if (list == nullptr) return;
  const std::string path = top.path_of(key);
  if (!list->is_array()) top.reader().fail(path, "an array of objects", describe(*list));
  for (std::size_t i = 0; i < list->size(); ++i) {
    out.push_back(
        read_one(Section(top.reader(), (*list)[i], path + "/" + std::to_string(i), keys)));
  }
}

// The number of steps of length `dt` in one frame, when they divide it exactly.
int steps_in_frame(const Reader& reader, const std::string& path, double dt,
                   double frame_interval) {
  const int steps = steps_in_interval(frame_interval, dt);
  if (steps == 0) {
    const double ratio = frame_interval / dt;
    reader.fail(path,
                "a step dividing the frame interval " + format_double(frame_interval) +
                    " s into a whole number of steps",
                format_double(dt) + " s (" + format_double(ratio) + " steps)");
  }
  return steps;
}

// Reads a (dt, steps per frame) pair of which either, both (if consistent) or neither
// may be given. Returns the steps per frame, or 0 when neither was given.
int read_step(const Section& section, std::string_view dt_key, std::string_view steps_key,
              double frame_interval, std::optional<double>& dt_out) {
  const Reader& reader = section.reader();
  int steps = 0;
  if (const json* value = section.find(steps_key)) {
    steps = static_cast<int>(reader.integer(*value, section.path_of(steps_key), 1, INT_MAX));
  }
  if (const json* value = section.find(dt_key)) {
    const std::string path = section.path_of(dt_key);
    const double dt = reader.number(*value, path, Range::above(0.0));
    const int dt_steps = steps_in_frame(reader, path, dt, frame_interval);
    if (steps != 0 && dt_steps != steps) {
      reader.fail(path,
                  "the frame interval divided by " + std::string(steps_key) + " (" +
                      std::to_string(steps) + "), " + format_double(frame_interval / steps) + " s",
                  format_double(dt) + " s (" + std::to_string(dt_steps) + " steps)");
    }
    dt_out = dt;
    steps = dt_steps;
  }
  return steps;
}

SimulationDef read_simulation(const Section& simulation) {
  const Reader& reader = simulation.reader();
  SimulationDef out;
  simulation.read("frames_per_second", out.frames_per_second, Range::above(0.0));
  const double frame_interval = 1.0 / out.frames_per_second;
  if (!std::isfinite(frame_interval)) {
    reader.fail(simulation.path_of("frames_per_second"),
                "a number > 0 with a finite frame interval", format_double(out.frames_per_second));
  }
  simulation.read("duration", out.duration, Range::above(0.0));
  const double frames = out.duration * out.frames_per_second;
  if (!(frames >= 0.5 && frames < static_cast<double>(INT_MAX))) {
    reader.fail(simulation.path_of("duration"),
                "a duration of between 1 and " + std::to_string(INT_MAX) + " frames at " +
                    format_double(out.frames_per_second) + " frames per second",
                format_double(out.duration) + " s (" + format_double(frames) + " frames)");
  }
  if (const int steps = read_step(simulation, "dt", "steps_per_frame", frame_interval, out.dt)) {
    out.steps_per_frame = steps;
  }
  simulation.read("gravity", out.gravity);
  return out;
}

MyClothDef read_mycloth(const Section& mycloth) {
  MyClothDef out;
  if (const json* value = mycloth.find("integrator")) {
    out.integrator = static_cast<Integrator>(
        mycloth.reader().choice(*value, mycloth.path_of("integrator"), kIntegrators));
  }
  if (const json* value = mycloth.find("damping_model")) {
    out.damping_model = static_cast<StepLaw>(
        mycloth.reader().choice(*value, mycloth.path_of("damping_model"), kStepLaws));
  }
  if (const json* value = mycloth.find("friction_model")) {
    out.friction_model = static_cast<StepLaw>(
        mycloth.reader().choice(*value, mycloth.path_of("friction_model"), kStepLaws));
  }
  mycloth.read("deformation_cap", out.deformation_cap);
  mycloth.read("deformation_cap_ratio", out.deformation_cap_ratio, Range::above(1.0));
  mycloth.read("bending_scale", out.bending_scale, Range::at_least(0.0));
  mycloth.read("self_collision", out.self_collision);
  return out;
}

BulletDef read_bullet(const Section& bullet, double frame_interval) {
  BulletDef out;
  // Either of dt and substeps fixes the other: both are filled in when one is given.
  if (const int substeps = read_step(bullet, "dt", "substeps_per_frame", frame_interval, out.dt)) {
    out.substeps_per_frame = substeps;
    if (!out.dt) out.dt = frame_interval / substeps;
  }
  bullet.read("position_iterations", out.position_iterations, 1, INT_MAX);
  bullet.read("margin", out.margin, Range::at_least(0.0));
  bullet.read("sdf_voxel", out.sdf_voxel, Range::above(0.0));
  bullet.read("contact_hardness", out.contact_hardness, Range::closed(0.0, 1.0));
  if (const json* value = bullet.find("deformable_mode")) {
    const std::size_t mode =
        bullet.reader().choice(*value, bullet.path_of("deformable_mode"), kDeformableModes);
    out.deformable_mode = mode == 0 ? DeformableMode::explicit_ : DeformableMode::implicit;
  }
  if (const json* value = bullet.find("klst_calibration")) {
    const std::size_t mode =
        bullet.reader().choice(*value, bullet.path_of("klst_calibration"), kKlstCalibrations);
    out.klst_calibration = mode == 0 ? KlstCalibration::fit : KlstCalibration::formula;
  }
  return out;
}

// The runs compared, each a RunSpec (core/run_spec.h). Solver names and options are
// checked when the runs are resolved against the solver registry.
void read_runs(const Section& compare, CompareDef& out) {
  const json* runs = compare.find("runs");
  if (runs == nullptr) return;
  const std::string path = compare.path_of("runs");
  if (!runs->is_array() || runs->empty()) {
    compare.reader().fail(path, "a non-empty array of runs", describe(*runs));
  }
  for (std::size_t i = 0; i < runs->size(); ++i) {
    const std::string run_path = path + "/" + std::to_string(i);
    try {
      out.runs.push_back(
          run_spec_from_json((*runs)[i], compare.reader().source() + ": " + run_path));
    } catch (const BadInput& error) {
      throw SceneError(one_line(error.what()));
    }
  }
}

// A figure name of a baseline: one of the known figures, alone or after "LABEL/".
bool known_figure(std::string_view key) {
  const std::size_t slash = key.rfind('/');
  const std::string_view figure = slash == std::string_view::npos ? key : key.substr(slash + 1);
  if (slash == 0) return false;
  for (const auto& list : {std::span<const std::string_view>(kRunFigures),
                           std::span<const std::string_view>(kPairFigures),
                           std::span<const std::string_view>(kWholeRunFigures)}) {
    if (std::find(list.begin(), list.end(), figure) != list.end()) return true;
  }
  return false;
}

RegressDef read_regress(const Section& regress) {
  RegressDef out;
  regress.read("every_frames", out.every_frames, 0, 1000000);
  regress.read("state_every_frames", out.state_every_frames, 0, 1000000);
  regress.read("short_horizon", out.short_horizon, Range::at_least(0.0));
  regress.read("tight_relative", out.tight_relative, Range::closed(0.0, 1.0));
  regress.read("time_tolerance_frames", out.time_tolerance_frames, Range::closed(0.0, 1000.0));
  regress.read("picture_channel_tolerance", out.picture_channel_tolerance, 0, 255);
  regress.read("picture_max_outside", out.picture_max_outside, Range::closed(0.0, 1.0));
  regress.read("picture_width", out.picture_width, 16, 4096);
  regress.read("picture_height", out.picture_height, 16, 4096);
  if (const json* classes = regress.find("classes")) {
    const std::string path = regress.path_of("classes");
    if (!classes->is_object()) regress.reader().fail(path, "an object", describe(*classes));
    for (auto it = classes->begin(); it != classes->end(); ++it) {
      const std::string key_path = path + "/" + pointer_token(it.key());
      if (!known_figure(it.key())) {
        regress.reader().fail(key_path, "a figure name (FIGURE or LABEL/FIGURE, docs/regress.md)",
                              "\"" + it.key() + "\"");
      }
      const std::size_t chosen = regress.reader().choice(*it, key_path, kToleranceClasses);
      out.classes.emplace_back(it.key(), static_cast<ToleranceClass>(chosen));
    }
  }
  return out;
}

// The comparison's settings: the frames pictured, the runs compared, regress's settings.
CompareDef read_compare(const Section& compare) {
  CompareDef out;
  read_runs(compare, out);
  compare.read("refine", out.refine, 0, kMaxRefineLevels);
  if (const json* regress = compare.find("regress")) {
    out.regress =
        read_regress(Section(compare.reader(), *regress, compare.path_of("regress"), kRegressKeys));
  }
  const json* frames = compare.find("frames");
  if (frames == nullptr) return out;
  const std::string path = compare.path_of("frames");
  if (!frames->is_array()) {
    compare.reader().fail(path, "an array of frame numbers", describe(*frames));
  }
  for (std::size_t i = 0; i < frames->size(); ++i) {
    out.picture_frames.push_back(
        compare.reader().integer((*frames)[i], path + "/" + std::to_string(i), 0, INT_MAX));
  }
  return out;
}

StabilityDef read_stability(const Section& stability) {
  StabilityDef out;
  stability.read("energy_growth", out.energy_growth, Range::above(0.0));
  stability.read("max_strain", out.max_strain, Range::above(0.0));
  stability.read("overstretch_strain", out.overstretch_strain, Range::above(0.0));
  if (stability.find("max_penetration") != nullptr) {
    double depth = 0.0;
    stability.read("max_penetration", depth, Range::above(0.0));
    out.max_penetration = depth;
  }
  stability.read("escape_margin", out.escape_margin, Range::above(0.0));
  stability.read("stop_on_tunnelling", out.stop_on_tunnelling);
  stability.read("forensic_states", out.forensic_states, 1, 10000);
  stability.read("check_every_steps", out.check_every_steps, 0, INT_MAX);
  return out;
}

SceneDef read_scene(const Reader& reader, const json& document) {
  const Section top(reader, document, "", kTopKeys);
  SceneDef scene;
  const json* cloth = top.find("cloth");
  if (cloth == nullptr) {
    reader.fail("/cloth", "a \"cloth\" object (every scene has one)",
                "nothing (the key is missing)");
  }
  scene.cloth = read_cloth(Section(reader, *cloth, "/cloth", kClothKeys));

  // CS184's single collider comes first, then our lists.
  if (const json* sphere = top.find("sphere")) {
    scene.spheres.push_back(read_sphere(Section(reader, *sphere, "/sphere", kSphereKeys)));
  }
  read_collider_list(top, "spheres", kSphereKeys, read_sphere, scene.spheres);
  if (const json* plane = top.find("plane")) {
    scene.planes.push_back(read_plane(Section(reader, *plane, "/plane", kPlaneKeys)));
  }
  read_collider_list(top, "planes", kPlaneKeys, read_plane, scene.planes);

  if (const json* simulation = top.find("simulation")) {
    scene.simulation =
        read_simulation(Section(reader, *simulation, "/simulation", kSimulationKeys));
  }
  if (const json* mycloth = top.find("mycloth")) {
    scene.mycloth = read_mycloth(Section(reader, *mycloth, "/mycloth", kMyClothKeys));
  }
  if (const json* bullet = top.find("bullet")) {
    scene.bullet =
        read_bullet(Section(reader, *bullet, "/bullet", kBulletKeys), scene.frame_interval());
  }
  if (const json* compare = top.find("compare")) {
    scene.compare = read_compare(Section(reader, *compare, "/compare", kCompareKeys));
  }
  if (const json* stability = top.find("stability")) {
    scene.stability = read_stability(Section(reader, *stability, "/stability", kStabilityKeys));
  }
  if (const json* comment = top.find("comment")) {
    if (!comment->is_string()) reader.fail("/comment", "a string", describe(*comment));
    scene.comment = comment->get<std::string>();
  }
  return scene;
}

}  // namespace

const char* integrator_name(Integrator integrator) {
  return kIntegrators[static_cast<std::size_t>(integrator)].data();
}

const char* step_law_name(StepLaw law) { return kStepLaws[static_cast<std::size_t>(law)].data(); }

std::vector<std::string> scene_files(const std::vector<std::string>& paths,
                                     const std::string& command) {
  std::vector<std::string> files;
  for (const std::string& path : paths) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
      std::vector<std::string> found;
      for (const auto& entry : std::filesystem::directory_iterator(path, error)) {
        if (entry.path().extension() == ".json") found.push_back(entry.path().string());
      }
      if (error) throw BadInput(path + ": cannot list: " + error.message());
      if (found.empty()) throw BadInput(path + ": expected scene files (*.json), found none");
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else {
      files.push_back(path);
    }
  }
  if (files.empty()) throw BadInput(command + ": expected at least one scene");
  return files;
}

const char* tolerance_class_name(ToleranceClass tolerance) {
  return kToleranceClasses[static_cast<std::size_t>(tolerance)].data();
}

int SceneDef::frame_count() const {
  return static_cast<int>(std::llround(simulation.duration * simulation.frames_per_second));
}

SceneDef parse_scene(const std::string& json_text, const std::string& source) {
  const Reader reader(source.empty() ? "<scene>" : source);
  // nlohmann stops at a NUL byte as if the text ended there; no valid JSON holds one.
  if (const auto nul = json_text.find('\0'); nul != std::string::npos) {
    reader.fail("/", "valid JSON", "a NUL byte at " + text_position(json_text, nul));
  }
  try {
    json document;
    DocumentBuilder builder(document);
    builder.set_text(json_text);
    const bool ok = json::sax_parse(json_text, &builder, json::input_format_t::json,
                                    /*strict=*/true, /*ignore_comments=*/false);
    if (!ok || builder.failed()) {
      if (!builder.failed()) reader.fail("/", "valid JSON", "text it could not parse");
      reader.fail(builder.error_path(), builder.error_expected(), builder.error_got());
    }
    SceneDef scene = read_scene(reader, document);
    scene.source = source;
    scene.text = json_text;
    return scene;
  } catch (const json::exception& error) {
    // Not expected: every access above checks types first. Still bad input, not a crash.
    reader.fail("/", "a scene the loader can read",
                "an internal JSON error: " + std::string(error.what()));
  }
}

SceneDef load_scene(const std::string& path) {
  const auto close = [](std::FILE* file) { std::fclose(file); };
  const std::unique_ptr<std::FILE, decltype(close)> file(std::fopen(path.c_str(), "rb"), close);
  if (!file) throw SceneError(one_line(path + ": cannot open: " + std::strerror(errno)));
  std::string text;
  char buffer[1 << 16];
  std::size_t count = 0;
  while ((count = std::fread(buffer, 1, sizeof buffer, file.get())) > 0) text.append(buffer, count);
  if (std::ferror(file.get())) {
    throw SceneError(one_line(path + ": cannot read: " + std::strerror(errno)));
  }
  return parse_scene(text, path);
}

}  // namespace clothcmp
