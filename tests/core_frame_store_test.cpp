// FrameStore (core/frame_store.h): a run's frames in an unnamed scratch file.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/frame_store.h"
#include "scratch_dir.h"

namespace clothcmp {
namespace {

std::vector<Vec3> frame_of(std::size_t k, std::size_t n) {
  std::vector<Vec3> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = Vec3(k + 0.25 * i, -1.0 * i, std::sin(k + i));
  return x;
}

TEST(FrameStore, ReadsBackEveryFrameBitForBitAfterMoreAreAppended) {
  FrameStore store;
  EXPECT_TRUE(store.empty());
  const std::size_t n = 1001;  // frames that do not start on page boundaries
  for (std::size_t k = 0; k < 40; ++k) {
    store.push_back(frame_of(k, n));
    // A read between appends maps the file; the next append must still be seen.
    const std::span<const Vec3> last = store.back();
    ASSERT_EQ(last.size(), n);
    EXPECT_EQ(last[n - 1], frame_of(k, n)[n - 1]);
  }
  ASSERT_EQ(store.size(), 40u);
  EXPECT_EQ(store.vertices(), n);
  // A frame read before a remap still reads after it (another thread may hold it).
  const std::span<const Vec3> held = store[0];
  store.push_back(frame_of(40, n));
  EXPECT_EQ(store[40][n - 1], frame_of(40, n)[n - 1]);  // remaps
  EXPECT_EQ(held[n - 1], frame_of(0, n)[n - 1]);
  for (std::size_t k = 0; k < store.size(); ++k) {
    const std::vector<Vec3> expected = frame_of(k, n);
    const std::span<const Vec3> got = store[k];
    ASSERT_TRUE(std::equal(got.begin(), got.end(), expected.begin())) << "frame " << k;
  }
}

TEST(FrameStore, AForgottenFrameReadsTheSameAgain) {
  FrameStore store;
  for (std::size_t k = 0; k < 8; ++k) store.push_back(frame_of(k, 5000));
  for (std::size_t k = 0; k < 8; ++k) store.forget(k);
  for (std::size_t k = 0; k < 8; ++k) {
    const std::vector<Vec3> expected = frame_of(k, 5000);
    ASSERT_TRUE(std::equal(store[k].begin(), store[k].end(), expected.begin())) << "frame " << k;
  }
}

TEST(FrameStore, CopiesShareTheFramesAndReadConcurrently) {
  FrameStore store;
  for (std::size_t k = 0; k < 16; ++k) store.push_back(frame_of(k, 300));
  const FrameStore copy = store;
  std::vector<int> wrong(4, 0);
  std::vector<std::thread> readers;
  for (int t = 0; t < 4; ++t) {
    readers.emplace_back([&, t] {
      for (std::size_t k = 0; k < copy.size(); ++k) {
        if (copy[k][299] != frame_of(k, 300)[299]) ++wrong[t];
      }
    });
  }
  for (std::thread& r : readers) r.join();
  EXPECT_EQ(wrong, std::vector<int>(4, 0));
  EXPECT_EQ(copy.size(), store.size());
}

TEST(FrameStore, RefusesAFrameOfAnotherSizeAndAFrameItDoesNotHold) {
  FrameStore store;
  store.push_back(frame_of(0, 10));
  EXPECT_THROW(store.push_back(frame_of(1, 11)), std::invalid_argument);
  EXPECT_THROW(store[1], std::out_of_range);
  EXPECT_EQ(store.size(), 1u);
}

TEST(FrameStore, LeavesNoFileInTheScratchDirectory) {
  const ScratchDir scratch("frame_store_test");
  const std::filesystem::path& dir = scratch.path();
  setenv("TMPDIR", dir.c_str(), 1);
  {
    FrameStore store;
    store.push_back(frame_of(0, 100));
    EXPECT_EQ(scratch_directory(), dir);
    EXPECT_TRUE(std::filesystem::is_empty(dir)) << "the scratch file has a name";
  }
  unsetenv("TMPDIR");
}

// A file size limit below one frame: the append throws, naming the scratch directory and
// the reason, instead of the process dying of SIGXFSZ or the frame being lost silently.
TEST(FrameStore, AFailedWriteThrowsNamingTheScratchDirectoryAndTheReason) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{4096, 4096};
    setrlimit(RLIMIT_FSIZE, &limit);
    try {
      FrameStore store;
      store.push_back(frame_of(0, 1000));  // 24 000 bytes
    } catch (const std::runtime_error& error) {
      const std::string what = error.what();
      const bool named = what.find(scratch_directory().string()) != std::string::npos &&
                         what.find("File too large") != std::string::npos;
      _exit(named ? 0 : 4);
    }
    _exit(5);
  }
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "4: message without the directory or reason; 5: no throw";
}

}  // namespace
}  // namespace clothcmp
