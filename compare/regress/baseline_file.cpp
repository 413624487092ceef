// A baseline on disk: baseline.json, the states files and the pictures, written whole
// and read back as untrusted input (every field checked, naming the file and the JSON
// path, through core/json_input.h).
#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>

#include "compare/draw/render.h"
#include "compare/regress/baseline.h"
#include "compare/regress/directory_swap.h"
#include "core/bounded_file.h"
#include "core/figure_table.h"
#include "core/json_input.h"
#include "core/run_files.h"
#include "core/text.h"

namespace clothcmp {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// /2: spreads per build class (/1 had one spread per figure, across every build).
constexpr const char* kFormat = "clothcmp-baseline/2";
constexpr std::uintmax_t kMaxBaselineJsonBytes = 64u << 20;
constexpr std::uintmax_t kMaxStatesBytes = 64u << 20;
constexpr std::size_t kMaxDecodedStates = std::size_t{128} << 20;  // all runs' payloads
constexpr std::size_t kMaxVertices = std::size_t{1} << 24;
constexpr std::size_t kMaxFrames = 1000000;
constexpr std::size_t kMaxRuns = 1000;
constexpr std::size_t kMaxFigures = 100000;
constexpr std::size_t kMaxBuilds = 1000;     // names in a spread's builds list
constexpr std::size_t kMaxBuildClasses = 2;  // "double" and "float"

std::string hex(const unsigned char* bytes, unsigned size) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (unsigned i = 0; i < size; ++i) {
    out += digits[bytes[i] >> 4];
    out += digits[bytes[i] & 15];
  }
  return out;
}

// SHA-256 of a byte stream fed in pieces.
class Sha256 {
 public:
  Sha256() : context_(EVP_MD_CTX_new()) {
    if (context_ == nullptr || EVP_DigestInit_ex(context_, EVP_sha256(), nullptr) != 1) {
      throw std::runtime_error("SHA-256: OpenSSL could not start a digest");
    }
  }
  ~Sha256() { EVP_MD_CTX_free(context_); }
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void add(const void* data, std::size_t size) {
    if (EVP_DigestUpdate(context_, data, size) != 1) throw std::runtime_error("SHA-256 failed");
  }
  void add_le64(std::uint64_t value) {
    unsigned char bytes[8];
    for (int i = 0; i < 8; ++i) bytes[i] = static_cast<unsigned char>(value >> (8 * i));
    add(bytes, 8);
  }
  void add_double(double value) { add_le64(std::bit_cast<std::uint64_t>(value)); }
  std::string hex_digest() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned size = 0;
    if (EVP_DigestFinal_ex(context_, digest, &size) != 1)
      throw std::runtime_error("SHA-256 failed");
    return hex(digest, size);
  }

 private:
  EVP_MD_CTX* context_;
};

bool safe_file_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '+' ||
         c == '=' || c == '.';
}

// A states file name made of the label, unique among `taken`.
std::string states_file_name(const std::string& label, std::set<std::string>& taken) {
  std::string name = file_name_of(label);
  if (name.empty() || name.front() == '.') name.insert(name.begin(), 'r');
  std::string unique = name;
  for (int n = 2; taken.count(unique + ".bin") > 0; ++n) unique = name + "-" + std::to_string(n);
  taken.insert(unique + ".bin");
  return unique + ".bin";
}

bool safe_states_name(const std::string& name) {
  if (name.size() < 5 || name.size() > 200 || name.front() == '.' ||
      name.substr(name.size() - 4) != ".bin") {
    return false;
  }
  return std::all_of(name.begin(), name.end(), safe_file_char);
}

// ---- writing ----

json settings_json(const RegressDef& s) {
  return {{"every_frames", s.every_frames},
          {"state_every_frames", s.state_every_frames},
          {"short_horizon", s.short_horizon},
          {"tight_relative", s.tight_relative},
          {"time_tolerance_frames", s.time_tolerance_frames},
          {"picture_channel_tolerance", s.picture_channel_tolerance},
          {"picture_max_outside", s.picture_max_outside},
          {"picture_width", s.picture_width},
          {"picture_height", s.picture_height}};
}

