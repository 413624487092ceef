#pragma once
// Reading a file the tool did not write itself (a run's summary, states.bin, a baseline's
// parts, a scene a summary names) as untrusted input: it must be a regular file, a FIFO or
// a device is refused without being waited on, and no more than a caller's limit is ever
// read or allocated.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace clothcmp {

// An untrusted file open for reading, a regular one: the path is looked at before it is
// opened, so that a FIFO or a device is never opened, and the descriptor again after (with
// O_NONBLOCK: a FIFO put there meanwhile does not wait for a writer). Closed when
// destroyed. Throws BadInput, one line naming the file: "FILE: expected a regular file, got
// a FIFO", "FILE: cannot open: REASON".
class RegularFile {
 public:
  explicit RegularFile(std::string file);
  ~RegularFile();
  RegularFile(const RegularFile&) = delete;
  RegularFile& operator=(const RegularFile&) = delete;

  const std::string& name() const { return file_; }
  std::uint64_t size() const { return size_; }  // when it was opened
  // Reads up to `size` bytes into `data`; fewer only at the end of the file. Throws
  // BadInput "FILE: cannot read: REASON".
  std::size_t read(void* data, std::size_t size);

 private:
  std::string file_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

// The bytes of `file`, a regular file of at most `limit` bytes. Throws BadInput, one line
// naming the file, as RegularFile does, or "FILE: expected at most LIMIT bytes (WHAT), got
// SIZE", checked before anything is read. `what` says what the file is, e.g. "a run
// summary".
std::string read_regular_file(const std::string& file, std::uintmax_t limit, std::string_view what);

}  // namespace clothcmp
