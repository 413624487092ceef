#include "compare/regress/baseline.h"

#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>

#include "bullet_ref/bullet_ref.h"
#include "compare/draw/render.h"
#include "compare/regress/image_diff.h"
#include "core/metrics.h"
#include "core/run_files.h"

#ifndef CLOTHCMP_BUILD_FLAGS
#define CLOTHCMP_BUILD_FLAGS "unknown"
#endif

namespace clothcmp {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kFormat = "clothcmp-baseline/1";
constexpr std::uintmax_t kMaxBaselineJsonBytes = 64u << 20;
constexpr std::uintmax_t kMaxStatesBytes = 64u << 20;
constexpr std::size_t kMaxDecodedStates = std::size_t{128} << 20;  // all runs' payloads
constexpr int kMaxPictureWidth = 8192;                             // what read_png accepts
constexpr std::size_t kMaxVertices = std::size_t{1} << 24;
constexpr std::size_t kMaxFrames = 1000000;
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

// Adds `build` to `builds` unless it is there already.
void add_build(std::vector<std::string>& builds, const std::string& build) {
  if (std::find(builds.begin(), builds.end(), build) == builds.end()) builds.push_back(build);
}

std::vector<std::int64_t> sampled_frames(std::int64_t last, int every) {
  std::vector<std::int64_t> frames;
  for (std::int64_t f = 0; f < last; f += every) frames.push_back(f);
  frames.push_back(last);
  return frames;
}

// Every run figure of one frame, in kRunFigures' order.
std::array<double, std::size(kRunFigures)> figures_of_run(const SampledRun& run, const Model& model,
                                                          std::size_t frame) {
  const FrameSample& sample = run.record.samples[frame];
  const Vec3 com = centre_of_mass(model, run.positions[frame]);
  return {com.x(),
          com.y(),
          com.z(),
          sample.energies.kinetic,
          sample.energies.elastic,
          sample.energies.gravitational,
          sample.energies.total(),
          sample.figures.max_penetration,
          sample.figures.max_strain};
}

const char* unit_of_run_figure(std::string_view figure) {
  if (figure.starts_with("com_") || figure == "max_penetration") return "m";
  if (figure == "max_strain") return "1";
  return "J";
}

double figure_of_pair(const PairMetrics& metrics, std::string_view figure) {
  if (figure == "vertex_rms") return metrics.vertex.rms;
  if (figure == "vertex_max") return metrics.vertex.max;
  if (figure == "chamfer") return metrics.surface.chamfer;
  return metrics.centre_offset;
}

render::Image side_by_side_picture(const Model& model, const std::vector<SampledRun>& runs,
                                   std::int64_t frame, const RegressDef& settings,
                                   double frame_interval) {
  render::RenderOptions options;
  options.panel_width = settings.picture_width;
  options.panel_height = settings.picture_height;
  render::Renderer renderer(options);
  std::vector<render::Panel> panels;
  char time[32];
  std::snprintf(time, sizeof time, "   t = %.3f s", static_cast<double>(frame) * frame_interval);
  for (const SampledRun& run : runs) {
    panels.push_back({run.positions[static_cast<std::size_t>(frame)], run.record.label + time, {}});
  }
  return renderer.side_by_side(model, panels,
                               render::camera_for_panels(model, panels, renderer.options()));
}

// ---- reading a baseline back: every field checked, naming the file and the JSON path.

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  [[noreturn]] void fail(const std::string& path, const std::string& expected,
                         const json* got) const {
    // Never dump a structured value whole: a hostile one nests deep enough to overflow the
    // stack of a recursive dump.
    std::string shown = got == nullptr ? "nothing"
                        : got->is_array()
                            ? "an array of " + std::to_string(got->size()) + " entries"
                        : got->is_object() ? "an object of " + std::to_string(got->size()) + " keys"
                                           : got->dump();
    if (shown.size() > 60) shown = shown.substr(0, 57) + "...";
    throw BadInput(file_ + ": " + path + ": expected " + expected + ", got " + shown);
  }
  const json& member(const json& object, const std::string& path, const char* key) const {
    if (!object.is_object()) fail(path, "an object", &object);
    const auto it = object.find(key);
    if (it == object.end()) fail(path + "/" + key, "a value", nullptr);
    return *it;
  }
  std::string text(const json& object, const std::string& path, const char* key) const {
    const json& value = member(object, path, key);
    if (!value.is_string()) fail(path + "/" + key, "a string", &value);
    return value.get<std::string>();
  }
  bool boolean(const json& object, const std::string& path, const char* key) const {
    const json& value = member(object, path, key);
    if (!value.is_boolean()) fail(path + "/" + key, "true or false", &value);
    return value.get<bool>();
  }
  // A number; null reads as NaN and "inf" / "-inf" as infinities (how values_json
  // writes what JSON has no number for).
  double number(const json& value, const std::string& path) const {
    if (value.is_null()) return std::numeric_limits<double>::quiet_NaN();
    if (value == "inf") return std::numeric_limits<double>::infinity();
    if (value == "-inf") return -std::numeric_limits<double>::infinity();
    if (!value.is_number()) fail(path, "a number, null, \"inf\" or \"-inf\"", &value);
    return value.get<double>();
  }
  double number(const json& object, const std::string& path, const char* key) const {
    return number(member(object, path, key), path + "/" + key);
  }
  std::int64_t integer(const json& value, const std::string& path, std::int64_t lo,
                       std::int64_t hi) const {
    if (!value.is_number_integer() || value.get<std::int64_t>() < lo ||
        value.get<std::int64_t>() > hi) {
      fail(path, "an integer from " + std::to_string(lo) + " to " + std::to_string(hi), &value);
    }
    return value.get<std::int64_t>();
  }
  std::int64_t integer(const json& object, const std::string& path, const char* key,
                       std::int64_t lo, std::int64_t hi) const {
    return integer(member(object, path, key), path + "/" + key, lo, hi);
  }
  const json& array(const json& object, const std::string& path, const char* key,
                    std::size_t max_size) const {
    const json& value = member(object, path, key);
    if (!value.is_array() || value.size() > max_size) {
      fail(path + "/" + key, "an array of at most " + std::to_string(max_size) + " entries",
           &value);
    }
    return value;
  }
  std::vector<std::string> texts(const json& object, const std::string& path,
                                 const char* key) const {
    const json& list = array(object, path, key, 1000);
    std::vector<std::string> out;
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (!list[i].is_string())
        fail(path + "/" + key + "/" + std::to_string(i), "a string", &list[i]);
      out.push_back(list[i].get<std::string>());
    }
    return out;
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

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

RegressDef settings_from(const Reader& in, const json& j, const std::string& path) {
  RegressDef s;
  s.every_frames = static_cast<int>(in.integer(j, path, "every_frames", 1, INT_MAX));
  s.state_every_frames = static_cast<int>(in.integer(j, path, "state_every_frames", 1, INT_MAX));
  s.short_horizon = in.number(j, path, "short_horizon");
  s.tight_relative = in.number(j, path, "tight_relative");
  s.time_tolerance_frames = in.number(j, path, "time_tolerance_frames");
  s.picture_channel_tolerance =
      static_cast<int>(in.integer(j, path, "picture_channel_tolerance", 0, 255));
  s.picture_max_outside = in.number(j, path, "picture_max_outside");
  s.picture_width = static_cast<int>(in.integer(j, path, "picture_width", 16, 4096));
  s.picture_height = static_cast<int>(in.integer(j, path, "picture_height", 16, 4096));
  for (const char* key :
       {"short_horizon", "tight_relative", "time_tolerance_frames", "picture_max_outside"}) {
    const double v = in.number(j, path, key);
    if (!std::isfinite(v) || v < 0) in.fail(path + "/" + key, "a number >= 0", &j.at(key));
  }
  return s;
}

json provenance_json(const Provenance& p) {
  return {{"commit", p.commit},
          {"dirty", p.dirty},
          {"date", p.date},
          {"compiler", p.compiler},
          {"build", p.build},
          {"bullet_version", p.bullet_version},
          {"bullet_precision", p.bullet_precision}};
}

Provenance provenance_from(const Reader& in, const json& j, const std::string& path) {
  Provenance p;
  p.commit = in.text(j, path, "commit");
  p.dirty = in.boolean(j, path, "dirty");
  p.date = in.text(j, path, "date");
  p.compiler = in.text(j, path, "compiler");
  p.build = in.text(j, path, "build");
  p.bullet_version = static_cast<int>(in.integer(j, path, "bullet_version", 0, 100000));
  p.bullet_precision = in.text(j, path, "bullet_precision");
  return p;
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

std::string read_bytes(const fs::path& path, std::uintmax_t limit) {
  std::error_code error;
  const std::uintmax_t size = fs::file_size(path, error);
  if (error) throw BadInput(path.string() + ": cannot read: " + error.message());
  if (size > limit) {
    throw BadInput(path.string() + ": " + std::to_string(size) + " bytes, more than the " +
                   std::to_string(limit) + " a baseline file may have");
  }
  std::ifstream in(path, std::ios::binary);
  std::string bytes(static_cast<std::size_t>(size), '\0');
  if (!in.read(bytes.data(), static_cast<std::streamsize>(size))) {
    throw BadInput(path.string() + ": cannot read");
  }
  return bytes;
}

}  // namespace

std::string file_name_of(const std::string& label) {
  std::string name;
  for (char c : label) name += safe_file_char(c) ? c : '_';
  return name;
}

const FigureSeries* RegressResult::find(const std::string& name) const {
  for (const FigureSeries& s : series) {
    if (s.name() == name) return &s;
  }
  return nullptr;
}

const RunResult* RegressResult::find_run(const std::string& label) const {
  for (const RunResult& r : runs) {
    if (r.label == label) return &r;
  }
  return nullptr;
}

Provenance this_build() {
  Provenance p;
#if defined(__clang__)
  p.compiler = std::string("Clang ") + __clang_version__;
#elif defined(__GNUC__)
  p.compiler = std::string("GCC ") + __VERSION__;
#else
  p.compiler = "unknown";
#endif
  p.build = CLOTHCMP_BUILD_FLAGS;
  p.bullet_version = bullet_ref::bullet_version();
  p.bullet_precision = bullet_ref::uses_double_precision() ? "double" : "float";
  return p;
}

std::string build_id(const Provenance& p) {
  return p.compiler + "; " + p.build + "; Bullet " + std::to_string(p.bullet_version) + " " +
         p.bullet_precision;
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

MeasuredScene measure_scene(const std::string& scene_path, const MeasureOptions& options) {
  const SceneDef scene = load_scene(scene_path);
  std::vector<RunSpec> specs = scene.compare.runs;
  if (specs.empty()) specs = default_runs("regress's default runs");
  const std::vector<PreparedRun> prepared = prepare_runs(specs, scene);
  check_comparable(prepared);

  MeasuredScene measured;
  measured.model = std::make_shared<const Model>(build_model(scene));
  const Model& model = *measured.model;
  measured.runs = run_solvers(prepared, options.threads, options.progress, options.factory);
  const std::vector<PairSeries> pairs = compare_runs(model, measured.runs, options.threads);

  RegressResult& result = measured.result;
  result.scene = scene_path;
  result.scene_name = fs::path(scene_path).stem().string();
  result.scene_sha256 = file_sha256(scene_path);
  result.provenance = this_build();
  result.settings = scene.compare.regress;
  const std::int64_t last = scene.frame_count();
  RegressDef& settings = result.settings;
  if (settings.every_frames == 0)
    settings.every_frames = static_cast<int>(std::max<std::int64_t>(1, (last + 99) / 100));
  if (settings.state_every_frames == 0) {
    settings.state_every_frames = static_cast<int>(std::max<std::int64_t>(1, (last + 9) / 10));
  }
  if (settings.short_horizon == 0.0) settings.short_horizon = 0.5 * scene.simulation.duration;
  result.frame_interval = scene.frame_interval();
  result.vertices = model.initial_positions.size();
  result.frames = sampled_frames(last, settings.every_frames);

  std::int64_t picture_frame = last;
  for (const SampledRun& run : measured.runs) {
    RunResult r;
    r.label = run.record.label;
    r.solver = run.record.solver;
    r.spec = run.record.spec;
    r.status = run.record.failure.failed ? "failed" : "ok";
    r.failure = run.record.failure.failed ? failure_line(run.record) : "";
    r.last_frame = static_cast<std::int64_t>(run.positions.size()) - 1;
    picture_frame = std::min(picture_frame, r.last_frame);
    const auto end = static_cast<std::size_t>(r.last_frame);
    r.final_state_sha256 = state_sha256(r.last_frame, run.positions[end], run.velocities[end]);
    for (std::int64_t f : sampled_frames(r.last_frame, settings.state_every_frames)) {
      const auto& x = run.positions[static_cast<std::size_t>(f)];
      r.states.push_back({f, std::vector<Vec3>(x.begin(), x.end())});
    }
    const Model& run_model = run.model ? *run.model : model;
    const std::size_t first = result.series.size();
    for (std::string_view figure : kRunFigures) {
      result.series.push_back(
          {r.label, std::string(figure), unit_of_run_figure(figure), {}, 0.0, {}});
    }
    for (std::int64_t f : result.frames) {
      if (f > r.last_frame) break;
      const auto values = figures_of_run(run, run_model, static_cast<std::size_t>(f));
      for (std::size_t i = 0; i < values.size(); ++i)
        result.series[first + i].values.push_back(values[i]);
    }
    result.runs.push_back(std::move(r));
  }
  for (const PairSeries& pair : pairs) {
    for (std::string_view figure : kPairFigures) {
      FigureSeries s{pair.a + " vs " + pair.b, std::string(figure), "m", {}, 0.0, {}};
      std::size_t k = 0;
      for (std::int64_t f : result.frames) {
        while (k < pair.frames.size() && pair.frames[k] < f) ++k;
        if (k == pair.frames.size() || pair.frames[k] != f) break;
        s.values.push_back(figure_of_pair(pair.metrics[k], figure));
      }
      result.series.push_back(std::move(s));
    }
  }
  result.picture_frame = picture_frame;
  if (static_cast<long long>(settings.picture_width) *
          static_cast<long long>(measured.runs.size()) >
      kMaxPictureWidth - 100) {
    throw BadInput(scene_path + ": /compare/regress/picture_width: expected at most " +
                   std::to_string((kMaxPictureWidth - 100) / measured.runs.size()) + " px for " +
                   std::to_string(measured.runs.size()) + " runs side by side, got " +
                   std::to_string(settings.picture_width));
  }
  result.picture =
      side_by_side_picture(model, measured.runs, picture_frame, settings, result.frame_interval);
  return measured;
}

fs::path baseline_dir(const fs::path& baselines, const std::string& scene_name) {
  return baselines / scene_name;
}

void write_baseline(const fs::path& dir, const RegressResult& result) {
  if (result.picture.width > kMaxPictureWidth || result.picture.height > kMaxPictureWidth) {
    throw std::invalid_argument("write_baseline: a picture wider than read_png reads back");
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
                       {"spread", s.spread},
                       {"spread_builds", s.spread_builds},
                       {"values", values_json(s.values)}};
    text += "    " + line.dump() + (i + 1 < result.series.size() ? ",\n" : "\n");
  }
  text += "  ],\n";
  field("picture",
        json{{"file", "last_frame.png"},
             {"frame", result.picture_frame},
             {"spread", result.picture_spread},
             {"spread_builds", result.picture_spread_builds}},
        true);
  text += "}\n";

  // Everything is written beside the old baseline, then swapped in, so that a reader never
  // sees a new baseline.json with old states.
  const std::string suffix = ".tmp-" + std::to_string(getpid());
  const fs::path fresh = dir.parent_path() / (dir.filename().string() + suffix);
  const fs::path old =
      dir.parent_path() / (dir.filename().string() + ".old-" + std::to_string(getpid()));
  const RemoveOnSignal remove_on_signal(fresh, RemoveOnSignal::Kind::directory);
  try {
    fs::remove_all(fresh);
    fs::create_directories(fresh / "states");
    write_file_atomically(fresh / "baseline.json", text);
    for (const auto& [name, bytes] : states) write_file_atomically(fresh / "states" / name, bytes);
    render::write_png(fresh / "last_frame.png", result.picture);
    if (fs::exists(dir)) fs::rename(dir, old);
    fs::rename(fresh, dir);
    fs::remove_all(old);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(fresh, ignored);
    if (!fs::exists(dir, ignored) && fs::exists(old, ignored)) fs::rename(old, dir, ignored);
    throw;
  }
}

RegressResult read_baseline(const fs::path& dir) {
  const fs::path file = dir / "baseline.json";
  if (!fs::is_regular_file(file)) {
    throw BadInput(file.string() + ": no baseline (make one with clothcmp regress SCENE --update)");
  }
  const Reader in(file.string());
  json j;
  try {
    j = json::parse(read_bytes(file, kMaxBaselineJsonBytes));
  } catch (const json::parse_error& error) {
    throw BadInput(file.string() + ": not JSON: " + std::string(error.what()));
  }
  if (in.text(j, "", "format") != kFormat) {
    in.fail("/format", std::string("\"") + kFormat + "\"", &j.at("format"));
  }
  RegressResult r;
  r.scene = in.text(j, "", "scene");
  r.scene_name = in.text(j, "", "scene_name");
  r.scene_sha256 = in.text(j, "", "scene_sha256");
  r.provenance = provenance_from(in, in.member(j, "", "provenance"), "/provenance");
  r.settings = settings_from(in, in.member(j, "", "settings"), "/settings");
  r.frame_interval = in.number(j, "", "frame_interval");
  if (!std::isfinite(r.frame_interval) || r.frame_interval <= 0) {
    in.fail("/frame_interval", "a number > 0", &j.at("frame_interval"));
  }
  r.vertices = static_cast<std::size_t>(in.integer(j, "", "vertices", 1, kMaxVertices));
  const json& frames = in.array(j, "", "frames", kMaxFrames);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::int64_t f = in.integer(frames[i], "/frames/" + std::to_string(i), 0, INT32_MAX);
    if (!r.frames.empty() && f <= r.frames.back()) {
      in.fail("/frames/" + std::to_string(i), "frames in increasing order", &frames[i]);
    }
    r.frames.push_back(f);
  }
  if (r.frames.empty()) in.fail("/frames", "at least one frame", &frames);