json provenance_json(const Provenance& p) {
  return {{"commit", p.commit},
          {"dirty", p.dirty},
          {"date", p.date},
          {"compiler", p.compiler},
          {"build", p.build},
          {"bullet_version", p.bullet_version},
          {"bullet_precision", p.bullet_precision},
          {"gl_renderer", p.gl_renderer},
          {"gl_version", p.gl_version}};
}

// {"double": {"spread": x, "builds": [...]}, ...}: one entry per build class measured.
json spreads_json(const ClassSpreads& spreads) {
  json out = json::object();
  for (const auto& [name, spread] : spreads) {
    out[name] = {{"spread", spread.spread}, {"builds", spread.builds}};
  }
  return out;
}

json values_json(const std::vector<double>& values) {
  json out = json::array();
  for (double v : values) {
    out.push_back(std::isnan(v)   ? json(nullptr)
                  : std::isinf(v) ? json(v > 0 ? "inf" : "-inf")
                                  : json(v));
  }
  return out;
}

// ---- reading: every field checked ----

RegressDef settings_from(const JsonObject& in) {
  RegressDef s;
  s.every_frames = static_cast<int>(in.integer("every_frames", 1, INT_MAX));
  s.state_every_frames = static_cast<int>(in.integer("state_every_frames", 1, INT_MAX));
  s.short_horizon = in.number("short_horizon", NumberRange::at_least(0.0));
  s.tight_relative = in.number("tight_relative", NumberRange::at_least(0.0));
  s.time_tolerance_frames = in.number("time_tolerance_frames", NumberRange::at_least(0.0));
  s.picture_channel_tolerance = static_cast<int>(in.integer("picture_channel_tolerance", 0, 255));
  s.picture_max_outside = in.number("picture_max_outside", NumberRange::at_least(0.0));
  s.picture_width = static_cast<int>(in.integer("picture_width", 16, 4096));
  s.picture_height = static_cast<int>(in.integer("picture_height", 16, 4096));
  return s;
}

Provenance provenance_from(const JsonObject& in) {
  Provenance p;
  p.commit = in.text("commit");
  p.dirty = in.boolean("dirty");
  p.date = in.text("date");
  p.compiler = in.text("compiler");
  p.build = in.text("build");
  p.bullet_version = static_cast<int>(in.integer("bullet_version", 0, 100000));
  p.bullet_precision = in.text("bullet_precision");
  // Absent in a baseline made before the renderer was recorded: never the same renderer.
  if (in.has("gl_renderer")) p.gl_renderer = printable(in.text("gl_renderer"));
  if (in.has("gl_version")) p.gl_version = printable(in.text("gl_version"));
  return p;
}

// A figure's value as values_json writes it: a number, null for NaN, "inf" or "-inf".
double stored_figure(const JsonInput& input, const json& value, const std::string& path) {
  if (value.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (value.is_string()) {
    const std::string& text = value.get_ref<const std::string&>();
    if (text == "inf") return std::numeric_limits<double>::infinity();
    if (text == "-inf") return -std::numeric_limits<double>::infinity();
  }
  if (!value.is_number()) {
    input.fail(path, "a number, null, \"inf\" or \"-inf\"", describe_json(value));
  }
  return value.get<double>();
}

std::vector<std::string> texts(const JsonObject& object, std::string_view key) {
  const json& list = object.array(key, kMaxBuilds);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    out.push_back(object.input().text(list[i], object.path_of(key) + "/" + std::to_string(i)));
  }
  return out;
}

