#include "core/bounded_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/json_input.h"
#include "core/text.h"

namespace clothcmp {
namespace {

// What a file that is not a regular one is, for a message.
std::string file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "a file of another kind";
}

[[noreturn]] void refuse_file(const std::string& file, const std::string& message) {
  throw BadInput(one_line(file + ": " + message));
}

// "FILE: WHAT: REASON", REASON errno's text, read before anything can change it.
[[noreturn]] void refuse_system(const std::string& file, const char* what) {
  const int error = errno;
  refuse_file(file, std::string(what) + ": " + std::strerror(error));
}

void check_regular(const std::string& file, const struct stat& info) {
  if (!S_ISREG(info.st_mode)) {
    refuse_file(file, "expected a regular file, got " + file_kind(info.st_mode));
  }
}

[[noreturn]] void refuse_size(const std::string& file, std::uintmax_t limit, std::string_view what,
                              const std::string& got) {
  refuse_file(file, "expected at most " + std::to_string(limit) + " bytes (" + std::string(what) +
                        "), got " + got);
}

}  // namespace

RegularFile::RegularFile(std::string file) : file_(std::move(file)) {
  struct stat info {};
  if (::stat(file_.c_str(), &info) != 0) refuse_system(file_, "cannot open");
  check_regular(file_, info);
  fd_ = ::open(file_.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd_ < 0) refuse_system(file_, "cannot open");
  if (::fstat(fd_, &info) != 0) {
    const int error = errno;
    ::close(fd_);
    errno = error;
    refuse_system(file_, "cannot read");
  }
  if (!S_ISREG(info.st_mode)) ::close(fd_);
  check_regular(file_, info);
  size_ = static_cast<std::uint64_t>(info.st_size);
}

RegularFile::~RegularFile() { ::close(fd_); }

std::size_t RegularFile::read(void* data, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t count = ::read(fd_, static_cast<char*>(data) + done, size - done);
    if (count < 0 && errno == EINTR) continue;
    if (count < 0) refuse_system(file_, "cannot read");
    if (count == 0) break;
    done += static_cast<std::size_t>(count);
  }
  return done;
}

std::string read_regular_file(const std::string& file, std::uintmax_t limit,
                              std::string_view what) {
  RegularFile in(file);
  if (in.size() > limit) refuse_size(file, limit, what, std::to_string(in.size()));
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(in.size()));
  char buffer[1 << 16];
  for (;;) {
    const std::size_t count = in.read(buffer, sizeof buffer);
    if (count == 0) return bytes;
    bytes.append(buffer, count);
    if (bytes.size() > limit) refuse_size(file, limit, what, "more");  // it grew while read
  }
}

}  // namespace clothcmp
