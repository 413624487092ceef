#pragma once
// Reading a file the tool did not write itself (a run's summary, a baseline's parts) as
// untrusted input: it must be a regular file, a FIFO or a device is refused without being
// waited on, and no more than a caller's limit is ever read or allocated.
#include <cstdint>
#include <string>
#include <string_view>

namespace clothcmp {

// The bytes of `file`, a regular file of at most `limit` bytes. Throws BadInput, one line
// naming the file: "FILE: expected a regular file, got a FIFO", "FILE: expected at most
// LIMIT bytes (WHAT), got SIZE", "FILE: cannot open: REASON". `what` says what the file
// is, e.g. "a run summary".
std::string read_regular_file(const std::string& file, std::uintmax_t limit, std::string_view what);

}  // namespace clothcmp