// What spreads_json wrote, each spread in `range`.
ClassSpreads spreads_from(const JsonObject& owner, std::string_view key, NumberRange range) {
  const JsonObject in = owner.object(key);
  if (in.value().size() > kMaxBuildClasses) {
    in.input().fail(in.path(), "at most " + std::to_string(kMaxBuildClasses) + " build classes",
                    std::to_string(in.value().size()));
  }
  ClassSpreads spreads;
  for (const auto& item : in.value().items()) {
    if (item.key() != "double" && item.key() != "float") {
      in.input().fail(in.path_of(item.key()), "a build class, \"double\" or \"float\"",
                      "\"" + printable(item.key()) + "\"");
    }
    const JsonObject entry = in.object(item.key());
    ClassSpread& spread = spreads[item.key()];
    spread.spread = entry.number("spread", range);
    spread.builds = texts(entry, "builds");
  }
  return spreads;
}

std::string read_bytes(const fs::path& path, std::uintmax_t limit) {
  return read_regular_file(path.string(), limit, "a baseline file");
}

bool is_sha256_hex(const json& value) {
  if (!value.is_string()) return false;
  const std::string& text = value.get_ref<const std::string&>();
  return text.size() == 64 && std::all_of(text.begin(), text.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

// The scene, provenance, settings and sampled frames of baseline.json.
void read_header(const JsonObject& top, RegressResult& r) {
  const JsonInput& input = top.input();
  if (top.text("format") != kFormat) {
    input.fail(top.path_of("format"),
               std::string("\"") + kFormat +
                   "\" (an older format is an older clothcmp's: remake the baseline with "
                   "`regress --update`)",
               describe_json(*top.find("format")));
  }
  r.scene = top.text("scene");
  r.scene_name = top.text("scene_name");
  r.scene_sha256 = top.text("scene_sha256");
  r.provenance = provenance_from(top.object("provenance"));
  r.settings = settings_from(top.object("settings"));
  r.frame_interval = top.number("frame_interval", NumberRange::above(0.0));
  r.vertices = static_cast<std::size_t>(top.integer("vertices", 1, kMaxVertices));
  const json& frames = top.array("frames", kMaxFrames);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::string path = top.path_of("frames") + "/" + std::to_string(i);
    const std::int64_t f = input.integer(frames[i], path, 0, INT32_MAX);
    if (!r.frames.empty() && f <= r.frames.back()) {
      input.fail(path, "frames in increasing order", describe_json(frames[i]));
    }
    r.frames.push_back(f);
  }
  if (r.frames.empty())
    input.fail(top.path_of("frames"), "at least one frame", describe_json(frames));
  // Every check measures time as frame x interval.
  if (!std::isfinite(static_cast<double>(r.frames.back()) * r.frame_interval)) {
    input.fail(top.path_of("frame_interval"),
               "an interval that puts the last frame (" + std::to_string(r.frames.back()) +
                   ") at a finite time",
               describe_json(*top.find("frame_interval")));
  }
}

// One run of baseline.json and its states file, which must be a file of its own in
// DIR/states. `states_budget` is what the decoded states of the runs still to be read
// may take.
RunResult read_run(const JsonObject& run, const RegressResult& r, const fs::path& dir,
                   std::set<std::string>& states_names, std::size_t& states_budget) {
  const JsonInput& input = run.input();
  RunResult rr;
  // Text a person reads in a failure, printed escaped: the baseline is untrusted input.
  rr.label = printable(run.text("label"));
  rr.solver = printable(run.text("solver"));
  rr.spec = printable(run.text("spec"));
  rr.status = run.text("status");
  if (rr.status != "ok" && rr.status != "failed") {
    input.fail(run.path_of("status"), "\"ok\" or \"failed\"", describe_json(*run.find("status")));
  }
  rr.failure = printable(run.text("failure"));
  rr.last_frame = run.integer("last_frame", 0, r.frames.back());
  const JsonObject hashes = run.object("final_state_sha256");
  const std::string& precision = r.provenance.bullet_precision;
  const json& own = hashes.require(precision, "a SHA-256 in hex");
  if (!is_sha256_hex(own))
    input.fail(hashes.path_of(precision), "a SHA-256 in hex", describe_json(own));
  rr.final_state_sha256 = own.get<std::string>();
  const std::string name = run.text("states");
  if (!safe_states_name(name)) {
    input.fail(run.path_of("states"), "a file name NAME.bin of letters, digits and - _ + = .",
               describe_json(*run.find("states")));
  }
  if (!states_names.insert(name).second) {
    input.fail(run.path_of("states"), "a states file of this run's own",
               describe_json(*run.find("states")));
  }
  const std::string states_path = (dir / "states" / name).string();
  rr.states = decode_compact_states(read_bytes(dir / "states" / name, kMaxStatesBytes), r.vertices,
                                    states_path, states_budget);
  const std::size_t used = rr.states.size() * (16 + 6 * r.vertices);
  states_budget -= std::min(states_budget, used);
  for (const CompactFrame& f : rr.states) {
    if (f.frame < 0 || f.frame > rr.last_frame) {
      throw BadInput(states_path + ": frame " + std::to_string(f.frame) +
                     " outside the run's frames 0 to " + std::to_string(rr.last_frame));
    }
  }
  if (r.find_run(rr.label) != nullptr) {
    input.fail(run.path_of("label"), "a label used once", describe_json(*run.find("label")));
  }
  return rr;
}

void read_runs(const JsonObject& top, const fs::path& dir, RegressResult& r) {
  const json& runs = top.array("runs", kMaxRuns);
  // Decoded states of all runs together stay within one budget, so that a hostile baseline
  // cannot make many runs decode large payloads.
  std::size_t states_budget = kMaxDecodedStates;
  std::set<std::string> states_names;
  if (runs.empty()) top.input().fail(top.path_of("runs"), "at least one run", describe_json(runs));
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const JsonObject run(top.input(), runs[i], top.path_of("runs") + "/" + std::to_string(i));
    r.runs.push_back(read_run(run, r, dir, states_names, states_budget));
  }
}

