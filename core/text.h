#pragma once
// Small text helpers shared by the scene loader, the run specifications and the outputs.
#include <cstddef>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace clothcmp {

// Bad input from the user (a scene, a flag, a path, a run specification): the command
// prints the message as one line and exits 2. Anything else thrown is an internal error.
class BadInput : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Levenshtein distance, ignoring ASCII case, for "did you mean" suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b);

// The candidate closest to `name` when it is close enough to be a typo (a third of the
// candidate's length, at least 2 edits), else "".
std::string closest_name(std::string_view name, std::span<const std::string_view> candidates);

// "a, b, c".
std::string join(std::span<const std::string_view> names, std::string_view separator = ", ");
std::string join(const std::vector<std::string>& names, std::string_view separator = ", ");

// `text` safe to show on a terminal: control characters (C0, DEL and the C1 range
// U+0080-U+009F, which terminals read as escape sequences) and bytes that are not valid
// UTF-8 are shown escaped, "\x1b", "\n"; printable UTF-8 is kept as it is. For text that
// came from a file (a run's label, a failure's reason, a path a summary names).
std::string printable(std::string_view text);

// snprintf into a std::string of whatever length it needs (never truncated); the C
// locale's formatting, so the bytes never vary.
template <class... Args>
std::string format_text(const char* format, Args... args) {
  const int n = std::snprintf(nullptr, 0, format, args...);
  if (n <= 0) return {};
  std::string out(static_cast<std::size_t>(n) + 1, '\0');
  std::snprintf(out.data(), out.size(), format, args...);
  out.resize(static_cast<std::size_t>(n));
  return out;
}

}  // namespace clothcmp