  const json& runs = in.array(j, "", "runs", 1000);
  // Decoded states of all runs together stay within one budget, so that a hostile baseline
  // cannot make many runs decode large payloads.
  std::size_t states_budget = kMaxDecodedStates;
  std::set<std::string> states_names;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string path = "/runs/" + std::to_string(i);
    const json& run = runs[i];
    RunResult rr;
    rr.label = in.text(run, path, "label");
    rr.solver = in.text(run, path, "solver");
    rr.spec = in.text(run, path, "spec");
    rr.status = in.text(run, path, "status");
    if (rr.status != "ok" && rr.status != "failed") {
      in.fail(path + "/status", "\"ok\" or \"failed\"", &run.at("status"));
    }
    rr.failure = in.text(run, path, "failure");
    rr.last_frame = in.integer(run, path, "last_frame", 0, r.frames.back());
    const json& hashes = in.member(run, path, "final_state_sha256");
    const std::string hash_path = path + "/final_state_sha256";
    if (!hashes.is_object()) in.fail(hash_path, "an object {precision: hash}", &hashes);
    const auto own = hashes.find(r.provenance.bullet_precision);
    const auto is_hex = [](const std::string& text) {
      return text.size() == 64 && std::all_of(text.begin(), text.end(), [](char c) {
               return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
             });
    };
    if (own == hashes.end() || !own->is_string() || !is_hex(own->get<std::string>())) {
      in.fail(hash_path + "/" + r.provenance.bullet_precision, "a SHA-256 in hex", nullptr);
    }
    rr.final_state_sha256 = own->get<std::string>();
    const std::string name = in.text(run, path, "states");
    if (!safe_states_name(name)) {
      in.fail(path + "/states", "a file name NAME.bin of letters, digits and - _ + = .",
              &run.at("states"));
    }
    if (!states_names.insert(name).second) {
      in.fail(path + "/states", "a states file of this run's own", &run.at("states"));
    }
    const std::string states_path = (dir / "states" / name).string();
    rr.states = decode_compact_states(read_bytes(dir / "states" / name, kMaxStatesBytes),
                                      r.vertices, states_path, states_budget);
    const std::size_t used = rr.states.size() * (16 + 6 * r.vertices);
    states_budget -= std::min(states_budget, used);
    for (const CompactFrame& f : rr.states) {
      if (f.frame < 0 || f.frame > rr.last_frame) {
        throw BadInput(states_path + ": frame " + std::to_string(f.frame) +
                       " outside the run's frames 0 to " + std::to_string(rr.last_frame));
      }
    }
    if (r.find_run(rr.label) != nullptr)
      in.fail(path + "/label", "a label used once", &run.at("label"));
    r.runs.push_back(std::move(rr));
  }

  const json& figures = in.array(j, "", "figures", 100000);
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const std::string path = "/figures/" + std::to_string(i);
    const json& f = figures[i];
    FigureSeries s;
    s.owner = in.text(f, path, "owner");
    s.figure = in.text(f, path, "figure");
    s.unit = in.text(f, path, "unit");
    s.spread = in.number(f, path, "spread");
    if (!(s.spread >= 0) || !std::isfinite(s.spread))
      in.fail(path + "/spread", "a number >= 0", &f.at("spread"));
    s.spread_builds = in.texts(f, path, "spread_builds");
    const json& values = in.array(f, path, "values", r.frames.size());
    for (std::size_t k = 0; k < values.size(); ++k) {
      s.values.push_back(in.number(values[k], path + "/values/" + std::to_string(k)));
    }
    r.series.push_back(std::move(s));
  }

  const json& picture = in.member(j, "", "picture");
  r.picture_frame = in.integer(picture, "/picture", "frame", 0, r.frames.back());
  r.picture_spread = in.number(picture, "/picture", "spread");
  if (!(r.picture_spread >= 0 && r.picture_spread <= 1)) {
    in.fail("/picture/spread", "a fraction from 0 to 1", &picture.at("spread"));
  }
  r.picture_spread_builds = in.texts(picture, "/picture", "spread_builds");
  if (in.text(picture, "/picture", "file") != "last_frame.png") {
    in.fail("/picture/file", "\"last_frame.png\"", &picture.at("file"));
  }
  try {
    r.picture = render::read_png(dir / "last_frame.png");
  } catch (const std::runtime_error& error) {
    throw BadInput(std::string(error.what()));
  }
  return r;
}