void read_figures(const JsonObject& top, RegressResult& r) {
  const json& figures = top.array("figures", kMaxFigures);
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const JsonObject f(top.input(), figures[i], top.path_of("figures") + "/" + std::to_string(i));
    FigureSeries s;
    s.owner = printable(f.text("owner"));
    s.figure = std::string(current_figure_name(f.text("figure")));  // an old name as now
    s.unit = f.text("unit");
    s.spreads = spreads_from(f, "spreads", NumberRange::at_least(0.0));
    const json& values = f.array("values", r.frames.size());
    for (std::size_t k = 0; k < values.size(); ++k) {
      s.values.push_back(
          stored_figure(f.input(), values[k], f.path_of("values") + "/" + std::to_string(k)));
    }
    r.series.push_back(std::move(s));
  }
}

// A stored picture's file: every run side by side at the baseline's own panel size, read
// up to the bound its size gives. Anything else is not the picture this baseline made, and
// a check against it would fail for no change.
render::Image read_picture_file(const JsonObject& top, const fs::path& dir, const RegressResult& r,
                                const std::string& name) {
  const int panels = static_cast<int>(r.runs.size());
  const std::uint64_t width = static_cast<std::uint64_t>(panels) * r.settings.picture_width;
  if (width > kMaxBaselinePictureWidth) {
    top.input().fail(top.path_of("runs"),
                     "at most " + std::to_string(kMaxBaselinePictureWidth) +
                         " px of panels side by side (settings/picture_width each)",
                     std::to_string(panels) + " runs");
  }
  const int expected_width = render::side_by_side_width(panels, r.settings.picture_width);
  const int expected_height = r.settings.picture_height;
  const fs::path file = dir / name;
  // A PNG is never much larger than its pixels: three bytes each and a filter byte a row.
  const std::uint64_t raw = (3ull * expected_width + 1) * expected_height;
  const std::string bytes = read_bytes(file, 2 * raw + (64u << 10));
  render::Image image = render::decode_png(bytes, file.string());
  if (image.width != expected_width || image.height != expected_height) {
    throw BadInput(file.string() + ": expected " + std::to_string(expected_width) + " x " +
                   std::to_string(expected_height) + " pixels, " + std::to_string(panels) +
                   (panels == 1 ? " run" : " runs") +
                   " side by side at baseline.json's /settings/picture_width x "
                   "picture_height, got " +
                   std::to_string(image.width) + " x " + std::to_string(image.height));
  }
  return image;
}

