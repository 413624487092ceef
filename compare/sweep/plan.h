#pragma once
// `sweep --plan`: the grid as shell lines, one `clothcmp run` per run (docs/sweep.md,
// "Beyond one machine: --plan and --collect").
#include <filesystem>
#include <string>
#include <vector>

#include "compare/sweep/grid.h"

namespace clothcmp {

// One shell word: as is when it holds only safe characters, else in single quotes.
std::string shell_quote(const std::string& word);
// One `clothcmp run` line per grid run, each writing <runs_dir>/<label>. GNU parallel reads
// one job per line, so a line break inside a quoted word would start a job of its own:
// throws BadInput, naming where the word came from (`output_flag` for the scene copy and
// the run directories, the binary, a run's spec) and the character, for any word holding a
// control character.
std::string plan_text(const std::string& binary, const std::filesystem::path& scene_file,
                      const SweepGrid& grid, const std::filesystem::path& runs_dir,
                      const std::string& output_flag = "-o");

// Throws BadInput "SOURCE: ... control character 0xNN ..." when `word` holds a byte below
// 0x20 or 0x7f: what a plan line may not carry.
void refuse_control_characters(const std::string& word, const std::string& source);

// Not used by the sweep itself: the inverse of shell_quote, which the tests use to check
// that every plan line reads back as the words it was written from. The words of one line
// written by shell_quote (plain and single-quoted words, spaces between). Throws BadInput
// for anything else.
std::vector<std::string> shell_split(const std::string& line);

}  // namespace clothcmp
