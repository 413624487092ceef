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

void check_file(const std::string& file, const struct stat& info, std::uintmax_t limit,
                std::string_view what) {
  if (!S_ISREG(info.st_mode)) {
    refuse_file(file, "expected a regular file, got " + file_kind(info.st_mode));
  }
  if (static_cast<std::uintmax_t>(info.st_size) > limit) {
    refuse_file(file, "expected at most " + std::to_string(limit) + " bytes (" + std::string(what) +
                          "), got " + std::to_string(info.st_size));
  }
}

// Closes a descriptor on the way out.
struct Descriptor {
  int fd = -1;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

// The path is looked at before it is opened, so that a FIFO or a device is never opened;
// the descriptor again, in case the path changed in between (O_NONBLOCK: a FIFO put there
// meanwhile does not wait for a writer).
std::string read_regular_file(const std::string& file, std::uintmax_t limit,
                              std::string_view what) {
  struct stat info {};
  if (::stat(file.c_str(), &info) != 0) refuse_system(file, "cannot open");
  check_file(file, info, limit, what);
  Descriptor in{::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC)};
  if (in.fd < 0) refuse_system(file, "cannot open");
  if (::fstat(in.fd, &info) != 0) refuse_system(file, "cannot read");
  check_file(file, info, limit, what);
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(info.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t count = ::read(in.fd, buffer, sizeof buffer);
    if (count < 0 && errno == EINTR) continue;
    if (count < 0) refuse_system(file, "cannot read");
    if (count == 0) return bytes;
    bytes.append(buffer, static_cast<std::size_t>(count));
    if (bytes.size() > limit) {  // it grew while being read
      refuse_file(file, "expected at most " + std::to_string(limit) + " bytes (" +
                            std::string(what) + "), got more");
    }
  }
}

}  // namespace clothcmp