void add_spread(RegressResult& result, const RegressResult& other) {
  if (other.frames != result.frames) {
    throw BadInput(other.scene_name +
                   ": the other build's result samples other frames than "
                   "this one (different regress settings?); measure both with the same scene");
  }
  const std::string other_build = build_id(other.provenance);
  if (other_build == build_id(result.provenance)) return;  // no spread between a build and itself
  for (FigureSeries& s : result.series) {
    const FigureSeries* o = other.find(s.name());
    if (o == nullptr) continue;
    // The band the other build needs to pass the tube of the measured class: how far each
    // of its values lies outside this build's values within the tube's time window. A
    // contact that comes a frame earlier there is the tube's to absorb, not the band's.
    const double window = result.settings.time_tolerance_frames * result.frame_interval;
    const std::size_t n = std::min(s.values.size(), o->values.size());
    for (std::size_t k = 0; k < n; ++k) {
      const double b = o->values[k];
      const double t = result.time_of(result.frames[k]);
      // This build's curve (piecewise linear, as the tube reads it) over [t - window,
      // t + window]: its samples inside and its values at the two ends.
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      bool nan_here = false;
      const auto take = [&](double v) {
        nan_here |= std::isnan(v);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      };
      for (std::size_t m = 0; m < s.values.size(); ++m) {
        const double tm = result.time_of(result.frames[m]);
        if (std::abs(tm - t) <= window + 1e-12) take(s.values[m]);
        if (m + 1 < s.values.size()) {
          const double tn = result.time_of(result.frames[m + 1]);
          for (const double end : {t - window, t + window}) {
            if (end > tm && end < tn) {
              const double w = (end - tm) / (tn - tm);
              take(s.values[m] + w * (s.values[m + 1] - s.values[m]));
            }
          }
        }
      }
      if (std::isnan(b) && nan_here) continue;
      const double d = std::max({0.0, b - hi, lo - b});
      // A figure one build cannot compute is no spread to widen a band by.
      if (std::isfinite(d)) s.spread = std::max(s.spread, d);
    }
    add_build(s.spread_builds, other_build);
  }
  if (other.picture.width == result.picture.width &&
      other.picture.height == result.picture.height) {
    const ImageDiff diff =
        diff_images(other.picture, result.picture, result.settings.picture_channel_tolerance);
    if (diff.pixels > 0) {
      result.picture_spread =
          std::max(result.picture_spread,
                   static_cast<double>(diff.pixels_outside) / static_cast<double>(diff.pixels));
    }
    add_build(result.picture_spread_builds, other_build);
  }
}

void keep_spread(RegressResult& result, const RegressResult& older) {
  for (FigureSeries& s : result.series) {
    const FigureSeries* o = older.find(s.name());
    if (o == nullptr) continue;
    s.spread = std::max(s.spread, o->spread);
    for (const std::string& b : o->spread_builds) add_build(s.spread_builds, b);
  }
  result.picture_spread = std::max(result.picture_spread, older.picture_spread);
  for (const std::string& b : older.picture_spread_builds)
    add_build(result.picture_spread_builds, b);
}

}  // namespace clothcmp
