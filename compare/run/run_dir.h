#pragma once
// A run directory's summary.json (docs/run-files.md) as one type, RunSummary: written by
// `clothcmp run` and the stability suite's lead-ups, read back once per directory by
// compare --runs, render (--forensics too) and sweep --collect.
//
// Reading treats the file as untrusted: it must be a regular file (a FIFO, a device or a
// directory is refused without being read) of at most kMaxSummaryBytes, strict JSON of at
// most kMaxSummaryNesting levels, and every key the type holds is checked for its type and
// range when present. A failure is one line, "FILE: /KEY: expected WHAT, got WHAT", thrown
// as BadInput. Which keys must be there is the reader's to say (RunSummary::require): a
// lead-up's summary has fewer than a run's. The text a summary holds (label, solver, spec,
// a failure's rule and reason) is made printable as it is read (printable of core/text.h):
// it goes to the terminal, and a control character there would be an escape sequence.
//
// A run's summary also says what its states.bin is (its size and CRC-32, "states_file"),
// so that a reader pairs the two files of one run or refuses them (states_checks): a
// directory read while another run replaces it, or a states.bin cut short, is not
// compared. A summary written before that key existed is read without it.
#include <bitset>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/run_files.h"
#include "core/solver.h"

namespace clothcmp {

// The keys of summary.json that commands read back.
enum class SummaryKey {
  scene,
  label,
  solver,
  spec,
  scene_overrides,
  settings,
  counters,
  vertices,
  frames_stored,
  steps,
  simulated_seconds,
  wall_seconds,
  microseconds_per_step,
  status,  // with "failure"
  forensics,
  states_file,  // the size and CRC-32 of states.bin
};
inline constexpr std::size_t kSummaryKeyCount = 16;

// A summary.json larger than this is refused before it is read (one is a few KB).
inline constexpr std::uintmax_t kMaxSummaryBytes = std::uintmax_t{4} << 20;
// Nested levels of JSON a summary may have (a scene's limit: the overrides patch a scene).
inline constexpr std::size_t kMaxSummaryNesting = 64;

// summary.json's "forensics" of a failed run: the file of its lead-up (states.bin format,
// frame = step) and how many states it holds.
struct SavedForensics {
  std::string file;  // a file name in the run directory
  std::int64_t states = 0;
};

struct RunSummary {
  std::string scene;  // the scene file, relative to the run directory (or as given)
  std::string label;
  std::string solver;
  std::string spec;  // the RunSpec in command-line form
  nlohmann::json scene_overrides = nlohmann::json::object();
  nlohmann::json settings = nlohmann::json::object();
  nlohmann::json counters = nlohmann::json::object();
  std::int64_t vertices = 0;
  std::int64_t frames_stored = 0;  // records in states.bin
  std::int64_t steps = 0;
  double simulated_seconds = 0.0;  // s, the time of the last frame reached
  double wall_seconds = 0.0;       // s of stepping
  double microseconds_per_step = 0.0;
  Failure failure;                          // "status" ("failed" when failure.failed) and "failure"
  std::optional<SavedForensics> forensics;  // none: null
  std::optional<StatesIdentity> states_file;  // none: null, or a summary older than the key

  // The keys it holds: those found in the file it was read from, or those to write.
  std::bitset<kSummaryKeyCount> keys;
  std::string file;  // the file it was read from, named in messages; "" when written

  bool has(SummaryKey key) const;
  void add(std::initializer_list<SummaryKey> added);
  // Throws BadInput "FILE: /KEY: expected WHAT, got nothing (the key is missing)" for the
  // first key of `needed` it does not hold.
  void require(std::initializer_list<SummaryKey> needed) const;
  // Throws BadInput unless a failure's vertex is -1 or below `vertex_count`, the
  // vertices of the model the run is read back for.
  void check_failure_vertex(int vertex_count) const;
  // The checks of `states` (RUN/states.bin) against this summary, for a model of
  // `vertex_count` vertices: the header's vertices against the model and "vertices",
  // before anything is allocated; at least one record, and as many as "frames_stored";
  // its size and checksum against "states_file". Each check of a key is made when the
  // summary holds it.
  StatesChecks states_checks(const std::filesystem::path& states, int vertex_count) const;
  // Throws BadInput unless `last_time`, the time of the last state in `states`, is
  // "simulated_seconds" (when the summary holds it): states that end early are short.
  void check_states_end(const std::filesystem::path& states, double last_time) const;
  // The checks of the forensics file `file` against "forensics": `vertex_count` vertices
  // and the states it says.
  StatesChecks forensics_checks(const std::filesystem::path& file, int vertex_count) const;
  // "FILE: POINTER: expected EXPECTED, got GOT", thrown as BadInput.
  [[noreturn]] void fail(std::string_view pointer, std::string_view expected,
                         std::string_view got) const;
};

// The summary of `run_dir`, from RUN_DIR/summary.json, with every key it holds checked.
RunSummary read_run_summary(const std::filesystem::path& run_dir);

// summary.json's text, indented by 2 with a final line break: the keys `summary` holds
// beside `unread`, an object of the keys written for people and scripts that no command
// reads back (which must not name a key of SummaryKey).
std::string summary_text(const RunSummary& summary, const nlohmann::json& unread);

// A run directory found on disk, with its summary read.
struct RunDirectory {
  std::filesystem::path dir;
  RunSummary summary;
};
// The run directories `dir` names: itself when it holds summary.json, else those of its
// sub-directories that do, by name. Throws BadInput when it is not a directory, cannot
// be listed or holds none, or for a summary that cannot be read.
std::vector<RunDirectory> read_run_directories(const std::filesystem::path& dir);

}  // namespace clothcmp
