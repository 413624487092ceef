#pragma once
// The shared preamble of every clothcmp command: exit codes, loading the scene and the
// run specifications, and turning exceptions into one clear line.
//
// Exit codes: 0 done; 1 an I/O failure or an internal error; 2 bad input (flags, scene
// files, paths, run specifications), nothing written; 3 a run stopped on numerical
// trouble (its outputs up to that point are written).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "compare/run/output_dir.h"
#include "compare/run/resources.h"
#include "compare/run/solvers.h"
#include "core/scene.h"

namespace clothcmp::cli {

inline constexpr int kDone = 0;
inline constexpr int kFailed = 1;
inline constexpr int kBadInput = 2;
inline constexpr int kRunFailed = 3;

// Flags every command shares.
struct GlobalFlags {
  bool quiet = false;
  std::string max_memory;  // --max-memory, "" for what the machine has
  std::string max_disk;    // --max-disk, "" for what the file systems have
  bool progress() const;   // a progress bar: on a terminal and not --quiet
  // The limits a command's estimate is checked against (compare/run/resources.h); throws
  // BadInput for a malformed size.
  ResourceLimits limits(const std::filesystem::path& output_dir) const;
};

// Adds --max-memory and --max-disk to a command that simulates.
void add_resource_flags(CLI::App* command, GlobalFlags& flags);
// Adds --max-memory alone (render: its pictures are its memory).
void add_memory_flag(CLI::App* command, GlobalFlags& flags);

// The flags several commands share, each declared here once so that its names and check
// are the same everywhere. `help` is the command's own wording (its default, what it
// silences).
// -o/--output DIR into `output_dir`.
void add_output_flag(CLI::App* command, std::string& output_dir, const std::string& help);
// --threads N into `threads`: runs at once, a positive whole number (worker_threads caps
// it at the cores).
void add_threads_flag(CLI::App* command, int& threads);
// -q/--quiet, on the program or after a command's name.
void add_quiet_flag(CLI::App* command, GlobalFlags& flags, const std::string& help);
// --matched (require the matched runs beside a bullet-deformable run) and --no-matched
// (none), which exclude each other; the matched runs are the default of both commands.
void add_matched_flags(CLI::App* command, bool& matched, bool& no_matched,
                       const std::string& matched_help, const std::string& no_matched_help);

// A subcommand: its CLI11 node and what runs when it was chosen.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

// Runs `body`, mapping BadInput to exit 2 and any other exception (I/O, out of memory,
// internal errors) to exit 1, each with one line on standard error.
int guarded(const std::function<int()>& body);

// Prints "clothcmp: error: MESSAGE" (one line) and returns kBadInput.
int bad_input(const std::string& message);

// The runs of --solvers values, each a comma-separated list of RunSpecs. Throws BadInput.
std::vector<RunSpec> solvers_flag_runs(const std::vector<std::string>& solvers_flag);

// The runs a command was asked for: the --solvers texts when given, else the scene's
// compare.runs, else every solver once (default_runs). Throws BadInput.
std::vector<RunSpec> requested_runs(const std::vector<std::string>& solvers_flag,
                                    const SceneDef& scene);

// out/<scene stem>/<name>.
std::filesystem::path default_output_dir(const std::string& scene_path, const std::string& name);

Command add_run(CLI::App& app, GlobalFlags& flags);
Command add_compare(CLI::App& app, GlobalFlags& flags);
Command add_render(CLI::App& app, GlobalFlags& flags);
Command add_solvers(CLI::App& app, GlobalFlags& flags);
Command add_sweep(CLI::App& app, GlobalFlags& flags);
Command add_stability(CLI::App& app, GlobalFlags& flags);
Command add_regress(CLI::App& app, GlobalFlags& flags);

}  // namespace clothcmp::cli