// One entry of /pictures: its frame, reason, spread and file.
StoredPicture read_picture_entry(const JsonObject& top, const JsonObject& entry,
                                 const fs::path& dir, const RegressResult& r) {
  StoredPicture p;
  p.frame = entry.integer("frame", 0, r.frames.back());
  p.reason = printable(entry.text("reason"));
  p.spreads = spreads_from(entry, "spreads", NumberRange::closed(0.0, 1.0));
  // The name is the frame's, never a path the file chooses.
  const std::string expected = picture_file_name(p.frame);
  p.file = entry.text("file");
  if (p.file != expected) {
    entry.input().fail(entry.path_of("file"), "\"" + expected + "\"",
                       describe_json(*entry.find("file")));
  }
  p.image = read_picture_file(top, dir, r, p.file);
  return p;
}

// One per reason a frame is pictured (mid-fall or mid-run, largest difference, last frame):
// each picture may be as large as its panels allow, so their count bounds what is decoded.
constexpr std::size_t kMaxPictures = 3;

// /pictures, the pictures in increasing frame order.
void read_pictures(const JsonObject& top, const fs::path& dir, RegressResult& r) {
  const JsonInput& input = top.input();
  const json& list = top.array("pictures", kMaxPictures);
  if (list.empty())
    input.fail(top.path_of("pictures"), "at least one picture", describe_json(list));
  for (std::size_t i = 0; i < list.size(); ++i) {
    const JsonObject entry(input, list[i], top.path_of("pictures") + "/" + std::to_string(i));
    StoredPicture p = read_picture_entry(top, entry, dir, r);
    if (!r.pictures.empty() && p.frame <= r.pictures.back().frame) {
      input.fail(entry.path_of("frame"), "frames in increasing order",
                 describe_json(*entry.find("frame")));
    }
    r.pictures.push_back(std::move(p));
  }
}
}  // namespace

std::string picture_file_name(std::int64_t frame) {
  return "picture_" + std::to_string(frame) + ".png";
}

std::string file_name_of(const std::string& label) {
  std::string name;
  for (char c : label) name += safe_file_char(c) ? c : '_';
  return name;
}

std::string state_sha256(std::int64_t frame, std::span<const Vec3> positions,
                         std::span<const Vec3> velocities) {
  Sha256 sha;
  sha.add_le64(positions.size());
  sha.add_le64(static_cast<std::uint64_t>(frame));
  for (const auto& list : {positions, velocities}) {
    for (const Vec3& v : list) {
      for (int i = 0; i < 3; ++i) sha.add_double(v[i]);
    }
  }
  return sha.hex_digest();
}

std::string file_sha256(const fs::path& path) {
  const std::string bytes = read_bytes(path, kMaxBaselineJsonBytes);
  Sha256 sha;
  sha.add(bytes.data(), bytes.size());
  return sha.hex_digest();
}

fs::path baseline_dir(const fs::path& baselines, const std::string& scene_name) {
  return baselines / scene_name;
}

