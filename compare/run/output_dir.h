#pragma once
// Output directories: checked before anything runs, locked while a command writes there.
#include <filesystem>

namespace clothcmp {

// Throws BadInput when `dir` exists and is not a directory.
void check_output_dir(const std::filesystem::path& dir);

// An exclusive lock on an output directory (flock on DIR/.clothcmp.lock, released when
// this goes away or the process ends), so that two clothcmp processes never write one
// directory at once. Creates DIR: take it after the input has been checked, before the
// work that writes. Throws BadInput when another process holds it.
class OutputLock {
 public:
  explicit OutputLock(const std::filesystem::path& dir);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace clothcmp
