#pragma once
// Scratch directories of the tests, under the system's temporary directory. Each is named
// after its owner, this process and a count of this process's scratch directories, so that
// parallel ctest processes never share one, nor two owners in one process; each is removed
// with everything in it.
// - ScratchDirTest: a test fixture with its own empty directory, dir_, named after the test
//   suite and the test, removed after the test.
// - ScratchDir: an empty directory for as long as the object lives, for a test without the
//   fixture, a helper that makes a directory, or a program without GoogleTest.
// - scratch_path: the unique path alone, nothing created.
// A program without GoogleTest (tests/fuzz/) defines CLOTHCMP_SCRATCH_DIR_NO_GTEST before
// including this header, and gets ScratchDir and scratch_path only.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>

// A path of its own under the system's temporary directory, not created:
// clothcmp_NAME_PID_N, N counting the calls in this process ('/' in NAME becomes '_', so
// that a parameterised test's name gives one directory, not nested ones).
inline std::filesystem::path scratch_path(const std::string& name) {
  static std::atomic<unsigned> count{0};
  std::string part = name;
  std::replace(part.begin(), part.end(), '/', '_');
  return std::filesystem::temp_directory_path() /
         ("clothcmp_" + part + "_" + std::to_string(getpid()) + "_" + std::to_string(count++));
}

// An empty directory at scratch_path(name), removed with everything in it when the object
// is destroyed. Moving it hands the directory on.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name) : path_(scratch_path(name)) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    if (path_.empty()) return;
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(ScratchDir&& other) noexcept : path_(std::exchange(other.path_, {})) {}
  ScratchDir& operator=(ScratchDir&&) = delete;
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

#ifndef CLOTHCMP_SCRATCH_DIR_NO_GTEST
#include <gtest/gtest.h>

// A test fixture with its own empty directory, dir_, at scratch_path(SUITE_TEST), removed
// after the test. A fixture that overrides SetUp calls ScratchDirTest::SetUp() first.
class ScratchDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = scratch_path(std::string(test->test_suite_name()) + "_" + test->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path dir_;
};
#endif
