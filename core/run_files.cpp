#include "core/run_files.h"

#include <unistd.h>

#include <bit>
#include <charconv>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include "core/text.h"

namespace clothcmp {

static_assert(std::endian::native == std::endian::little,
              "states.bin is written in the host's byte order, assumed little-endian");

namespace {

constexpr char kMagic[8] = {'C', 'L', 'T', 'H', 'S', 'T', 'A', 'T'};
constexpr std::uint32_t kVersion = 1;
constexpr std::streamoff kFrameCountOffset = 16;

template <typename T>
void put(std::ostream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <typename T>
bool get(std::istream& in, T& value) {
  return static_cast<bool>(in.read(reinterpret_cast<char*>(&value), sizeof(T)));
}

void put_vectors(std::ostream& out, std::span<const Vec3> values) {
  // Vec3 is three packed doubles, so the span is the 3n doubles the format wants.
  static_assert(sizeof(Vec3) == 3 * sizeof(double));
  out.write(reinterpret_cast<const char*>(values.data()),
            static_cast<std::streamsize>(values.size() * sizeof(Vec3)));
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path path)
    : path_(std::move(path)),
      temporary_(path_.string() + ".tmp-" + std::to_string(::getpid())),
      stream_(temporary_, std::ios::binary | std::ios::trunc) {
  if (!stream_) throw std::runtime_error(temporary_.string() + ": cannot create file");
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  stream_.close();
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
}

void AtomicFile::commit() {
  stream_.flush();
  if (!stream_) throw std::runtime_error(temporary_.string() + ": write failed");
  stream_.close();
  std::filesystem::rename(temporary_, path_);
  committed_ = true;
}

void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  AtomicFile file(path);
  file.stream() << text;
  file.commit();
}

StatesWriter::StatesWriter(const std::filesystem::path& path, int vertex_count,
                           bool with_velocities)
    : file_(path), vertex_count_(vertex_count), with_velocities_(with_velocities) {
  std::ofstream& out = file_.stream();
  out.write(kMagic, sizeof kMagic);
  put(out, kVersion);
  put(out, static_cast<std::uint32_t>(vertex_count));
  put(out, std::uint32_t{0});  // frame count, patched by commit()
  put(out, static_cast<std::uint32_t>(with_velocities ? 1 : 0));
}

void StatesWriter::append(std::int64_t frame, double time, std::span<const Vec3> positions,
                          std::span<const Vec3> velocities) {
  std::ofstream& out = file_.stream();
  put(out, frame);
  put(out, time);
  put_vectors(out, positions.first(vertex_count_));
  if (with_velocities_) put_vectors(out, velocities.first(vertex_count_));
  ++frames_;
}

void StatesWriter::commit() {
  std::ofstream& out = file_.stream();
  out.seekp(kFrameCountOffset);
  put(out, frames_);
  file_.commit();
}

std::vector<StoredFrame> read_states(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BadInput(name + ": cannot open");
  char magic[8];
  std::uint32_t version = 0, n = 0, m = 0, flags = 0;
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0) {
    throw BadInput(name + ": not a clothcmp states file (bad magic)");
  }
  if (!get(in, version) || version != kVersion) {
    throw BadInput(name + ": unsupported states version " + std::to_string(version));
  }
  if (!get(in, n) || !get(in, m) || !get(in, flags)) {
    throw BadInput(name + ": truncated header");
  }
  const bool with_velocities = (flags & 1u) != 0;
  // The header is untrusted: its sizes are checked against the file's, without overflow,
  // before anything is allocated.
  std::error_code error;
  const std::uintmax_t actual = std::filesystem::file_size(path, error);
  if (error) throw BadInput(name + ": cannot read its size: " + error.message());
  const std::uint64_t record = 16 + std::uint64_t{n} * 24 * (with_velocities ? 2 : 1);
  std::uint64_t records = 0, expected = 0;
  if (__builtin_mul_overflow(record, std::uint64_t{m}, &records) ||
      __builtin_add_overflow(records, std::uint64_t{24}, &expected)) {
    throw BadInput(
        name + ": header declares " + std::to_string(m) + " frames of " + std::to_string(n) +
        " vertices, more bytes than any file holds (file: " + std::to_string(actual) + " bytes)");
  }
  if (actual != expected) {
    const std::string declared = "its header declares " + std::to_string(m) + " frames of " +
                                 std::to_string(n) + " vertices" +
                                 (with_velocities ? " with velocities" : "") + ", " +
                                 std::to_string(expected) + " bytes";
    throw BadInput(name + (actual < expected ? ": truncated: " : ": extra bytes: ") +
                   std::to_string(actual) + " bytes, but " + declared);
  }
  std::vector<StoredFrame> frames(m);
  for (StoredFrame& frame : frames) {
    get(in, frame.frame);
    get(in, frame.time);
    frame.positions.resize(n);
    in.read(reinterpret_cast<char*>(frame.positions.data()), std::streamsize{n} * 24);
    if (with_velocities) {
      frame.velocities.resize(n);
      in.read(reinterpret_cast<char*>(frame.velocities.data()), std::streamsize{n} * 24);
    }
  }
  if (!in) throw BadInput(name + ": truncated");
  return frames;
}

std::string format_double(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string mesh_obj(const Model& model, std::span<const Vec3> positions) {
  std::string text = "# clothcmp mesh: " + std::to_string(positions.size()) + " vertices, " +
                     std::to_string(model.triangles.size()) + " triangles\n";
  for (const Vec3& x : positions) {
    text += "v " + format_double(x.x()) + ' ' + format_double(x.y()) + ' ' + format_double(x.z()) +
            '\n';
  }
  for (const auto& t : model.triangles) {
    text += "f " + std::to_string(t[0] + 1) + ' ' + std::to_string(t[1] + 1) + ' ' +
            std::to_string(t[2] + 1) + '\n';
  }
  return text;
}

}  // namespace clothcmp