void write_baseline(const fs::path& dir, const RegressResult& result) {
  for (const StoredPicture& p : result.pictures) {
    if (p.image.width > kMaxBaselinePictureWidth || p.image.height > kMaxBaselinePictureWidth) {
      throw std::invalid_argument("write_baseline: a picture wider than read_png reads back");
    }
  }
  json runs = json::array();
  std::set<std::string> taken;
  std::vector<std::pair<std::string, std::string>> states;  // file name, bytes
  for (const RunResult& r : result.runs) {
    const std::string name = states_file_name(r.label, taken);
    states.emplace_back(name, encode_compact_states(r.states));
    json frames = json::array();
    for (const CompactFrame& f : r.states) frames.push_back(f.frame);
    runs.push_back(
        {{"label", r.label},
         {"solver", r.solver},
         {"spec", r.spec},
         {"status", r.status},
         {"failure", r.failure},
         {"last_frame", r.last_frame},
         {"final_state_sha256", {{result.provenance.bullet_precision, r.final_state_sha256}}},
         {"states", name},
         {"state_frames", frames}});
  }
  // One line per figure and per run, so that a changed figure is one changed line.
  std::string text = "{\n";
  const auto field = [&text](const std::string& key, const json& value, bool last = false) {
    text += "  " + json(key).dump() + ": " + value.dump() + (last ? "\n" : ",\n");
  };
  field("format", kFormat);
  field("scene", result.scene);
  field("scene_name", result.scene_name);
  field("scene_sha256", result.scene_sha256);
  field("provenance", provenance_json(result.provenance));
  field("settings", settings_json(result.settings));
  field("frame_interval", result.frame_interval);
  field("vertices", result.vertices);
  field("frames", result.frames);
  text += "  \"runs\": [\n";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    text += "    " + runs[i].dump() + (i + 1 < runs.size() ? ",\n" : "\n");
  }
  text += "  ],\n  \"figures\": [\n";
  for (std::size_t i = 0; i < result.series.size(); ++i) {
    const FigureSeries& s = result.series[i];
    const json line = {{"owner", s.owner},
                       {"figure", s.figure},
                       {"unit", s.unit},
                       {"spreads", spreads_json(s.spreads)},
                       {"values", values_json(s.values)}};
    text += "    " + line.dump() + (i + 1 < result.series.size() ? ",\n" : "\n");
  }
  // Each picture's file is named by its frame.
  text += "  ],\n  \"pictures\": [\n";
  for (std::size_t i = 0; i < result.pictures.size(); ++i) {
    const StoredPicture& p = result.pictures[i];
    const json line = {{"file", picture_file_name(p.frame)},
                       {"frame", p.frame},
                       {"reason", p.reason},
                       {"spreads", spreads_json(p.spreads)}};
    text += "    " + line.dump() + (i + 1 < result.pictures.size() ? ",\n" : "\n");
  }
  text += "  ]\n}\n";

  // Everything is written beside the old baseline, then swapped in whole, so that a reader
  // never sees a new baseline.json with old states, nor no baseline.
  const fs::path fresh =
      dir.parent_path() / (dir.filename().string() + ".tmp-" + std::to_string(getpid()));
  const RemoveOnSignal remove_on_signal(fresh, RemoveOnSignal::Kind::directory);
  try {
    fs::remove_all(fresh);
    fs::create_directories(fresh / "states");
    write_file_atomically(fresh / "baseline.json", text);
    for (const auto& [name, bytes] : states) write_file_atomically(fresh / "states" / name, bytes);
    for (const StoredPicture& p : result.pictures) {
      render::write_png(fresh / picture_file_name(p.frame), p.image);
    }
    swap_in_directory(fresh, dir);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(fresh, ignored);
    throw;
  }
}

RegressResult read_baseline(const fs::path& dir) {
  const fs::path file = dir / "baseline.json";
  std::error_code error;
  if (!fs::exists(file, error)) {  // anything else there is refused by what it is, unread
    throw BadInput(file.string() + ": no baseline (make one with clothcmp regress SCENE --update)");
  }
  json j;
  try {
    j = json::parse(read_bytes(file, kMaxBaselineJsonBytes));
  } catch (const json::exception& error) {  // a parse error, or a number beyond a double
    throw BadInput(file.string() + ": not JSON: " + std::string(error.what()));
  }
  const JsonInput input(file.string());
  const JsonObject top(input, j, "");
  RegressResult r;
  read_header(top, r);
  read_runs(top, dir, r);
  read_figures(top, r);
  read_pictures(top, dir, r);
  return r;
}
}  // namespace clothcmp
