#include "compare/run/resources.h"

#include <sys/stat.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/frame_store.h"
#include "core/text.h"

namespace clothcmp {
namespace {

constexpr const char* kSavedRun = "saved";     // solver name of a run read back from disk
constexpr std::uint64_t kSavedRunBytes = 500;  // per vertex: its model only
constexpr std::uint64_t kVertexStateBytes = 2 * 3 * sizeof(double);  // position, velocity

// The entry whose figures estimate a run: its solver's, or for a name no solver has (the
// run is refused when prepared, after the estimate) the registry's first.
const SolverEntry& estimated_entry(const std::string& solver) {
  const SolverEntry* entry = find_solver(solver);
  return entry ? *entry : solver_registry().front();
}

std::uint64_t solver_bytes_per_vertex(const RunFootprint& run) {
  if (run.solver == kSavedRun) return kSavedRunBytes;
  return estimated_entry(run.solver).bytes_per_vertex(run.options);
}

// Whether `value` has the JSON type of option `o` (its range unchecked).
bool of_option_type(const OptionSpec& o, const nlohmann::json& value) {
  switch (o.type) {
    case OptionType::boolean:
      return value.is_boolean();
    case OptionType::choice:
      return value.is_string();
    case OptionType::integer:
      return value.is_number_integer();
    case OptionType::number:
      return value.is_number();
  }
  return false;
}

// The options of `spec` as known before it is prepared (RunFootprint::options).
OptionValues footprint_options(const SceneDef& scene, const RunSpec& spec) {
  OptionValues options;
  const SolverEntry& entry = estimated_entry(spec.solver);
  for (const OptionSpec& o : entry.options) options[o.name] = o.default_of(scene);
  for (const auto& [key, value] : spec.options) {
    const OptionSpec* o = find_option(entry, key);
    if (o != nullptr && of_option_type(*o, value)) options[o->name] = value;
  }
  return options;
}

// Saturating arithmetic: an estimate that overflows is "more than any machine has".
std::uint64_t add(std::uint64_t a, std::uint64_t b) {
  std::uint64_t sum = 0;
  return __builtin_add_overflow(a, b, &sum) ? UINT64_MAX : sum;
}
std::uint64_t mul(std::uint64_t a, std::uint64_t b) {
  std::uint64_t product = 0;
  return __builtin_mul_overflow(a, b, &product) ? UINT64_MAX : product;
}
std::uint64_t count(std::int64_t value) {
  return value > 0 ? static_cast<std::uint64_t>(value) : 0;
}

// Bytes of a states.bin record and of an OBJ of the mesh (at most 24 characters per
// coordinate, two triangles of three 8-digit indices per vertex).
std::uint64_t states_record_bytes(std::int64_t vertices) {
  return add(20, mul(count(vertices), kVertexStateBytes));
}
std::uint64_t obj_bytes(std::int64_t vertices) { return add(64, mul(count(vertices), 140)); }

}  // namespace

std::uint64_t parse_size(const std::string& text, const std::string& flag) {
  const auto refuse = [&] {
    return BadInput(flag +
                    ": expected a size such as 800M, 4G or 1.5T (bytes, or K, M, G, T as "
                    "powers of 1024), got \"" +
                    text + "\"");
  };
  std::size_t used = 0;
  double number = 0.0;
  try {
    number = std::stod(text, &used);
  } catch (const std::exception&) {
    throw refuse();
  }
  std::string unit = text.substr(used);
  for (char& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (!unit.empty() && unit.front() == ' ') unit.erase(0, 1);
  int power = -1;
  const char* const units[] = {"", "K", "M", "G", "T"};
  for (int p = 0; p < 5; ++p) {
    const std::string u = units[p];
    if (unit == u || (p > 0 && (unit == u + "B" || unit == u + "IB"))) power = p;
  }
  if (unit == "B") power = 0;
  if (power < 0 || !std::isfinite(number) || number <= 0.0) throw refuse();
  const double bytes = number * std::pow(1024.0, power);
  if (bytes >= 1.8e19) throw refuse();
  return static_cast<std::uint64_t>(bytes);
}

std::string format_size(std::uint64_t bytes) {
  if (bytes == UINT64_MAX) return "more than 16 EiB";
  const char* const units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1024.0 && unit < 6) {
    value /= 1024.0;
    ++unit;
  }
  if (unit == 0) return std::to_string(bytes) + " bytes";
  return format_text(value < 10.0    ? "%.2f %s"
                     : value < 100.0 ? "%.1f %s"
                                     : "%.0f %s",
                     value, units[unit]);
}

std::uint64_t available_memory() {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::uint64_t kib = 0;
  std::string unit;
  while (meminfo >> key >> kib >> unit) {
    if (key == "MemAvailable:") return mul(kib, 1024);
  }
  return 0;
}

namespace {

// `path` made absolute, or its nearest existing parent: where a file written there would
// go. Empty when the current directory cannot be read.
std::filesystem::path nearest_existing(const std::filesystem::path& path) {
  std::error_code error;
  std::filesystem::path at = std::filesystem::absolute(path, error);
  if (error) return {};
  while (!std::filesystem::exists(at, error) && at.has_parent_path() && at != at.parent_path()) {
    at = at.parent_path();
  }
  return at;
}

// Whether `a` and `b` (or their nearest existing parents) are on one file system.
bool same_file_system(const std::filesystem::path& a, const std::filesystem::path& b) {
  struct stat sa {};
  struct stat sb {};
  const std::filesystem::path at_a = nearest_existing(a), at_b = nearest_existing(b);
  return !at_a.empty() && !at_b.empty() && stat(at_a.c_str(), &sa) == 0 &&
         stat(at_b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev;
}

}  // namespace

std::uint64_t available_disk(const std::filesystem::path& path) {
  const std::filesystem::path at = nearest_existing(path);
  struct statvfs fs {};
  if (at.empty() || statvfs(at.c_str(), &fs) != 0) return 0;
  return mul(fs.f_bavail, fs.f_frsize);
}

std::vector<RunFootprint> footprints(const SceneDef& scene, const std::vector<RunSpec>& specs) {
  std::vector<RunFootprint> runs;
  for (const RunSpec& spec : specs) {
    RunFootprint run;
    run.solver = spec.solver;
    run.label = spec.label;
    run.options = footprint_options(scene, spec);
    run.vertices = std::int64_t{scene.cloth.num_width_points} * scene.cloth.num_height_points;
    run.frames = std::int64_t{scene.frame_count()} + 1;
    run.forensic_states = scene.stability.forensic_states;
    runs.push_back(run);
  }
  return runs;
}

std::uint64_t run_memory(const RunFootprint& run) {
  const std::uint64_t per_vertex =
      add(solver_bytes_per_vertex(run),
          mul(add(count(run.forensic_states), 2), kVertexStateBytes));  // ring, frame, copy
  return mul(count(run.vertices), per_vertex);
}

namespace {

// The lead-up a failed run writes (forensics.bin: its stability ring).
std::uint64_t lead_up_bytes(const RunFootprint& run) {
  return mul(count(run.forensic_states), states_record_bytes(run.vertices));
}

}  // namespace

ResourceNeed run_need(const RunFootprint& run, std::int64_t frames_stored, bool obj_sequence) {
  ResourceNeed need;
  need.memory = add(kProcessBaseBytes, add(run_memory(run), obj_bytes(run.vertices)));
  need.output = add(24, mul(count(frames_stored), states_record_bytes(run.vertices)));
  need.output = add(need.output, obj_bytes(run.vertices));      // final.obj
  need.output = add(need.output, mul(count(run.frames), 400));  // frames.csv
  need.output = add(need.output, lead_up_bytes(run));
  if (obj_sequence) need.output = add(need.output, mul(count(run.frames), obj_bytes(run.vertices)));
  need.detail = format_text("a run of %lld vertices and %lld frames with %s",
                            static_cast<long long>(run.vertices),
                            static_cast<long long>(run.frames), run.solver.c_str());
  return need;
}

ResourceNeed runs_need(const std::vector<RunFootprint>& runs, int concurrent, bool built_at_once,
                       bool hold_frames, std::uint64_t output_per_run, std::uint64_t output_fixed) {
  ResourceNeed need;
  std::vector<std::uint64_t> memory;
  std::int64_t vertices = 0, frames = 0;
  for (const RunFootprint& run : runs) {
    memory.push_back(run_memory(run));
    if (hold_frames) {
      need.scratch =
          add(need.scratch, mul(mul(count(run.frames), count(run.vertices)), kVertexStateBytes));
    }
    need.output = add(need.output, output_per_run);
    vertices = std::max(vertices, run.vertices);
    frames = std::max(frames, run.frames);
  }
  // Built at once: every solver lives from the start; otherwise the dearest `concurrent`.
  std::sort(memory.begin(), memory.end(), std::greater<>());
  const std::size_t alive =
      built_at_once ? memory.size()
                    : std::min(memory.size(), static_cast<std::size_t>(std::max(concurrent, 1)));
  need.memory = kProcessBaseBytes;
  for (std::size_t k = 0; k < alive; ++k) need.memory = add(need.memory, memory[k]);
  // The metrics read a frame of every run per thread at a time.
  need.memory =
      add(need.memory, mul(mul(count(vertices), kVertexStateBytes),
                           mul(runs.size(), static_cast<std::uint64_t>(std::max(concurrent, 1)))));
  need.output = add(need.output, output_fixed);
  need.detail =
      format_text("%zu runs of up to %lld vertices and %lld frames, %zu built at once", runs.size(),
                  static_cast<long long>(vertices), static_cast<long long>(frames), alive);
  return need;
}

ResourceNeed saved_runs_need(const SceneDef& scene, std::size_t count, int concurrent,
                             std::uint64_t output_fixed) {
  RunFootprint saved = footprints(scene, {RunSpec{}}).front();
  saved.solver = kSavedRun;
  saved.options.clear();
  return runs_need(std::vector<RunFootprint>(count, saved), concurrent, false, true, 0,
                   output_fixed);
}

ResourceNeed suite_need(const std::vector<RunFootprint>& runs, int concurrent) {
  std::uint64_t output = 16ull << 20;  // the tables, generously
  for (const RunFootprint& run : runs) output = add(output, lead_up_bytes(run));
  return runs_need(runs, concurrent, false, false, 0, output);
}

ResourceNeed pictures_need(const PictureFootprint& pictures) {
  // Bytes per pixel, measured with OSMesa (docs/hardening.md): the buffer's RGBA, Mesa's
  // colour and depth-stencil buffers; a texel decoded as RGB, in GL as RGBA with its
  // mipmaps (4/3) and Mesa's copy of them; a picture's RGB.
  constexpr std::uint64_t kOffscreenBytes = 12, kTexelBytes = 12, kPictureBytes = 3;
  const std::uint64_t side = count(pictures.supersample);
  const std::uint64_t panel = mul(count(pictures.panel_width), count(pictures.panel_height));
  const std::uint64_t offscreen = mul(mul(panel, mul(side, side)), kOffscreenBytes);
  // A panel, the side-by-side picture and its PNG (at most about the picture's size).
  const std::uint64_t images =
      mul(mul(panel, kPictureBytes), add(mul(2, static_cast<std::uint64_t>(pictures.panels)), 1));
  ResourceNeed need;
  need.memory = add(kProcessBaseBytes,
                    add(offscreen, add(images, mul(pictures.texture_pixels, kTexelBytes))));
  need.detail = format_text("%zu panel%s of %d x %d px drawn at %dx", pictures.panels,
                            pictures.panels == 1 ? "" : "s", pictures.panel_width,
                            pictures.panel_height, pictures.supersample);
  if (pictures.texture_pixels > 0) {
    need.detail += format_text(", a texture of %llu pixels",
                               static_cast<unsigned long long>(pictures.texture_pixels));
  }
  need.remedy = "use a smaller --panel-size or --texture";
  return need;
}

ResourceLimits resource_limits(std::uint64_t max_memory, std::uint64_t max_disk,
                               const std::filesystem::path& output_dir) {
  ResourceLimits limits;
  if (max_memory > 0) {
    limits.memory = max_memory;
    limits.memory_source = "--max-memory";
  } else {
    limits.memory = available_memory();
    limits.memory_source = "MemAvailable in /proc/meminfo";
  }
  const std::filesystem::path scratch = scratch_directory();
  if (max_disk > 0) {
    limits.scratch_disk = limits.output_disk = max_disk;
    limits.scratch_source = limits.output_source = "--max-disk";
    limits.one_disk = true;  // one budget for both
  } else {
    limits.one_disk = same_file_system(scratch, output_dir);
    limits.scratch_disk = available_disk(scratch);
    limits.output_disk = available_disk(output_dir);
    limits.scratch_source = "free on " + scratch.string() + " ($TMPDIR)";
    limits.output_source = "free on " + output_dir.string();
  }
  return limits;
}

void check_resources(const ResourceNeed& need, const ResourceLimits& limits,
                     const std::string& what) {
  const auto refuse = [&](const char* kind, std::uint64_t needed, std::uint64_t available,
                          const std::string& source, const char* flag) {
    const bool given = source.starts_with("--");
    throw BadInput(what + " needs about " + format_size(needed) + " of " + kind + " (" +
                   need.detail + "), over the " + format_size(available) +
                   (given ? " allowed (" : " available (") + source + "); " +
                   (need.remedy.empty()
                        ? "use a smaller grid (cloth.num_width_points, num_height_points), a "
                          "shorter duration or fewer runs"
                        : need.remedy) +
                   ", or " + (given ? "raise " : "set ") + flag + " to start anyway");
  };
  if (limits.memory > 0 && need.memory > limits.memory) {
    refuse("memory", need.memory, limits.memory, limits.memory_source, "--max-memory");
  }
  if (limits.scratch_disk > 0 && need.scratch > limits.scratch_disk) {
    refuse("scratch disk for the runs' frames", need.scratch, limits.scratch_disk,
           limits.scratch_source, "--max-disk or TMPDIR");
  }
  // Scratch and outputs on one file system share its free space.
  const std::uint64_t output = limits.one_disk ? add(need.output, need.scratch) : need.output;
  if (limits.output_disk > 0 && output > limits.output_disk) {
    refuse("disk for its outputs", output, limits.output_disk, limits.output_source, "--max-disk");
  }
}

}  // namespace clothcmp
