#pragma once
// Replacing a baseline directory as a whole, safe against a signal at any moment, and
// putting back what an update killed half way (SIGKILL, a crash, a power cut) left beside
// it (docs/regress.md, "Updating").
#include <filesystem>
#include <string>
#include <vector>

namespace clothcmp {

// Puts the complete directory `fresh` (beside `dir`, on the same filesystem) in the place
// of `dir`, so that at every moment `dir` is the old directory or the new one, whole: the
// two are exchanged in one step (Linux renameat2 RENAME_EXCHANGE), then the old one, now
// at `fresh`, is removed. Where the filesystem cannot exchange, `dir` is renamed to
// DIR.old-PID and `fresh` to `dir` with SIGINT, SIGTERM and SIGHUP blocked in between; only
// a SIGKILL there leaves DIR.old-PID, which recover_swapped_directory puts back. Throws
// std::filesystem::filesystem_error, `dir` as it was.
void swap_in_directory(const std::filesystem::path& fresh, const std::filesystem::path& dir);

// swap_in_directory's way where the filesystem cannot exchange (public for its test):
// `dir` renamed to DIR.old-PID, `fresh` to `dir`, signals held back in between, then
// DIR.old-PID removed. When the second rename fails, `dir` is put back and the error thrown.
void swap_by_renames(const std::filesystem::path& fresh, const std::filesystem::path& dir);

// Cleans up after swap_in_directory calls of processes no longer alive: when `dir` is
// missing, the newest DIR.old-PID becomes `dir` again; then every other DIR.old-PID and
// every DIR.tmp-PID (an unfinished new directory) of a dead process is removed. Only
// directories are touched (a link of such a name is left alone), and nothing of a process
// still alive. Returns one line per directory put back or removed.
std::vector<std::string> recover_swapped_directory(const std::filesystem::path& dir);

}  // namespace clothcmp
