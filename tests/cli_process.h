#pragma once
// Running the clothcmp binary from a test: an argument vector (no shell), its exit code and
// its standard output and error, captured through files in a directory of the test's own.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "test_files.h"

extern char** environ;

// Defined when the suite is built with ASan or TSan, for the tests whose memory or timing
// figures do not hold there.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define CLOTHCMP_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define CLOTHCMP_SANITIZED 1
#endif
#endif

namespace cli_process {

// The test suite's read_text and write_text (tests/test_files.h), also in cli_process.
using test_files::read_text;
using test_files::write_text;

struct Result {
  int exit_code = -1;          // -1: did not start or did not exit normally
  long peak_resident_kib = 0;  // the child's peak resident set (getrusage ru_maxrss)
  std::string out;
  std::string err;
};

// A NUL-terminated argv over `args` (which must outlive it).
inline std::vector<char*> argument_vector(std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return argv;
}

// Runs `program` with `arguments`; its output goes through files in `scratch`. With `cwd`,
// the program runs in that working directory.
inline Result run(const std::string& program, const std::vector<std::string>& arguments,
                  const std::filesystem::path& scratch, const std::filesystem::path& cwd = {}) {
  std::vector<std::string> args = {program};
  args.insert(args.end(), arguments.begin(), arguments.end());
  const std::vector<char*> argv = argument_vector(args);
  const std::filesystem::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  pid_t pid = 0;
  Result result;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) == 0) {
    int status = 0;
    struct rusage usage {};
    wait4(pid, &status, 0, &usage);
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.peak_resident_kib = usage.ru_maxrss;
  }
  posix_spawn_file_actions_destroy(&actions);
  result.out = read_text(out);
  result.err = read_text(err);
  return result;
}

// The lines of `text`, without their newlines (a last line without one included).
inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    lines.push_back(text.substr(begin, end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return lines;
}

// The pid of a process that has ended and been waited for: one no process holds now
// (until the system hands it out again).
inline pid_t dead_pid() {
  char program[] = "/bin/true";
  char* argv[] = {program, nullptr};
  pid_t pid = 0;
  if (posix_spawn(&pid, program, nullptr, nullptr, argv, environ) != 0) return -1;
  int status = 0;
  waitpid(pid, &status, 0);
  return pid;
}

// The canonical sphere drape at 10x10 for 0.1 s (10 frames, before the sphere), written to
// `path`: the quick scene of the CLI tests that need runs but not physics.
inline void write_short_drape(const std::filesystem::path& path) {
  nlohmann::json scene = nlohmann::json::parse(
      read_text(std::filesystem::path(CLOTHCMP_SOURCE_DIR) / "scenes/drape_sphere.json"));
  scene["cloth"]["num_width_points"] = 10;
  scene["cloth"]["num_height_points"] = 10;
  scene["simulation"]["duration"] = 0.1;
  write_text(path, scene.dump(2));
}

// Runs `body` in a child process whose address space is limited to what it uses now
// plus `headroom` bytes, so that a huge allocation fails there instead of taking the
// machine's memory; the child's exit code (2 when `body` threw, 128 + signal if killed).
inline int in_limited_child(std::size_t headroom, const std::function<int()>& body) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::size_t pages = 0;
    if (std::FILE* statm = std::fopen("/proc/self/statm", "r")) {
      if (std::fscanf(statm, "%zu", &pages) != 1) pages = 0;
      std::fclose(statm);
    }
    const rlim_t limit = pages * static_cast<std::size_t>(sysconf(_SC_PAGESIZE)) + headroom;
    const rlimit address_space{limit, limit};
    setrlimit(RLIMIT_AS, &address_space);
    int code = 1;
    try {
      code = body();
    } catch (...) {
      code = 2;
    }
    std::fflush(nullptr);
    _exit(code);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// As run(), in a child whose files may not grow past `bytes` (RLIMIT_FSIZE), started with
// SIGXFSZ at its default action, which kills a process writing past the limit unless it
// ignores or handles the signal; exit_code -1 then.
inline Result run_with_file_size_limit(const std::string& program,
                                       const std::vector<std::string>& arguments,
                                       const std::filesystem::path& scratch, rlim_t bytes) {
  std::vector<std::string> args = {program};
  args.insert(args.end(), arguments.begin(), arguments.end());
  const std::vector<char*> argv = argument_vector(args);
  const std::filesystem::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  Result result;
  const pid_t pid = fork();
  if (pid == 0) {
    const int out_fd = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out_fd < 0 || err_fd < 0 || dup2(out_fd, 1) < 0 || dup2(err_fd, 2) < 0) _exit(127);
    signal(SIGXFSZ, SIG_DFL);  // <signal.h> comes with <sys/wait.h>
    const rlimit limit{bytes, bytes};
    if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(127);
    execv(argv[0], argv.data());
    _exit(127);
  }
  if (pid > 0) {
    int status = 0;
    waitpid(pid, &status, 0);
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  result.out = read_text(out);
  result.err = read_text(err);
  return result;
}

}  // namespace cli_process
