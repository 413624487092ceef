// core/json_input: typed reading of JSON input. Every failure is one line naming the file
// and the value's JSON path (or dotted field), saying what was expected and what was
// there; a value shown is described short, never dumped.
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <string>

#include "core/json_input.h"

namespace clothcmp {
namespace {

using nlohmann::json;

// The message `read` throws as BadInput ("" when it throws nothing).
template <typename Read>
std::string message_of(Read read) {
  try {
    read();
  } catch (const BadInput& error) {
    return error.what();
  }
  return "";
}

constexpr std::string_view kKeys[] = {"width", "height", "ks"};

TEST(JsonInput, TypeErrorsNameTheFileAndThePath) {
  const JsonInput input("scene.json");
  const json doc = json::parse(R"({"cloth": {"ks": "5000", "on": 1, "name": 7, "list": {}}})");
  const JsonObject cloth(input, doc.at("cloth"), "/cloth");
  EXPECT_EQ(message_of([&] { cloth.number("ks", NumberRange::above(0.0)); }),
            "scene.json: /cloth/ks: expected a number > 0, got \"5000\"");
  EXPECT_EQ(message_of([&] { cloth.boolean("on"); }),
            "scene.json: /cloth/on: expected true or false, got 1");
  EXPECT_EQ(message_of([&] { cloth.text("name"); }),
            "scene.json: /cloth/name: expected a string, got 7");
  EXPECT_EQ(message_of([&] { cloth.array("list", 10); }),
            "scene.json: /cloth/list: expected an array of at most 10 elements, got {}");
  EXPECT_EQ(message_of([&] { cloth.object("ks"); }),
            "scene.json: /cloth/ks: expected an object, got \"5000\"");
  EXPECT_EQ(message_of([&] { JsonObject(input, doc, "").object("cloth").object("on"); }),
            "scene.json: /cloth/on: expected an object, got 1");
  // The document itself is "/".
  const json array = json::parse("[1, 2, 3]");
  EXPECT_EQ(message_of([&] { JsonObject(input, array, ""); }),
            "scene.json: /: expected an object, got [1, 2, 3]");
}

TEST(JsonInput, RangeErrors) {
  const JsonInput input("f.json");
  const json doc =
      json::parse(R"({"friction": 1.5, "ks": 0, "points": 60, "step": -2, "big": 1e300})");
  const JsonObject top(input, doc, "");
  EXPECT_EQ(message_of([&] { top.number("friction", NumberRange::closed(0.0, 1.0)); }),
            "f.json: /friction: expected a number in [0, 1], got 1.5");
  EXPECT_EQ(message_of([&] { top.number("ks", NumberRange::above(0.0)); }),
            "f.json: /ks: expected a number > 0, got 0");
  EXPECT_EQ(message_of([&] { top.integer("points", 1, 50); }),
            "f.json: /points: expected an integer in [1, 50], got 60");
  EXPECT_EQ(message_of([&] { top.integer("step", -1, INT64_MAX); }),
            "f.json: /step: expected an integer >= -1, got -2");
  // A bound of INT_MAX or more is said only to a value beyond it.
  EXPECT_EQ(message_of([&] { top.integer("step", 1, INT_MAX); }),
            "f.json: /step: expected an integer >= 1, got -2");
  const json huge = json::parse(R"({"n": 3000000000})");
  EXPECT_EQ(message_of([&] { JsonObject(input, huge, "").integer("n", 1, INT_MAX); }),
            "f.json: /n: expected an integer in [1, 2147483647], got 3000000000");
  EXPECT_EQ(message_of([&] { top.integer("big", 0, 100); }),
            "f.json: /big: expected an integer in [0, 100], got 1e+300");
  EXPECT_DOUBLE_EQ(top.number("friction", NumberRange::any()), 1.5);
  EXPECT_EQ(top.integer("points", 1, 60), 60);
}

TEST(JsonInput, WholeNumbersAreIntegersOnlyWhenAsked) {
  const json doc = json::parse(R"({"n": 50.0, "half": 50.5})");
  const JsonInput strict("strict.json");
  EXPECT_EQ(message_of([&] { JsonObject(strict, doc, "").integer("n", 1, 100); }),
            "strict.json: /n: expected an integer in [1, 100], got 50");
  const JsonInput lenient("lenient.json", {PathStyle::pointer, true, nullptr});
  EXPECT_EQ(JsonObject(lenient, doc, "").integer("n", 1, 100), 50);
  EXPECT_EQ(message_of([&] { JsonObject(lenient, doc, "").integer("half", 1, 100); }),
            "lenient.json: /half: expected an integer in [1, 100], got 50.5");
}

TEST(JsonInput, MissingKeys) {
  const JsonInput input("scene.json");
  const json doc = json::parse(R"({"sphere": {"origin": [0, 0, 0]}})");
  const JsonObject sphere(input, doc.at("sphere"), "/sphere");
  EXPECT_EQ(message_of([&] { sphere.number("radius", NumberRange::above(0.0)); }),
            "scene.json: /sphere/radius: expected a number > 0, got nothing (the key is missing)");
  EXPECT_EQ(message_of([&] { sphere.require("normal", "a non-zero array of 3 numbers"); }),
            "scene.json: /sphere/normal: expected a non-zero array of 3 numbers, got nothing (the "
            "key is missing)");
  // An optional key that is absent leaves the default.
  double radius = 0.25;
  sphere.read("radius", radius, NumberRange::above(0.0));
  EXPECT_EQ(radius, 0.25);
  Vec3 origin = Vec3::Ones();
  sphere.read("origin", origin);
  EXPECT_EQ(origin, Vec3::Zero());
}

TEST(JsonInput, UnknownKeysWhereTheObjectNamesItsKeys) {
  const JsonInput input("scene.json");
  const json typo = json::parse(R"({"kss": 1})");
  EXPECT_EQ(message_of([&] { JsonObject(input, typo, "/cloth", kKeys); }),
            "scene.json: /cloth/kss: unknown key; did you mean \"ks\"?");
  const json other = json::parse(R"({"metric": 1})");
  EXPECT_EQ(
      message_of([&] { JsonObject(input, other, "/cloth", kKeys); }),
      "scene.json: /cloth/metric: unknown key; expected one of \"width\", \"height\", \"ks\"");
  // Without a list of keys, any key is allowed.
  EXPECT_EQ(message_of([&] { JsonObject(input, other, "/cloth"); }), "");
}

TEST(JsonInput, FieldStyleNamesADottedField) {
  const JsonInput input("run/summary.json", {PathStyle::field});
  const json doc = json::parse(R"({"failure": {"step": "many", "vertex": 100}})");
  const JsonObject failure = JsonObject(input, doc, "").object("failure");
  EXPECT_EQ(message_of([&] { failure.text("rule"); }),
            "run/summary.json: field \"failure.rule\": missing (expected a string)");
  EXPECT_EQ(message_of([&] { failure.integer("step", -1, INT64_MAX); }),
            "run/summary.json: field \"failure.step\": expected an integer >= -1, got \"many\"");
  EXPECT_EQ(message_of([&] { failure.integer("vertex", -1, 99); }),
            "run/summary.json: field \"failure.vertex\": expected an integer in [-1, 99], got 100");
  EXPECT_EQ(message_of([&] { input.fail_with("/forensics", "missing (why)"); }),
            "run/summary.json: field \"forensics\": missing (why)");
}

TEST(JsonInput, KeysAreEscapedInPointersAndNotInFields) {
  const json doc = json::parse(R"({"a/b": {"c~d": true}})");
  const JsonInput pointer("p.json");
  const JsonObject inner = JsonObject(pointer, doc, "").object("a/b");
  EXPECT_EQ(inner.path(), "/a~1b");
  EXPECT_EQ(message_of([&] { inner.text("c~d"); }),
            "p.json: /a~1b/c~0d: expected a string, got true");
  const JsonInput field("f.json", {PathStyle::field});
  const JsonObject field_inner = JsonObject(field, doc, "").object("a/b");
  EXPECT_EQ(message_of([&] { field_inner.text("c~d"); }),
            "f.json: field \"a/b.c~d\": expected a string, got true");
}

TEST(JsonInput, MessagesAreOneLine) {
  const JsonInput input("two\nlines.json");
  const json doc = json::parse(R"({"k\tey": 1})");
  const std::string message = message_of([&] { JsonObject(input, doc, "").text("k\tey"); });
  EXPECT_EQ(message, "two\\nlines.json: /k\\tey: expected a string, got 1");
}

TEST(JsonInput, TheRaiseOptionThrowsTheCallersError) {
  struct OwnError : BadInput {
    using BadInput::BadInput;
  };
  const JsonInputOptions options{PathStyle::pointer, false,
                                 [](const std::string& message) { throw OwnError(message); }};
  const JsonInput input("x.json", options);
  try {
    input.fail("/a", "b", "c");
    FAIL() << "no throw";
  } catch (const OwnError& error) {
    EXPECT_STREQ(error.what(), "x.json: /a: expected b, got c");
  }
}

TEST(JsonInput, ChoicesVectorsAndNumbersOrNull) {
  const JsonInput input("s.json");
  const json doc =
      json::parse(R"({"mode": "Verlet", "g": [0, -9.8], "v": [1, 2, 3], "value": null, "x": "1"})");
  const JsonObject top(input, doc, "");
  constexpr std::string_view modes[] = {"verlet", "xpbd"};
  EXPECT_EQ(message_of([&] { input.choice(doc.at("mode"), "/mode", modes); }),
            "s.json: /mode: expected one of \"verlet\", \"xpbd\", got \"Verlet\"");
  EXPECT_EQ(message_of([&] { input.vec3(doc.at("g"), "/g"); }),
            "s.json: /g: expected an array of 3 numbers, got [0, -9.8]");
  EXPECT_EQ(input.vec3(doc.at("v"), "/v"), Vec3(1, 2, 3));
  EXPECT_TRUE(std::isnan(top.number_or_null("value")));
  EXPECT_EQ(message_of([&] { top.number_or_null("x"); }),
            "s.json: /x: expected a number or null, got \"1\"");
}

TEST(JsonInput, ValuesShownAreShort) {
  EXPECT_EQ(describe_json(json(std::string(100, 'a'))), "\"" + std::string(40, 'a') + "...\"");
  EXPECT_EQ(describe_json(json::parse("[1, 2, 3, 4, 5]")), "an array of 5 elements");
  EXPECT_EQ(describe_json(json::parse("[[1]]")), "an array of 1 element");
  EXPECT_EQ(describe_json(json::parse(R"({"a": 1})")), "an object");
  EXPECT_EQ(describe_json(json(nullptr)), "null");
}

// A value nested 100 000 deep would overflow the stack of a recursive dump; shown in a
// message it is its type and size.
TEST(JsonInput, ADeeplyNestedValueGivesAShortMessage) {
  const std::size_t depth = 100000;
  const std::string deep = std::string(depth, '[') + std::string(depth, ']');
  const json doc = json::parse(R"({"status": )" + deep + R"(, "failure": {"rule": )" + deep + "}}");
  const JsonInput pointer("summary.json");
  EXPECT_EQ(message_of([&] { JsonObject(pointer, doc, "").text("status"); }),
            "summary.json: /status: expected a string, got an array of 1 element");
  const JsonInput field("summary.json", {PathStyle::field});
  EXPECT_EQ(message_of([&] { JsonObject(field, doc, "").object("failure").text("rule"); }),
            "summary.json: field \"failure.rule\": expected a string, got an array of 1 element");
  // parse_json refuses it at its depth limit, naming where.
  const std::string message = message_of([&] { parse_json(deep, pointer, 8); });
  EXPECT_EQ(message,
            "summary.json: /0/0/0/0/0/0/0/0: expected at most 8 nested levels, got deeper "
            "nesting");
}

TEST(ParseJson, RefusesWhatJsonParseWouldAcceptOrCrashOn) {
  const JsonInput input("in.json");
  EXPECT_EQ(message_of([&] { parse_json(R"({"a": 1, "a": 2})", input, 64); }),
            "in.json: /a: expected each key once in an object, got a second \"a\"");
  EXPECT_EQ(message_of([&] { parse_json(R"({"a": [1, 1e400]})", input, 64); }),
            "in.json: /a/1: expected a finite number, got 1e400 (beyond the range of a double)");
  EXPECT_EQ(message_of([&] { parse_json(std::string("{\"a\": 1}\0", 9), input, 64); }),
            "in.json: /: expected valid JSON, got a NUL byte at line 1, column 9 (byte 8)");
  const std::string bad = message_of([&] { parse_json("{\n  \"a\": ,\n}", input, 64); });
  EXPECT_EQ(
      bad.rfind("in.json: /: expected valid JSON, got an error at line 2, column 8 (byte 9)", 0),
      0u)
      << bad;
  EXPECT_EQ(parse_json(R"({"a": [1, 2]})", input, 64), json::parse(R"({"a": [1, 2]})"));
}

}  // namespace
}  // namespace clothcmp
