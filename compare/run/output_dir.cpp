#include "compare/run/output_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include "core/file_set.h"
#include "core/text.h"

namespace clothcmp {
namespace {

// The lock file opened without following a link, and checked to be a regular file.
int open_lock_file(const std::filesystem::path& file) {
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
  if (fd < 0 && (errno == ELOOP || errno == ENXIO)) {
    throw BadInput(file.string() + ": expected clothcmp's lock file, found " + file_kind_at(file) +
                   "; not followed");
  }
  if (fd < 0) throw std::runtime_error(file.string() + ": cannot open: " + std::strerror(errno));
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    throw BadInput(file.string() + ": expected clothcmp's lock file, found " + file_kind_at(file));
  }
  return fd;
}

// Whether `fd` is still the file at `file`: a holder going away removes its lock file, so
// a lock taken on a file just removed is no lock at all.
bool still_there(int fd, const std::filesystem::path& file) {
  struct stat held {
  }, named{};
  return ::fstat(fd, &held) == 0 && ::lstat(file.c_str(), &named) == 0 &&
         held.st_dev == named.st_dev && held.st_ino == named.st_ino;
}

}  // namespace

OutputLock::OutputLock(const std::filesystem::path& dir)
    : file_(dir / ".clothcmp.lock"), on_signal_(file_, RemoveOnSignal::Kind::file) {
  check_output_dir(dir);
  std::filesystem::create_directories(dir);
  for (int attempt = 0; fd_ < 0; ++attempt) {
    const int fd = open_lock_file(file_);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int why = errno;
      char holder[32] = {};
      const ssize_t got = ::pread(fd, holder, sizeof holder - 1, 0);
      ::close(fd);
      if (why == EWOULDBLOCK) {
        std::string pid = got > 0 ? std::string(holder, static_cast<std::size_t>(got)) : "";
        if (pid.find_first_not_of("0123456789") != std::string::npos) pid.clear();
        throw BadInput(dir.string() + ": another clothcmp" +
                       (pid.empty() ? std::string() : " (pid " + pid + ")") +
                       " is writing there; wait for it or choose another output directory");
      }
      throw std::runtime_error(file_.string() + ": cannot lock: " + std::strerror(why));
    }
    if (still_there(fd, file_)) {
      fd_ = fd;
    } else {
      ::close(fd);
      if (attempt == 8) throw std::runtime_error(file_.string() + ": cannot lock: keeps changing");
    }
  }
  // Who holds it, for the message another process prints.
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // The pid is only for a message; the lock holds without it.
  }
  try {
    complete_interrupted_commit(dir);
    remove_stale_temporaries(dir);
  } catch (...) {
    ::unlink(file_.c_str());
    ::close(fd_);
    throw;
  }
}

OutputLock::~OutputLock() {
  // Removed while held, then released: a process that opened it meanwhile finds, once it
  // has the lock, that the file is gone, and takes a new one.
  ::unlink(file_.c_str());
  ::close(fd_);
}

std::filesystem::path output_subdirectory(const std::filesystem::path& parent,
                                          const std::filesystem::path& name) {
  const std::filesystem::path dir = parent / name;
  if (::mkdir(dir.c_str(), 0777) == 0) return dir;
  const int why = errno;
  struct stat info {};
  if (why == EEXIST && ::lstat(dir.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) return dir;
  if (why == EEXIST) {
    throw BadInput(dir.string() + ": expected a directory for the outputs, found " +
                   file_kind_at(dir) + "; not followed");
  }
  throw std::runtime_error(dir.string() + ": cannot create: " + std::strerror(why));
}

void check_output_dir(const std::filesystem::path& dir) {
  const std::string found = file_kind_at(dir);
  if (found == "nothing" || found == "a directory") return;
  throw BadInput(
      dir.string() + ": expected a directory for the outputs, found " + found +
      (found == "a symbolic link" ? " (not followed; name the directory it points to)" : ""));
}

}  // namespace clothcmp
