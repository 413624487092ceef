// Run specifications (core/run_spec.h): the command-line form SOLVER[:KEY=VALUE]..., the
// object form of a scene's compare.runs, automatic labels, to_text and its read-back,
// valid_label, and the BadInput messages, which name where the spec was written.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "core/run_spec.h"
#include "core/text.h"

namespace clothcmp {
namespace {

using nlohmann::json;

// The BadInput message parsing `text` throws ("" if it does not throw).
std::string parse_error(const std::string& text, const std::string& origin = "--solvers") {
  try {
    parse_run_spec(text, origin);
  } catch (const BadInput& error) {
    return error.what();
  }
  return "";
}

std::string json_error(const json& entry, const std::string& origin = "x.json: /compare/runs/0") {
  try {
    run_spec_from_json(entry, origin);
  } catch (const BadInput& error) {
    return error.what();
  }
  return "";
}

void expect_same(const RunSpec& actual, const RunSpec& expected) {
  EXPECT_EQ(actual.solver, expected.solver);
  EXPECT_EQ(actual.label, expected.label);
  EXPECT_EQ(actual.options, expected.options);
  EXPECT_EQ(actual.scene_patch, expected.scene_patch);
}

using Options = std::vector<std::pair<std::string, json>>;

TEST(ParseRunSpec, SolverAlone) {
  const RunSpec spec = parse_run_spec("mycloth", "--solvers");
  EXPECT_EQ(spec.solver, "mycloth");
  EXPECT_TRUE(spec.options.empty());
  EXPECT_EQ(spec.scene_patch, json::object());
  EXPECT_EQ(spec.label, "");
  EXPECT_EQ(spec.origin, "--solvers");
}

// Options in the order given, duplicates kept (the registry decides), each value read as
// JSON when it parses and as text otherwise.
TEST(ParseRunSpec, OptionsInOrderWithJsonValues) {
  const RunSpec spec = parse_run_spec(
      "mycloth:steps_per_frame=3:integrator=implicit_euler:tolerance=0.5:flag=true:"
      "text=\"quoted\":list=[1, 2, 3]:object={\"a\": 1}:nothing=null:negative=-2:"
      "linear_solver=cg:empty=:steps_per_frame=4",
      "--solvers");
  EXPECT_EQ(spec.solver, "mycloth");
  const Options expected = {{"steps_per_frame", 3},
                            {"integrator", "implicit_euler"},
                            {"tolerance", 0.5},
                            {"flag", true},
                            {"text", "quoted"},
                            {"list", json::array({1, 2, 3})},
                            {"object", json{{"a", 1}}},
                            {"nothing", nullptr},
                            {"negative", -2},
                            {"linear_solver", "cg"},
                            {"empty", ""},
                            {"steps_per_frame", 4}};
  EXPECT_EQ(spec.options, expected);
  EXPECT_TRUE(spec.options[0].second.is_number_integer());
  EXPECT_TRUE(spec.options[2].second.is_number_float());
  EXPECT_TRUE(spec.options[1].second.is_string());
  EXPECT_TRUE(spec.options[4].second.is_string());
}

TEST(ParseRunSpec, LabelIsNotAnOption) {
  const RunSpec spec =
      parse_run_spec("bullet-deformable:substeps_per_frame=120:label=deformable-fine", "o");
  EXPECT_EQ(spec.solver, "bullet-deformable");
  EXPECT_EQ(spec.label, "deformable-fine");
  EXPECT_EQ(spec.options, (Options{{"substeps_per_frame", 120}}));
  // Anywhere in the list; the last one given wins.
  const RunSpec first = parse_run_spec("mycloth:label=a:dt=1:label=b", "o");
  EXPECT_EQ(first.label, "b");
  EXPECT_EQ(first.options, (Options{{"dt", 1}}));
}

// A KEY starting with '/' is a path into the scene: the overrides build one merge patch.
TEST(ParseRunSpec, SceneOverridesBuildAMergePatch) {
  const RunSpec spec = parse_run_spec(
      "mycloth:/cloth/ks=50000:integrator=xpbd:/cloth/damping=0.5:"
      "/simulation/gravity=[0, 0, -9.8]:/mycloth/integrator=\"verlet\":/sphere=null",
      "o");
  EXPECT_EQ(spec.options, (Options{{"integrator", "xpbd"}}));
  EXPECT_EQ(spec.scene_patch, json::parse(R"({
    "cloth": {"ks": 50000, "damping": 0.5},
    "simulation": {"gravity": [0, 0, -9.8]},
    "mycloth": {"integrator": "verlet"},
    "sphere": null})"));
  // A later override of a parent replaces the earlier leaves, and the other way round.
  EXPECT_EQ(parse_run_spec("mycloth:/cloth/ks=1:/cloth={}", "o").scene_patch,
            json::parse(R"({"cloth": {}})"));
  EXPECT_EQ(parse_run_spec("mycloth:/cloth=5:/cloth/ks=1", "o").scene_patch,
            json::parse(R"({"cloth": {"ks": 1}})"));
}

// An option ends at the next ":KEY=", so ':' may appear inside a value: in a JSON string,
// in an object, in text; '=' may appear in a value too. (So a ':' not followed by KEY=
// belongs to the value before it: "dt=1:" is dt = "1:", left to the registry to refuse.)
TEST(ParseRunSpec, ColonsInsideValues) {
  const RunSpec spec = parse_run_spec(
      "mycloth:title=\"a:b\":object={\"x\": 1, \"y\": [2]}:time=\"12:30\":/cloth/name=\"p:q\":"
      "equation=a=b:last={\"k\": \"v\"}",
      "o");
  EXPECT_EQ(spec.options, (Options{{"title", "a:b"},
                                   {"object", json::parse(R"({"x": 1, "y": [2]})")},
                                   {"time", "12:30"},
                                   {"equation", "a=b"},
                                   {"last", json{{"k", "v"}}}}));
  EXPECT_EQ(spec.scene_patch, json::parse(R"({"cloth": {"name": "p:q"}})"));
}

TEST(ParseRunSpec, ErrorsNameTheOrigin) {
  struct Case {
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {"", "--solvers: \"\": expected SOLVER[:KEY=VALUE]..."},
      {":dt=1", "--solvers: \":dt=1\": expected SOLVER[:KEY=VALUE]..."},
      {"mycloth:", "--solvers: \"\" in \"mycloth:\": expected KEY=VALUE"},
      {"mycloth:steps", "--solvers: \"steps\" in \"mycloth:steps\": expected KEY=VALUE"},
      {"mycloth:=3", "--solvers: \"=3\" in \"mycloth:=3\": expected KEY=VALUE"},
      {"mycloth:/=1", "--solvers: scene override \"/\": expected a path like /cloth/ks"},
      {"mycloth:/cloth/=1",
       "--solvers: scene override \"/cloth/\": expected a path like /cloth/ks"},
      {"mycloth://ks=1", "--solvers: scene override \"//ks\": expected a path like /cloth/ks"},
      {"mycloth:label=.hidden",
       "--solvers: label \".hidden\": expected 1 to 120 characters of A-Z a-z 0-9 . _ - + =, "
       "not starting with . or -"},
      {"mycloth:label=fine:dt=2:label=a:b", "--solvers: \"b\" in"},
      {"mycloth:label=-x", "--solvers: label \"-x\": expected 1 to 120 characters"},
      {"mycloth:label=a b", "--solvers: label \"a b\": expected 1 to 120 characters"},
      {"mycloth:label=out/run", "--solvers: label \"out/run\": expected 1 to 120 characters"},
  };
  for (const Case& c : cases) {
    const std::string message = parse_error(c.text);
    EXPECT_EQ(message.rfind(c.message, 0), 0u) << c.text << " gave: " << message;
  }
  EXPECT_EQ(parse_error("mycloth:label=" + std::string(121, 'a')).rfind("--solvers: label", 0), 0u);
  EXPECT_EQ(parse_error("mycloth:label=" + std::string(120, 'a')), "");
  // The origin is whatever the caller names.
  EXPECT_EQ(parse_error("", "runs.json: /compare/runs/3").rfind("runs.json: /compare/runs/3: ", 0),
            0u);
}

// An explicitly empty label ("label=") is refused like every other invalid label.
TEST(ParseRunSpec, EmptyLabelIsRefused) {
  EXPECT_NE(parse_error("mycloth:label="), "");
  EXPECT_NE(json_error(json{{"solver", "mycloth"}, {"label", ""}}), "");
}

TEST(RunSpecFromJson, StringEntriesAreTheCommandLineForm) {
  const RunSpec spec = run_spec_from_json("mycloth:integrator=xpbd:label=x", "f: /compare/runs/0");
  EXPECT_EQ(spec.solver, "mycloth");
  EXPECT_EQ(spec.label, "x");
  EXPECT_EQ(spec.options, (Options{{"integrator", "xpbd"}}));
  EXPECT_EQ(spec.origin, "f: /compare/runs/0");
}

TEST(RunSpecFromJson, ObjectForm) {
  const RunSpec spec = run_spec_from_json(json::parse(R"({
    "solver": "mycloth", "label": "stiff",
    "options": {"integrator": "implicit_euler", "steps_per_frame": 3, "linear_solver": "cg"},
    "scene": {"cloth": {"ks": 50000}, "sphere": null}})"),
                                          "f: /compare/runs/1");
  EXPECT_EQ(spec.solver, "mycloth");
  EXPECT_EQ(spec.label, "stiff");
  EXPECT_EQ(spec.origin, "f: /compare/runs/1");
  // A JSON object's keys come in key order.
  EXPECT_EQ(
      spec.options,
      (Options{{"integrator", "implicit_euler"}, {"linear_solver", "cg"}, {"steps_per_frame", 3}}));
  EXPECT_TRUE(spec.options[0].second.is_string());
  EXPECT_EQ(spec.scene_patch, json::parse(R"({"cloth": {"ks": 50000}, "sphere": null})"));

