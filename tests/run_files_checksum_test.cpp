// states.bin version 2 (docs/run-files.md): each record carries the CRC-32 of its bytes, written by
// StatesWriter and checked by read_states, which still reads version 1 files (no
// checksums). Every single-bit flip of a small file is refused, naming the file and what
// was wrong; a newer version is refused. Also AtomicFile and FileSet under a file size
// limit: the write error names the file and the reason, and nothing is left behind.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/file_set.h"
#include "core/run_files.h"
#include "core/text.h"
#include "scratch_dir.h"
#include "test_files.h"

namespace {

namespace fs = std::filesystem;
using clothcmp::BadInput;
using clothcmp::read_states;
using clothcmp::StatesWriter;
using clothcmp::StoredFrame;
using clothcmp::Vec3;

using test_files::read_text;

// Each test has its own empty directory, dir_.
class RunFilesChecksum : public ScratchDirTest {};

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// The message read_states throws for `path`, "" when it reads the file.
std::string read_error(const fs::path& path) {
  try {
    read_states(path);
  } catch (const BadInput& error) {
    return error.what();
  }
  return "";
}

template <typename T>
void append(std::string& bytes, const T& value) {
  bytes.append(reinterpret_cast<const char*>(&value), sizeof value);
}

// Frames of `n` vertices whose every coordinate differs.
std::vector<StoredFrame> sample_frames(int n, int m, bool with_velocities) {
  std::vector<StoredFrame> frames(m);
  for (int k = 0; k < m; ++k) {
    frames[k].frame = 10 * k;
    frames[k].time = 0.25 * k;
    for (int i = 0; i < n; ++i) {
      frames[k].positions.emplace_back(k + 0.5 * i, -1.0 - i, 1e-3 * (k + i));
      if (with_velocities) frames[k].velocities.emplace_back(i - k, 2.0 * i, -0.125);
    }
  }
  return frames;
}

void write_frames(const fs::path& path, const std::vector<StoredFrame>& frames, int n,
                  bool with_velocities) {
  StatesWriter writer(path, n, with_velocities);
  for (const StoredFrame& f : frames) writer.append(f.frame, f.time, f.positions, f.velocities);
  writer.commit();
}

void expect_equal(const std::vector<StoredFrame>& read, const std::vector<StoredFrame>& written) {
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t k = 0; k < read.size(); ++k) {
    EXPECT_EQ(read[k].frame, written[k].frame);
    EXPECT_EQ(read[k].time, written[k].time);
    EXPECT_EQ(read[k].positions, written[k].positions);
    EXPECT_EQ(read[k].velocities, written[k].velocities);
  }
}

TEST_F(RunFilesChecksum, VersionTwoRoundTripsWithACrcPerRecord) {
  const fs::path& dir = dir_;
  for (bool with_velocities : {true, false}) {
    const fs::path path = dir / "states.bin";
    const std::vector<StoredFrame> frames = sample_frames(3, 4, with_velocities);
    write_frames(path, frames, 3, with_velocities);
    const std::string bytes = read_text(path);
    const std::size_t record = 16 + 3 * 24 * (with_velocities ? 2 : 1) + 4;
    ASSERT_EQ(bytes.size(), 24 + 4 * record);
    std::uint32_t version = 0, count = 0;
    std::memcpy(&version, bytes.data() + 8, 4);
    std::memcpy(&count, bytes.data() + 16, 4);
    EXPECT_EQ(version, 2u);
    EXPECT_EQ(count, 4u);
    expect_equal(read_states(path), frames);
    EXPECT_EQ(fs::directory_iterator(dir)->path(), path) << "a temporary was left";
  }
}

// The old layout, built byte by byte: version 1, no checksum after a record.
TEST_F(RunFilesChecksum, AVersionOneFileStillReads) {
  const fs::path& dir = dir_;
  const fs::path path = dir / "states.bin";
  const std::vector<StoredFrame> frames = sample_frames(2, 3, true);
  std::string bytes = "CLTHSTAT";
  for (std::uint32_t value : {1u, 2u, 3u, 1u}) append(bytes, value);
  for (const StoredFrame& f : frames) {
    append(bytes, f.frame);
    append(bytes, f.time);
    for (const Vec3& x : f.positions) append(bytes, x);
    for (const Vec3& v : f.velocities) append(bytes, v);
  }
  ASSERT_EQ(bytes.size(), 24 + 3 * (16 + 2 * 48u));
  write_bytes(path, bytes);
  expect_equal(read_states(path), frames);
}

