#include "compare/regress/directory_swap.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>  // renameat2, RENAME_EXCHANGE (glibc)
#include <optional>
#include <system_error>

#include "core/file_set.h"
#include "core/run_files.h"

namespace clothcmp {

namespace fs = std::filesystem;

namespace {

fs::path sibling(const fs::path& dir, const std::string& suffix, long pid) {
  return dir.parent_path() / (dir.filename().string() + suffix + std::to_string(pid));
}

// The pid of NAME when it is DIRNAME + suffix + digits, of a process that is not alive.
std::optional<long> dead_owner(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) {
    return std::nullopt;
  }
  const std::string digits = name.substr(prefix.size());
  if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  const long pid = std::stol(digits);
  if (pid <= 0 || pid == getpid() || process_alive(static_cast<pid_t>(pid))) return std::nullopt;
  return pid;
}

bool is_real_directory(const fs::path& path) {
  std::error_code error;
  return fs::symlink_status(path, error).type() == fs::file_type::directory;
}

}  // namespace

// `dir` is missing only between the two renames, and no handled signal can end the
// process there.
void swap_by_renames(const fs::path& fresh, const fs::path& dir) {
  const fs::path old = sibling(dir, ".old-", getpid());
  {
    const DeferredSignals deferred;
    fs::rename(dir, old);
    commit_step_done();
    try {
      fs::rename(fresh, dir);
    } catch (...) {
      std::error_code ignored;
      fs::rename(old, dir, ignored);
      throw;
    }
  }
  commit_step_done();
  fs::remove_all(old);
  commit_step_done();
}

void swap_in_directory(const fs::path& fresh, const fs::path& dir) {
  std::error_code error;
  if (!fs::exists(fs::symlink_status(dir, error))) {
    fs::rename(fresh, dir);
    return;
  }
  if (::renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) == 0) {
    commit_step_done();
    fs::remove_all(fresh);  // the old directory, now
    commit_step_done();
    return;
  }
  if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP && errno != EOPNOTSUPP) {
    throw fs::filesystem_error("cannot replace the directory", fresh, dir,
                               std::error_code(errno, std::generic_category()));
  }
  swap_by_renames(fresh, dir);
}

std::vector<std::string> recover_swapped_directory(const fs::path& dir) {
  const fs::path parent = dir.parent_path().empty() ? fs::path(".") : dir.parent_path();
  const std::string name = dir.filename().string();
  std::vector<fs::path> old, unfinished;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(parent, error)) {
    const std::string entry_name = entry.path().filename().string();
    if (!is_real_directory(entry.path())) continue;
    if (dead_owner(entry_name, name + ".old-")) old.push_back(entry.path());
    if (dead_owner(entry_name, name + ".tmp-")) unfinished.push_back(entry.path());
  }
  std::vector<std::string> notes;
  if (!fs::exists(fs::symlink_status(dir, error)) && !old.empty()) {
    // The newest: the directory an update was replacing when it was killed.
    auto newest = old.begin();
    for (auto it = old.begin(); it != old.end(); ++it) {
      if (fs::last_write_time(*it, error) > fs::last_write_time(*newest, error)) newest = it;
    }
    fs::rename(*newest, dir, error);
    if (!error) {
      notes.push_back(dir.string() + ": put back from " + newest->filename().string() +
                      ", left by an update that was interrupted");
      old.erase(newest);
    }
  }
  for (const std::vector<fs::path>* list : {&old, &unfinished}) {
    for (const fs::path& leftover : *list) {
      if (fs::remove_all(leftover, error) > 0 && !error) {
        notes.push_back("removed " + leftover.string() +
                        ", left by an update that was interrupted");
      }
    }
  }
  return notes;
}

}  // namespace clothcmp
