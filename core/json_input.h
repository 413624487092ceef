#pragma once
// Typed reading of a JSON input file (a scene, a baseline, a run's summary). JsonInput
// knows the file and how its messages name a value; JsonObject reads one object of the
// file key by key. Every failure is one line, "FILE: PATH: expected WHAT, got WHAT",
// thrown as BadInput (or what the options' raise throws). A value shown in a message is
// described by describe_json (its type or a short preview), never dumped whole: a hostile
// value nests deep enough to overflow the stack of a recursive dump.
#include <cstddef>
#include <limits>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>

#include "core/text.h"
#include "core/vec.h"

namespace clothcmp {

// Allowed values of a real number: lo < x or lo <= x, x < hi or x <= hi; never NaN or
// infinite.
struct NumberRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static NumberRange any() { return {}; }
  static NumberRange above(double lo) { return {lo, NumberRange{}.hi, true, false}; }
  static NumberRange at_least(double lo) { return {lo, NumberRange{}.hi, false, false}; }
  static NumberRange closed(double lo, double hi) { return {lo, hi, false, false}; }

  bool contains(double x) const;
  std::string text() const;  // "a number > 0", "a number in [0, 1]", "a finite number"
};

// How a message names where a value is: a JSON pointer (RFC 6901), "/failure/step", or
// a dotted field, field "failure.step".
enum class PathStyle { pointer, field };

struct JsonInputOptions {
  PathStyle paths = PathStyle::pointer;
  // Whether 50.0 reads as the integer 50: JSON does not tell them apart, and a file
  // written by hand may have either. Files the tool writes hold integers as integers.
  bool whole_numbers_are_integers = false;
  // Throws the finished message; nullptr: throw BadInput. Must not return.
  void (*raise)(const std::string& message) = nullptr;
};

// A JSON input file. Paths are JSON pointers ("" or "/" for the document); the options
// decide how messages show them.
class JsonInput {
 public:
  explicit JsonInput(std::string source, JsonInputOptions options = {});
  const std::string& source() const { return source_; }

  // "SOURCE: PATH: expected EXPECTED, got GOT".
  [[noreturn]] void fail(std::string_view path, std::string_view expected,
                         std::string_view got) const;
  // "SOURCE: PATH: MESSAGE".
  [[noreturn]] void fail_with(std::string_view path, std::string_view message) const;
  // A key that must be there is not.
  [[noreturn]] void missing(std::string_view path, std::string_view expected) const;

  double number(const nlohmann::json& value, const std::string& path, NumberRange range) const;
  long long integer(const nlohmann::json& value, const std::string& path, long long lo,
                    long long hi) const;
  bool boolean(const nlohmann::json& value, const std::string& path) const;
  const std::string& text(const nlohmann::json& value, const std::string& path) const;
  Vec3 vec3(const nlohmann::json& value, const std::string& path) const;
  // The index of the string among `choices`.
  std::size_t choice(const nlohmann::json& value, const std::string& path,
                     std::span<const std::string_view> choices) const;
  // An array of at most max_size elements.
  const nlohmann::json& array(const nlohmann::json& value, const std::string& path,
                              std::size_t max_size) const;
  // An object whose keys are all in `known` (an unknown key is refused, with the closest
  // known one as a suggestion); an empty `known` allows any key.
  void object(const nlohmann::json& value, const std::string& path,
              std::span<const std::string_view> known = {}) const;

 private:
  std::string where(std::string_view path) const;

  std::string source_;
  JsonInputOptions options_;
};

// One object of a JSON input at `path`, its keys checked on construction. An optional key
// is read with read(), which leaves the default in place when the key is absent; a key
// that must be there with the reader named after its type.
class JsonObject {
 public:
  JsonObject(const JsonInput& input, const nlohmann::json& value, std::string path,
             std::span<const std::string_view> known = {});

  const JsonInput& input() const { return input_; }
  const nlohmann::json& value() const { return value_; }
  const std::string& path() const { return path_; }
  std::string path_of(std::string_view key) const;
  const nlohmann::json* find(std::string_view key) const;
  bool has(std::string_view key) const { return find(key) != nullptr; }

  // The value of a key that must be there; `expected` is what the message says was.
  const nlohmann::json& require(std::string_view key, std::string_view expected) const;
  double number(std::string_view key, NumberRange range) const;
  // A number, or null (how a file says "no figure") read as NaN.
  double number_or_null(std::string_view key) const;
  long long integer(std::string_view key, long long lo, long long hi) const;
  bool boolean(std::string_view key) const;
  std::string text(std::string_view key) const;
  const nlohmann::json& array(std::string_view key, std::size_t max_size) const;
  JsonObject object(std::string_view key, std::span<const std::string_view> known = {}) const;

  void read(std::string_view key, double& out, NumberRange range) const;
  void read(std::string_view key, int& out, long long lo, long long hi) const;
  void read(std::string_view key, bool& out) const;
  void read(std::string_view key, Vec3& out) const;

 private:
  const JsonInput& input_;
  const nlohmann::json& value_;
  std::string path_;
};

// What a value is, for the "got" half of a message: a scalar as written (a string cut to
// 40 bytes), a flat array of up to 4 scalars in full, else "an array of N elements" or
// "an object". Short, and never recursive.
std::string describe_json(const nlohmann::json& value);

// A key as a JSON pointer token: "~" and "/" escaped (RFC 6901).
std::string json_pointer_token(std::string_view key);

// The text with line breaks and control characters escaped, so that a message stays one
// line whatever the file name or the keys hold.
std::string one_line(std::string_view text);

// Parses `text` for `input`, strictly: a NUL byte, a duplicate key, a number beyond a
// double's range, binary data or more than `max_nesting` nested levels are refused
// through input.fail at their JSON path ("/" with the line and column for text that is
// not JSON). nlohmann reports through the parser's handler; its exceptions are not
// expected here.
nlohmann::json parse_json(const std::string& text, const JsonInput& input, std::size_t max_nesting);

}  // namespace clothcmp
