#pragma once
// What a command will need in memory and on disk, estimated from the scene before any
// model is built, against what the machine has or the limits given (--max-memory,
// --max-disk). A command that would not fit is refused as bad input, with the figures
// and the flags that lower them, before it allocates or writes anything.
//
// The per-vertex figures are each solver's (SolverEntry::bytes_per_vertex), peak resident
// sizes measured on this project's builds (docs/hardening.md has the table and the
// command); tests/compare_resources_test.cpp checks each solver's estimate against the
// peak resident size of a real run.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "compare/run/solvers.h"
#include "core/run_spec.h"
#include "core/scene.h"

namespace clothcmp {

// A size given on the command line: bytes, or a number with K, M, G or T (powers of
// 1024; "KiB", "MB"... are read the same way). Throws BadInput naming `flag`.
std::uint64_t parse_size(const std::string& text, const std::string& flag);
// "512 MiB", "1.25 GiB": for messages.
std::string format_size(std::uint64_t bytes);

// MemAvailable of /proc/meminfo, in bytes; 0 when it cannot be read.
std::uint64_t available_memory();
// The free space for an unprivileged writer (statvfs f_bavail) of the file system that
// holds `path`, or of its nearest existing parent; 0 when unknown.
std::uint64_t available_disk(const std::filesystem::path& path);

// One run as the estimate sees it.
struct RunFootprint {
  std::string solver;  // registry name
  std::string label;   // the label given, "" for the automatic one
  std::int64_t vertices = 0;
  std::int64_t frames = 0;  // output frames, the initial state included
  int forensic_states = 0;  // the stability ring (scene.stability.forensic_states)
  // What SolverEntry::bytes_per_vertex sees: the scene's defaults, over them each given
  // value of the option's JSON type. Empty: the solver's defaults as it assumes them.
  OptionValues options = {};
};
// The runs of `specs` on `scene` (before any model is built): one footprint each.
std::vector<RunFootprint> footprints(const SceneDef& scene, const std::vector<RunSpec>& specs);

// What a command needs: resident memory, scratch space for held frames (core/frame_store.h,
// in $TMPDIR) and its own outputs, in bytes, and a line saying where they come from.
struct ResourceNeed {
  std::uint64_t memory = 0;
  std::uint64_t scratch = 0;
  std::uint64_t output = 0;
  std::string detail;
  // What lowers it, as a refusal suggests; "" for the grid, the duration or the runs.
  std::string remedy;
};

// Peak resident bytes of one run while it steps: the solver and its model, the stability
// ring and the frame being measured (not the process's fixed share).
std::uint64_t run_memory(const RunFootprint& run);
// The process's share that does not grow with the cloth (libraries, OSMesa, buffers).
inline constexpr std::uint64_t kProcessBaseBytes = 96ull << 20;

// `clothcmp run`: one run, its states.bin with `frames_stored` frames (velocities
// included), frames.csv, final.obj and, with `obj_sequence`, an OBJ per frame.
ResourceNeed run_need(const RunFootprint& run, std::int64_t frames_stored, bool obj_sequence);

// Runs of which up to `concurrent` step at once while the others wait built (compare
// builds every solver before the first runs, `built_at_once`), each run's frames held in
// scratch files when `hold_frames` (compare, regress), `output_per_run` bytes written per
// run beside `output_fixed`.
ResourceNeed runs_need(const std::vector<RunFootprint>& runs, int concurrent, bool built_at_once,
                       bool hold_frames, std::uint64_t output_per_run, std::uint64_t output_fixed);
// `compare --runs`: `count` runs of `scene` read back from disk, each holding its frames in
// scratch files but no solver.
ResourceNeed saved_runs_need(const SceneDef& scene, std::size_t count, int concurrent,
                             std::uint64_t output_fixed);
// `clothcmp stability`: every case's runs, the dearest `concurrent` at once, each able to
// write its lead-up (forensics.bin) when it fails, and the verdict tables.
ResourceNeed suite_need(const std::vector<RunFootprint>& runs, int concurrent);

// The pictures of a comparison or a render as the estimate sees them: each drawn into one
// offscreen buffer of the panel size times the supersampling, then side by side.
struct PictureFootprint {
  int panel_width = 0;  // px, each panel of the final picture
  int panel_height = 0;
  int supersample = 1;               // the offscreen buffer's multiple of the panel size
  std::size_t panels = 0;            // runs drawn side by side
  std::uint64_t texture_pixels = 0;  // the --texture PNG's, 0 for the built-in checker
};
// Peak resident bytes while the pictures are drawn (the process's fixed share included):
// the offscreen colour and depth buffers and Mesa's own copy of them, the texture decoded
// and as GL holds it with its mipmaps, and a panel, the side-by-side picture and its PNG.
// The runs' solvers are gone by then, so it is checked on its own, not added to theirs.
ResourceNeed pictures_need(const PictureFootprint& pictures);

// The limits a command is held to: --max-memory / --max-disk when given (already
// parsed, 0: not given), else what this machine has.
struct ResourceLimits {
  std::uint64_t memory = 0;  // 0: unknown, not checked
  std::uint64_t scratch_disk = 0;
  std::uint64_t output_disk = 0;
  std::string memory_source, scratch_source, output_source;
  bool one_disk = false;  // scratch and outputs share one free space (or one --max-disk)
};
ResourceLimits resource_limits(std::uint64_t max_memory, std::uint64_t max_disk,
                               const std::filesystem::path& output_dir);

// Throws BadInput when `need` exceeds `limits`: "WHAT needs about X of memory (DETAIL);
// Y is available (SOURCE). Lower ..., or raise --max-memory" (or disk).
void check_resources(const ResourceNeed& need, const ResourceLimits& limits,
                     const std::string& what);

}  // namespace clothcmp