  const RunSpec bare = run_spec_from_json(json{{"solver", "bullet-classic"}}, "o");
  EXPECT_EQ(bare.solver, "bullet-classic");
  EXPECT_EQ(bare.label, "");
  EXPECT_TRUE(bare.options.empty());
  EXPECT_EQ(bare.scene_patch, json::object());
}

TEST(RunSpecFromJson, ErrorsNameTheOriginAndTheKey) {
  const std::string o = "x.json: /compare/runs/0";
  EXPECT_EQ(json_error(3), o + ": expected \"SOLVER:KEY=VALUE...\" or an object with \"solver\"");
  EXPECT_EQ(json_error(json::array()).rfind(o + ": expected", 0), 0u);
  EXPECT_EQ(json_error(nullptr).rfind(o + ": expected", 0), 0u);
  const std::string kinds =
      "expected \"solver\" (text), \"label\" (text), \"options\" (object), \"scene\" (object) "
      "or \"refine\" (0 to 6)";
  EXPECT_EQ(json_error(json{{"solver", "mycloth"}, {"option", json::object()}}),
            o + "/option: " + kinds);
  EXPECT_EQ(json_error(json{{"solver", 3}}), o + "/solver: " + kinds);
  EXPECT_EQ(json_error(json{{"solver", "mycloth"}, {"options", json::array()}}),
            o + "/options: " + kinds);
  EXPECT_EQ(json_error(json{{"solver", "mycloth"}, {"scene", "cloth"}}), o + "/scene: " + kinds);
  EXPECT_EQ(json_error(json{{"solver", "mycloth"}, {"label", 7}}), o + "/label: " + kinds);
  EXPECT_EQ(json_error(json::object()), o + "/solver: expected the solver's name");
  EXPECT_EQ(json_error(json{{"solver", ""}}), o + "/solver: expected the solver's name");
  EXPECT_EQ(json_error(json{{"solver", "mycloth"}, {"label", ".x"}}).rfind(o + "/label: ", 0), 0u);
  // String entries: the command-line messages, with this origin.
  EXPECT_EQ(json_error("mycloth:steps"),
            o + ": \"steps\" in \"mycloth:steps\": expected KEY=VALUE");
}

TEST(AutomaticLabel, SolverThenOptionsThenSceneOverrides) {
  EXPECT_EQ(automatic_label(parse_run_spec("mycloth", "o")), "mycloth");
  EXPECT_EQ(
      automatic_label(parse_run_spec("mycloth:integrator=implicit_euler:steps_per_frame=3", "o")),
      "mycloth:integrator=implicit_euler:steps_per_frame=3");
  // Scene paths with '.' for '/', after the options, in key order.
  EXPECT_EQ(automatic_label(parse_run_spec(
                "mycloth:/simulation/steps_per_frame=60:dt=0.5:/cloth/ks=50000", "o")),
            "mycloth:dt=0.5:cloth.ks=50000:simulation.steps_per_frame=60");
  // Text values as written, other JSON as dumped; characters a label cannot hold as '_'.
  EXPECT_EQ(automatic_label(parse_run_spec("mycloth:title=\"a b/c\":list=[1,2]:on=true", "o")),
            "mycloth:title=a_b.c:list=_1_2_:on=true");
  // The given label plays no part.
  EXPECT_EQ(automatic_label(parse_run_spec("mycloth:dt=1:label=mine", "o")), "mycloth:dt=1");
}

// Automatic labels name directories: the characters of a valid label, plus ':'.
bool safe_automatic_label(const std::string& label) {
  if (label.empty() || label.front() == '.' || label.front() == '-') return false;
  return label.find_first_not_of(
             "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-+=:") ==
         std::string::npos;
}

TEST(AutomaticLabel, IsAlwaysSafeAsADirectoryName) {
  const RunSpec specs[] = {
      parse_run_spec("mycloth:note=\"spaces, commas; and \\u00e9\":/a/b=\"\\n\"", "o"),
      parse_run_spec("bullet-classic:x=" + std::string(300, 'y'), "o"),
      run_spec_from_json(json{{"solver", "mycloth"}, {"options", {{"o", {{"k", "v"}}}}}}, "o"),
  };
  for (const RunSpec& spec : specs) {
    const std::string label = automatic_label(spec);
    EXPECT_TRUE(safe_automatic_label(label)) << label;
    EXPECT_LE(label.size(), 120u);
  }
  EXPECT_EQ(automatic_label(specs[1]).size(), 120u);
}

// to_text reads back to the same spec (label= only when it is not the automatic one, so
// a spec whose label is the automatic one reads back with the label still to resolve).
TEST(ToText, RoundTrips) {
  const char* texts[] = {
      "mycloth",
      "mycloth:integrator=implicit_euler:steps_per_frame=3",
      "mycloth:tolerance=0.5:flag=false:list=[1,2,3]:object={\"a\":{\"b\":null}}",
      "mycloth:title=\"a:b\":last=x",
      "bullet-deformable:substeps_per_frame=120:label=deformable-fine",
      "mycloth:/cloth/ks=50000:/cloth/damping=0.5:/simulation/gravity=[0,0,-9.8]:dt=1",
      "mycloth:/mycloth/integrator=\"xpbd\":/sphere=null:/cloth={}",
      "mycloth:integrator=xpbd:label=xpbd_run",
  };
  for (const char* text : texts) {
    SCOPED_TRACE(text);
    const RunSpec spec = parse_run_spec(text, "o");
    const std::string written = to_text(spec);
    expect_same(parse_run_spec(written, "o"), spec);
    EXPECT_EQ(to_text(parse_run_spec(written, "o")), written);
  }
  // The object form writes as the command-line form too.
  const RunSpec object = run_spec_from_json(
      json::parse(R"({"solver": "mycloth", "label": "stiff", "options": {"ratio": 1.5},
                      "scene": {"cloth": {"ks": 50000, "pinned": [[0, 0]]}}})"),
      "o");
  expect_same(parse_run_spec(to_text(object), "o"), object);
  // The automatic label is left out and comes back the same.
  RunSpec resolved = parse_run_spec("mycloth:integrator=xpbd:/cloth/ks=1", "o");
  resolved.label = automatic_label(resolved);
  const RunSpec read_back = parse_run_spec(to_text(resolved), "o");
  EXPECT_EQ(read_back.label, "");
  EXPECT_EQ(automatic_label(read_back), resolved.label);
  EXPECT_EQ(read_back.options, resolved.options);
}

