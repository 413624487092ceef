#pragma once
// Output directories: checked before anything runs, locked while a command writes there.
#include <filesystem>

#include "core/run_files.h"

namespace clothcmp {

// Throws BadInput when `dir` exists and is not a directory. A symbolic link is refused
// too, never followed: a link named like an output directory in a run directory someone
// sent (RUN/render) would send the tool's writes elsewhere.
void check_output_dir(const std::filesystem::path& dir);

// Creates `parent/name`, a directory the tool writes under (a run's obj/, render/ in a
// run directory), and returns it. Throws BadInput when something other than a real
// directory is there already: a symbolic link is refused, never followed, so that a run
// directory someone sent cannot point the tool's writes elsewhere.
std::filesystem::path output_subdirectory(const std::filesystem::path& parent,
                                          const std::filesystem::path& name);

// An exclusive lock on an output directory (flock on DIR/.clothcmp.lock), so that two
// clothcmp processes never write one directory at once. Creates DIR: take it after the
// input has been checked, before the work that writes. Throws BadInput when another
// process holds it, or when the lock's name holds anything but a regular file (a link is
// never followed). Once it holds the lock it completes a commit a killed process left
// unfinished there and removes the temporaries of processes that are gone
// (core/file_set.h). Going away, it removes the lock file, so that the directory holds
// only the outputs.
class OutputLock {
 public:
  explicit OutputLock(const std::filesystem::path& dir);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  std::filesystem::path file_;
  RemoveOnSignal on_signal_;  // a signal that ends the process removes the lock file too
  int fd_ = -1;
};

}  // namespace clothcmp
