#pragma once
// Running other programs (ffmpeg, git) without a shell: an argument vector, never a
// command line, so no path or other user text is ever interpreted.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace clothcmp {

// The program `name` on PATH, or empty when there is none.
std::filesystem::path find_program(const std::string& name);

// Runs `program` with `arguments`, standard input from /dev/null and its standard output
// and error into `log`; waits for it. Returns "" when it exited with status 0, else what
// went wrong (with the program's last line of output).
std::string run_program(const std::filesystem::path& program,
                        const std::vector<std::string>& arguments,
                        const std::filesystem::path& log);

// Runs `program` with `arguments` and returns its standard output (at most `max_bytes`,
// the rest is discarded) when it exited with status 0; nullopt when it could not start or
// failed. Its standard error is discarded.
std::optional<std::string> program_output(const std::filesystem::path& program,
                                          const std::vector<std::string>& arguments,
                                          std::size_t max_bytes = 1 << 20);

}  // namespace clothcmp
