// read_states on crafted and damaged states.bin files (docs/hardening.md): a header whose sizes
// overflow, a truncated file and extra bytes are each bad input naming the file and what
// was wrong, found before anything is allocated.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "cli_process.h"
#include "core/run_files.h"
#include "core/text.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using clothcmp::BadInput;
using clothcmp::read_states;
using clothcmp::StatesWriter;
using clothcmp::Vec3;

// Each test has its own empty directory, dir_.
class RunFilesHardening : public ScratchDirTest {};

// The message read_states throws for `path`, "" when it reads the file.
std::string read_error(const fs::path& path) {
  try {
    read_states(path);
  } catch (const BadInput& error) {
    return error.what();
  }
  return "";
}

// A states.bin header: magic, version 1, n vertices, m frames, flags.
std::string header(std::uint32_t n, std::uint32_t m, std::uint32_t flags) {
  std::string bytes = "CLTHSTAT";
  for (std::uint32_t value : {std::uint32_t{1}, n, m, flags}) {
    bytes.append(reinterpret_cast<const char*>(&value), sizeof value);
  }
  return bytes;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// A valid file of 2 frames of 4 vertices with velocities.
void write_valid(const fs::path& path) {
  StatesWriter writer(path, 4, true);
  const std::vector<Vec3> x(4, Vec3(1.0, 2.0, 3.0)), v(4, Vec3::Zero());
  writer.append(0, 0.0, x, v);
  writer.append(1, 0.1, x, v);
  writer.commit();
}

using cli_process::in_limited_child;

// n = (2^33 - 2) / 3 vertices make a record of 16 + 24 n = 2^36 bytes; 2^28 of them are
// 2^64 bytes, which wraps to 0, so the header-only file of 24 bytes matched "24 + record m"
// and the reader went on to allocate 2^28 frames of 68 GB each.
TEST_F(RunFilesHardening, AHeaderWhoseSizeOverflowsIsRefusedBeforeAllocating) {
  const fs::path& dir = dir_;
  const fs::path path = dir / "states.bin";
  const std::uint32_t n = 2863311530u, m = 1u << 28;
  ASSERT_EQ((16 + std::uint64_t{n} * 24) * m, 0u);  // wraps to exactly 0
  write_bytes(path, header(n, m, 0));
  const int code = in_limited_child(std::size_t{512} << 20, [&] {
    const std::string message = read_error(path);
    const bool named = message.find(path.string()) != std::string::npos &&
                       message.find("268435456 frames") != std::string::npos &&
                       message.find("2863311530 vertices") != std::string::npos;
    if (!named) std::fprintf(stderr, "message: %s\n", message.c_str());
    return named ? 0 : 1;
  });
  EXPECT_EQ(code, 0) << "2: the reader tried to allocate; 1: no BadInput naming the file "
                        "and its header's sizes";
  // With velocities the same header wraps differently, still refused.
  write_bytes(path, header(0xFFFFFFFFu, 0xFFFFFFFFu, 1));
  EXPECT_NE(read_error(path).find(path.string()), std::string::npos);
}

TEST_F(RunFilesHardening, ATruncatedFileSaysTruncatedWithBothSizes) {
  const fs::path& dir = dir_;
  const fs::path path = dir / "states.bin";
  write_valid(path);
  const std::uintmax_t size = fs::file_size(path);  // 24 + 2 x (16 + 4 x 48 + 4) = 448
  ASSERT_EQ(size, 448u);
  ASSERT_EQ(read_states(path).size(), 2u);
  fs::resize_file(path, size - 1);
  const std::string message = read_error(path);
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  EXPECT_NE(message.find("447 bytes"), std::string::npos) << message;
  EXPECT_NE(message.find("448 bytes"), std::string::npos) << message;
  // Only the header, and not even all of it.
  fs::resize_file(path, 24);
  EXPECT_NE(read_error(path).find("truncated"), std::string::npos);
  fs::resize_file(path, 20);
  EXPECT_NE(read_error(path).find("truncated header"), std::string::npos);
}

TEST_F(RunFilesHardening, ExtraBytesAfterTheLastFrameAreRefused) {
  const fs::path& dir = dir_;
  const fs::path path = dir / "states.bin";
  write_valid(path);
  std::ofstream(path, std::ios::binary | std::ios::app) << "junk";
  const std::string message = read_error(path);
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("extra bytes"), std::string::npos) << message;
  EXPECT_NE(message.find("452 bytes"), std::string::npos) << message;
  EXPECT_NE(message.find("2 frames of 4 vertices"), std::string::npos) << message;
}

}  // namespace
