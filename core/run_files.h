#pragma once
// The files a run writes and later commands read back. Every file is written to a
// temporary name beside its destination and renamed into place when complete, so a
// reader never sees a partial file.
//
// states.bin (version 1), little-endian IEEE-754:
//   bytes 0-7   magic "CLTHSTAT"
//   u32         version (1)
//   u32         vertex count n
//   u32         stored frame count m
//   u32         flags (bit 0: velocities present)
//   then m records, each:
//     i64       frame index (0 = initial state)
//     f64       simulated time, s
//     f64[3n]   positions x0 y0 z0 x1 ... in m, vertex order of the Model
//     f64[3n]   velocities in m/s (when flag bit 0 is set)
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/vec.h"

namespace clothcmp {

// A file written under a temporary name and renamed to `path` by commit(); removed if
// destroyed uncommitted.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return stream_; }
  // Flushes, checks for write errors and renames; throws std::runtime_error on failure.
  void commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path temporary_;
  std::ofstream stream_;
  bool committed_ = false;
};

// Writes `text` to `path` atomically.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

struct StoredFrame {
  std::int64_t frame = 0;
  double time = 0.0;
  std::vector<Vec3> positions;
  std::vector<Vec3> velocities;  // empty when the file has none
};

class StatesWriter {
 public:
  StatesWriter(const std::filesystem::path& path, int vertex_count, bool with_velocities);
  void append(std::int64_t frame, double time, std::span<const Vec3> positions,
              std::span<const Vec3> velocities);
  void commit();  // patches the frame count in the header, then renames into place

 private:
  AtomicFile file_;
  int vertex_count_;
  bool with_velocities_;
  std::uint32_t frames_ = 0;
};

// Reads a whole states.bin; throws BadInput (a std::runtime_error) naming the file and
// what was wrong on any defect: bad magic or version, a header whose sizes do not match
// the file's (checked before anything is allocated), a truncated file or extra bytes.
std::vector<StoredFrame> read_states(const std::filesystem::path& path);

// Wavefront OBJ of the mesh in the given positions (vertices then triangles).
std::string mesh_obj(const Model& model, std::span<const Vec3> positions);

// Shortest decimal text that reads back to exactly `value` (std::to_chars).
std::string format_double(double value);

}  // namespace clothcmp