// Every single-bit flip of a small file, header included, is refused naming the file; in
// a record it is a checksum mismatch naming the record.
TEST_F(RunFilesChecksum, EverySingleBitFlipIsRefused) {
  const fs::path& dir = dir_;
  const fs::path path = dir / "states.bin";
  write_frames(path, sample_frames(2, 3, true), 2, true);
  const std::string good = read_text(path);
  const std::size_t record = 16 + 2 * 48 + 4;
  ASSERT_EQ(good.size(), 24 + 3 * record);
  int undetected = 0;
  for (std::size_t byte = 0; byte < good.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      std::string bad = good;
      bad[byte] = static_cast<char>(bad[byte] ^ (1 << bit));
      write_bytes(path, bad);
      const std::string message = read_error(path);
      const bool named = message.rfind(path.string() + ": ", 0) == 0;
      if (!named) {
        ++undetected;
        ADD_FAILURE() << "byte " << byte << " bit " << bit << ": \"" << message << "\"";
        continue;
      }
      if (byte < 24) continue;
      const std::size_t k = (byte - 24) / record;
      EXPECT_NE(message.find(": record " + std::to_string(k) + " (frame "), std::string::npos)
          << "byte " << byte << " bit " << bit << ": " << message;
      EXPECT_NE(message.find("checksum mismatch (corrupt file)"), std::string::npos) << message;
    }
    if (undetected > 10) break;
  }
  // The message names the stored frame too.
  std::string bad = good;
  bad[24 + record + 40] ^= 1;
  write_bytes(path, bad);
  EXPECT_EQ(read_error(path),
            path.string() + ": record 1 (frame 10): checksum mismatch (corrupt file)");
}

TEST_F(RunFilesChecksum, ANewerVersionIsRefused) {
  const fs::path& dir = dir_;
  const fs::path path = dir / "states.bin";
  write_frames(path, sample_frames(2, 1, true), 2, true);
  std::string bytes = read_text(path);
  for (std::uint32_t version : {3u, 0u}) {
    std::memcpy(bytes.data() + 8, &version, 4);
    write_bytes(path, bytes);
    const std::string message = read_error(path);
    EXPECT_EQ(
        message.rfind(path.string() + ": unsupported states version " + std::to_string(version), 0),
        0u)
        << message;
  }
}

// Runs `body` in a child whose files may not grow past `bytes`, with SIGXFSZ at its
// default; the child's exit code, 128 + signal if it was killed.
int with_file_size_limit(rlim_t bytes, const std::function<int()>& body) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_DFL);
    const rlimit limit{bytes, bytes};
    setrlimit(RLIMIT_FSIZE, &limit);
    int code = 1;
    try {
      code = body();
    } catch (...) {
      code = 3;
    }
    std::fflush(nullptr);
    _exit(code);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Under a file size limit a states file that outgrows it is an error naming the file and
// the reason, not a kill, and the older file and nothing else is left.
TEST_F(RunFilesChecksum, AFileSizeLimitIsAnErrorNamingTheFile) {
  const fs::path& dir = dir_;
  const fs::path path = dir / "states.bin";
  write_frames(path, sample_frames(2, 1, true), 2, true);
  const std::string old = read_text(path);
  const std::vector<StoredFrame> big = sample_frames(1000, 4, true);  // 4 x 48 kB
  const int code = with_file_size_limit(20000, [&] {
    try {
      write_frames(path, big, 1000, true);
    } catch (const std::runtime_error& error) {
      const std::string expected = path.string() + ": cannot write: File too large";
      if (error.what() == expected) return 0;
      std::fprintf(stderr, "message: %s\n", error.what());
      return 1;
    }
    return 2;
  });
  EXPECT_EQ(code, 0) << "1: the message; 2: no error; 128 + " << SIGXFSZ << ": killed by SIGXFSZ";
  EXPECT_EQ(read_text(path), old);
  std::vector<fs::path> left;
  for (const auto& entry : fs::directory_iterator(dir)) left.push_back(entry.path());
  EXPECT_EQ(left, std::vector<fs::path>{path});
}

// A FileSet whose last file cannot be written changes nothing; committed, it replaces the
// older files and removes the stale ones.
TEST_F(RunFilesChecksum, AFileSetReplacesAllOrNothing) {
  const fs::path& dir = dir_;
  write_bytes(dir / "a.txt", "old a");
  write_bytes(dir / "stale.bin", "old stale");
  write_bytes(dir / "summary.json", "old summary");
  const int code = with_file_size_limit(1000, [&] {
    clothcmp::FileSet files;
    files.add(dir / "a.txt", "new a");
    files.remove_on_commit(dir / "stale.bin");
    try {
      files.add(dir / "summary.json", std::string(2000, 'x'));
      files.commit();
    } catch (const std::runtime_error& error) {
      return std::string(error.what()) ==
                     (dir / "summary.json").string() + ": cannot write: File too large"
                 ? 0
                 : 1;
    }
    return 2;
  });
  EXPECT_EQ(code, 0);
  EXPECT_EQ(read_text(dir / "a.txt"), "old a");
  EXPECT_EQ(read_text(dir / "stale.bin"), "old stale");
  EXPECT_EQ(read_text(dir / "summary.json"), "old summary");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 3);

  clothcmp::FileSet files;
  files.add(dir / "a.txt", "new a");
  files.remove_on_commit(dir / "stale.bin");
  files.remove_on_commit(dir / "a.txt");  // written by the set: kept
  files.add(dir / "summary.json", "new summary");
  files.commit();
  EXPECT_EQ(read_text(dir / "a.txt"), "new a");
  EXPECT_FALSE(fs::exists(dir / "stale.bin"));
  EXPECT_EQ(read_text(dir / "summary.json"), "new summary");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
}

}  // namespace
