// Temporaries removed on SIGINT, SIGTERM and SIGHUP (docs/hardening.md): a process that
// called install_temporary_cleanup() and is killed by one of them leaves no "*.tmp-PID"
// file or directory, ends by that signal, and leaves the older published files as they
// were; a signal it was started with ignored stays ignored. In forked children, and end to
// end with `clothcmp run` interrupted by SIGINT.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "cli_process.h"
#include "core/file_set.h"
#include "core/run_files.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using cli_process::read_text;
using cli_process::write_text;

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};

// Every path under `dir` whose name holds ".tmp-".
std::vector<fs::path> temporaries_under(const fs::path& dir) {
  std::vector<fs::path> found;
  std::error_code error;
  for (auto it = fs::recursive_directory_iterator(dir, error);
       !error && it != fs::recursive_directory_iterator(); it.increment(error)) {
    if (it->path().filename().string().find(".tmp-") != std::string::npos) {
      found.push_back(it->path());
    }
  }
  return found;
}

std::string names(const std::vector<fs::path>& paths) {
  std::string text;
  for (const fs::path& p : paths) text += p.string() + "\n";
  return text;
}

// Waits for `pid` for at most `seconds`, then kills it; its wait status, or -1 on timeout.
int wait_for(pid_t pid, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

// Runs `body` in a forked child whose SIGINT, SIGTERM and SIGHUP are at their defaults;
// the child's wait status. `body` is expected to end the child by a signal; if it
// returns, the child exits with what it returned (100 when it threw).
int in_child(const std::function<int()>& body) {
  const pid_t pid = fork();
  if (pid == 0) {
    for (const int s : kSignals) signal(s, SIG_DFL);
    int code = 100;
    try {
      code = body();
    } catch (...) {
    }
    _exit(code);
  }
  return wait_for(pid, 30.0);
}

std::string describe(int status) {
  if (status == -1) return "timed out";
  if (WIFEXITED(status)) return "exited with " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

class RunFilesSignal : public ScratchDirTest {
 protected:
};

TEST_F(RunFilesSignal, EachSignalRemovesTheTemporaryAndKeepsTheOlderFile) {
  for (const int signal_number : kSignals) {
    SCOPED_TRACE(strsignal(signal_number));
    const fs::path file = dir_ / "data.bin";
    const std::string older = "the older file, published\n";
    clothcmp::write_file_atomically(file, older);
    const int status = in_child([&] {
      clothcmp::install_temporary_cleanup();
      clothcmp::AtomicFile fresh(file);
      fresh.write(std::string(200000, 'x'));  // past the buffer: on disk, half written
      if (temporaries_under(dir_).size() != 1) return 3;
      raise(signal_number);
      return 4;  // not killed
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << describe(status);
    EXPECT_EQ(WTERMSIG(status), signal_number) << describe(status);
    EXPECT_TRUE(temporaries_under(dir_).empty()) << names(temporaries_under(dir_));
    EXPECT_EQ(read_text(file), older);
  }
}

TEST_F(RunFilesSignal, ManyTemporariesOfAFileSetAreAllRemoved) {
  // More than a chunk of the registry holds (256), so a second one is allocated.
  const int status = in_child([&] {
    clothcmp::install_temporary_cleanup();
    clothcmp::FileSet files;
    for (int k = 0; k < 600; ++k) {
      files.add(dir_ / ("frame_" + std::to_string(k) + ".obj"), "v 0 0 0\n");
    }
    if (temporaries_under(dir_).size() != 600) return 3;
    raise(SIGTERM);
    return 4;
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << describe(status);
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_TRUE(temporaries_under(dir_).empty()) << names(temporaries_under(dir_));
}

TEST_F(RunFilesSignal, ReusedSlotsRemoveOnlyTheLiveTemporary) {
  // Slots are released when a file is published or abandoned and taken again, by longer
  // and shorter paths: the published files stay, and the one temporary alive at the
  // signal is removed.
  const int status = in_child([&] {
    clothcmp::install_temporary_cleanup();
    for (int k = 0; k < 300; ++k) {
      clothcmp::write_file_atomically(dir_ / ("kept_" + std::to_string(k % 3)), "kept\n");
      clothcmp::AtomicFile abandoned(dir_ / "abandoned");
      abandoned.write("never published");
    }
    clothcmp::AtomicFile live(dir_ / "live");
    live.write("half");
    raise(SIGINT);
    return 4;
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << describe(status);
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_TRUE(temporaries_under(dir_).empty()) << names(temporaries_under(dir_));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(read_text(dir_ / ("kept_" + std::to_string(k))), "kept\n");
  EXPECT_FALSE(fs::exists(dir_ / "abandoned"));
  EXPECT_FALSE(fs::exists(dir_ / "live"));
}

TEST_F(RunFilesSignal, ATemporaryDirectoryIsRemovedWithWhatItHolds) {
  const fs::path fresh = dir_ / ("baseline.tmp-" + std::to_string(getpid()));
  const fs::path beside = dir_ / "baseline";
  fs::create_directories(beside);
  write_text(beside / "baseline.json", "older\n");
  const int status = in_child([&] {
    clothcmp::install_temporary_cleanup();
    const clothcmp::RemoveOnSignal registered(fresh, clothcmp::RemoveOnSignal::Kind::directory);
    fs::create_directories(fresh / "states" / "empty");
    for (int k = 0; k < 200; ++k) {  // more than one reading of the directory holds
      clothcmp::write_file_atomically(fresh / "states" / ("run_" + std::to_string(k) + ".bin"),
                                      "states\n");
    }
    clothcmp::write_file_atomically(fresh / "baseline.json", "new\n");
    clothcmp::AtomicFile picture(fresh / "last_frame.png");
    picture.write("half");
    fs::create_symlink(beside, fresh / "link");  // removed as a link, not followed
    raise(SIGTERM);
    return 4;
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << describe(status);
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_FALSE(fs::exists(fresh));
  EXPECT_TRUE(temporaries_under(dir_).empty()) << names(temporaries_under(dir_));
  EXPECT_EQ(read_text(beside / "baseline.json"), "older\n");
}

TEST_F(RunFilesSignal, AnIgnoredSignalStaysIgnored) {
  // As under nohup: SIGHUP ignored before install_temporary_cleanup() is not handled.
  const fs::path file = dir_ / "data.bin";
  const int status = in_child([&] {
    signal(SIGHUP, SIG_IGN);
    clothcmp::install_temporary_cleanup();
    clothcmp::AtomicFile fresh(file);
    fresh.write("whole\n");
    raise(SIGHUP);
    fresh.publish();
    return 0;
  });
  ASSERT_TRUE(WIFEXITED(status)) << describe(status);
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(read_text(file), "whole\n");
}

// `clothcmp run` interrupted by SIGINT while it writes: it ends by SIGINT, and the run
// directory holds the older run's files, byte for byte, and no temporary.
TEST_F(RunFilesSignal, InterruptedRunLeavesTheOlderRunAndNoTemporary) {
  const fs::path short_scene = dir_ / "short.json";
  cli_process::write_short_drape(short_scene);
  const fs::path out = dir_ / "run";
  const cli_process::Result older = cli_process::run(
      CLOTHCMP_BINARY, {"run", short_scene.string(), "-o", out.string(), "-q"}, dir_);
  ASSERT_EQ(older.exit_code, 0) << older.err;
  const std::string older_summary = read_text(out / "summary.json");
  const std::string older_states = read_text(out / "states.bin");
  ASSERT_FALSE(older_summary.empty());

  // The canonical drape for 60 s: minutes of work, interrupted after its first frames.
  nlohmann::json scene =
      nlohmann::json::parse(read_text(fs::path(CLOTHCMP_SOURCE_DIR) / "scenes/drape_sphere.json"));
  scene["simulation"]["duration"] = 60.0;
  const fs::path long_scene = dir_ / "long.json";
  write_text(long_scene, scene.dump(2));

  std::vector<std::string> args = {CLOTHCMP_BINARY,  "run", long_scene.string(), "-o", out.string(),
                                   "--obj-sequence", "-q"};
  const std::vector<char*> argv = cli_process::argument_vector(args);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const fs::path err = dir_ / "stderr.txt";
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawnattr_t attributes;  // the signals at their defaults, whatever ours are
  posix_spawnattr_init(&attributes);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (const int s : kSignals) sigaddset(&defaults, s);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGDEF);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, &attributes, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  ASSERT_EQ(spawned, 0);

  // Interrupted once a frame's obj file is being written beside states.bin's temporary.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  bool writing = false;
  int status = 0;
  while (!writing && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    writing = temporaries_under(out).size() >= 3;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      FAIL() << "ended before it was interrupted: " << describe(status)
             << "; stderr: " << read_text(err);
    }
  }
  if (!writing) {
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    FAIL() << "no temporaries appeared in " << out << "; stderr: " << read_text(err);
  }
  ASSERT_EQ(kill(pid, SIGINT), 0);
  status = wait_for(pid, 30.0);
  ASSERT_TRUE(WIFSIGNALED(status)) << describe(status) << "; stderr: " << read_text(err);
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_TRUE(temporaries_under(out).empty()) << names(temporaries_under(out));
  EXPECT_EQ(read_text(out / "summary.json"), older_summary);
  EXPECT_EQ(read_text(out / "states.bin"), older_states);
}

}  // namespace
