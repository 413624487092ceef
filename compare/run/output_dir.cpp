#include "compare/run/output_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include "core/text.h"

namespace clothcmp {

OutputLock::OutputLock(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / ".clothcmp.lock";
  fd_ = open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error(file.string() + ": cannot open: " + std::strerror(errno));
  }
  if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int why = errno;
    char holder[32] = {};
    const ssize_t got = pread(fd_, holder, sizeof holder - 1, 0);
    close(fd_);
    fd_ = -1;
    if (why == EWOULDBLOCK) {
      const std::string pid = got > 0 ? std::string(holder, static_cast<std::size_t>(got)) : "";
      throw BadInput(dir.string() + ": another clothcmp" +
                     (pid.empty() ? std::string() : " (pid " + pid + ")") +
                     " is writing there; wait for it or choose another output directory");
    }
    throw std::runtime_error(file.string() + ": cannot lock: " + std::strerror(why));
  }
  // Who holds it, for the message another process prints.
  const std::string pid = std::to_string(getpid());
  if (ftruncate(fd_, 0) == 0 && pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // The pid is only for a message; the lock holds without it.
  }
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) close(fd_);  // closing releases the lock
}

void check_output_dir(const std::filesystem::path& dir) {
  std::error_code error;
  if (std::filesystem::exists(dir, error) && !std::filesystem::is_directory(dir, error)) {
    throw BadInput(dir.string() + ": expected a directory for the outputs");
  }
}

}  // namespace clothcmp
