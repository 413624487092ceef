#include "core/frame_store.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace clothcmp {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "a frame is stored as packed Vec3s");

std::filesystem::path scratch_directory() {
  const char* tmpdir = std::getenv("TMPDIR");
  std::error_code error;
  if (tmpdir != nullptr && *tmpdir != '\0' && std::filesystem::is_directory(tmpdir, error)) {
    return tmpdir;
  }
  return "/tmp";
}

struct FrameStore::File {
  int fd = -1;
  std::size_t vertices = 0;
  std::size_t frame_bytes = 0;
  std::size_t frames = 0;  // appended
  std::filesystem::path directory;

  std::mutex mapping;                      // held while (re)mapping
  std::atomic<const Vec3*> base{nullptr};  // the mapping of the first `mapped` frames
  std::atomic<std::size_t> mapped{0};
  std::size_t mapped_bytes = 0;
  // Mappings a remap replaced, unmapped only with the file: a frame handed out from one
  // stays readable while another thread maps the frames appended since.
  std::vector<std::pair<void*, std::size_t>> retired;

  ~File() {
    if (mapped_bytes > 0) munmap(const_cast<Vec3*>(base.load()), mapped_bytes);
    for (const auto& [map, bytes] : retired) munmap(map, bytes);
    if (fd >= 0) close(fd);
  }

  [[noreturn]] void fail(const char* what, int error) const {
    throw std::runtime_error(directory.string() + ": cannot " + what +
                             " a scratch file for a run's frames: " + std::strerror(error) +
                             " (set TMPDIR to a directory with more room)");
  }
};

namespace {

// An unnamed file in `dir`: gone when the last descriptor closes, however the process ends.
int open_unnamed(const std::filesystem::path& dir) {
  int fd = open(dir.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (fd >= 0 || (errno != EOPNOTSUPP && errno != EISDIR && errno != EINVAL)) return fd;
  // A file system without O_TMPFILE: a named file, unlinked at once.
  std::string name = (dir / "clothcmp-frames-XXXXXX").string();
  fd = mkostemp(name.data(), O_CLOEXEC);
  if (fd >= 0) unlink(name.c_str());
  return fd;
}

}  // namespace

void FrameStore::push_back(std::span<const Vec3> state) {
  if (!file_) {
    auto file = std::make_shared<File>();
    file->directory = scratch_directory();
    file->vertices = state.size();
    file->frame_bytes = state.size_bytes();
    file->fd = open_unnamed(file->directory);
    if (file->fd < 0) file->fail("create", errno);
    file_ = std::move(file);
  }
  File& f = *file_;
  if (state.size() != f.vertices) {
    throw std::invalid_argument("FrameStore: a frame of " + std::to_string(state.size()) +
                                " vertices after frames of " + std::to_string(f.vertices));
  }
  std::size_t offset = 0;
  if (__builtin_mul_overflow(f.frames, f.frame_bytes, &offset) ||
      offset > static_cast<std::size_t>(INT64_MAX) - f.frame_bytes) {
    f.fail("grow", EFBIG);
  }
  const char* bytes = reinterpret_cast<const char*>(state.data());
  for (std::size_t done = 0; done < f.frame_bytes;) {
    const ssize_t wrote =
        pwrite(f.fd, bytes + done, f.frame_bytes - done, static_cast<off_t>(offset + done));
    if (wrote < 0 && errno == EINTR) continue;
    if (wrote <= 0) f.fail("write", wrote < 0 ? errno : ENOSPC);
    done += static_cast<std::size_t>(wrote);
  }
  ++f.frames;
}

std::size_t FrameStore::size() const { return file_ ? file_->frames : 0; }

std::size_t FrameStore::vertices() const { return file_ ? file_->vertices : 0; }

std::span<const Vec3> FrameStore::operator[](std::size_t k) const {
  if (!file_ || k >= file_->frames) {
    throw std::out_of_range("FrameStore: frame " + std::to_string(k) + " of " +
                            std::to_string(size()));
  }
  File& f = *file_;
  if (f.frame_bytes == 0) return {};
  if (k >= f.mapped.load(std::memory_order_acquire)) {
    const std::lock_guard<std::mutex> lock(f.mapping);
    if (k >= f.mapped.load(std::memory_order_relaxed)) {
      if (f.mapped_bytes > 0)
        f.retired.emplace_back(const_cast<Vec3*>(f.base.load()), f.mapped_bytes);
      f.mapped_bytes = 0;
      const std::size_t bytes = f.frames * f.frame_bytes;  // checked in push_back
      void* map = mmap(nullptr, bytes, PROT_READ, MAP_SHARED, f.fd, 0);
      if (map == MAP_FAILED) f.fail("map", errno);
      f.mapped_bytes = bytes;
      f.base.store(static_cast<const Vec3*>(map), std::memory_order_relaxed);
      f.mapped.store(f.frames, std::memory_order_release);
    }
  }
  return {f.base.load(std::memory_order_relaxed) + k * f.vertices, f.vertices};
}

void FrameStore::forget(std::size_t k) const {
  if (!file_ || k >= file_->mapped.load(std::memory_order_acquire)) return;
  const File& f = *file_;
  // Only the pages wholly inside the frame: a neighbour's shared page stays.
  static const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const auto start =
      reinterpret_cast<std::uintptr_t>(f.base.load(std::memory_order_relaxed)) + k * f.frame_bytes;
  const std::uintptr_t first = (start + page - 1) / page * page;
  const std::uintptr_t end = (start + f.frame_bytes) / page * page;
  if (end > first) madvise(reinterpret_cast<void*>(first), end - first, MADV_DONTNEED);
}

}  // namespace clothcmp