// Text that looks like syntax reads back as itself: labels cannot hold ':', text values
// that would read as JSON or hold ':' are written as JSON strings.
TEST(ToText, RoundTripsLabelsAndTextThatLookLikeSyntax) {
  RunSpec label;
  label.solver = "mycloth";
  label.label = "fine=2";
  ASSERT_TRUE(valid_label(label.label));
  expect_same(parse_run_spec(to_text(label), "o"), label);
  EXPECT_FALSE(valid_label("fine:dt=2"));

  RunSpec text;
  text.solver = "mycloth";
  text.options = {{"note", "3"}, {"flag", "true"}, {"list", "[1]"}};
  expect_same(parse_run_spec(to_text(text), "o"), text);

  RunSpec colon;
  colon.solver = "mycloth";
  colon.options = {{"note", "a:b=c"}};
  expect_same(parse_run_spec(to_text(colon), "o"), colon);
}

TEST(ValidLabel, Characters) {
  const std::vector<std::string> valid = {"mycloth",   "a", "Z", "0", "bullet-classic",
                                          "x_1.5+y=z", "_", "=", "+", std::string(120, 'a')};
  for (const std::string& label : valid) {
    EXPECT_TRUE(valid_label(label)) << label;
  }
  const std::vector<std::string> invalid = {"",
                                            ".",
                                            ".x",
                                            "-",
                                            "-x",
                                            "a b",
                                            "a/b",
                                            "a\\b",
                                            "a,b",
                                            "a:b",
                                            ":",
                                            "a;b",
                                            "a\nb",
                                            "a\"b",
                                            "a*b",
                                            "\xc3\xa9",
                                            std::string(121, 'a'),
                                            std::string("a\0b", 3)};
  for (const std::string& label : invalid) {
    EXPECT_FALSE(valid_label(label)) << label;
  }
}

}  // namespace
}  // namespace clothcmp
