#pragma once
// The per-vertex states of a run's output frames, [frame][vertex], kept in an unnamed
// scratch file instead of in memory, and read back through a read-only mapping.
//
// Why: a comparison reads every frame of every run, and held in memory those frames
// grow with frames x runs x vertices (653 MB for two 256x256 runs of 91 frames). Here a
// frame costs memory only while the metrics read it, and the kernel can drop it again:
// the memory a comparison needs no longer grows with its length. The file is unnamed
// (O_TMPFILE, else created and unlinked at once), so it disappears with the process,
// however the process ends.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>

#include "core/vec.h"

namespace clothcmp {

// Where scratch files go: $TMPDIR when it is set to a directory, else /tmp.
std::filesystem::path scratch_directory();

class FrameStore {
 public:
  // An empty store; the first push_back fixes the vertex count.
  FrameStore() = default;
  // Copies share the frames (they are not copied): a copy sees later push_backs too.
  FrameStore(const FrameStore&) = default;
  FrameStore& operator=(const FrameStore&) = default;
  FrameStore(FrameStore&&) noexcept = default;
  FrameStore& operator=(FrameStore&&) noexcept = default;

  // Appends one frame. Throws std::invalid_argument when its vertex count is not the
  // first frame's, and std::runtime_error naming the scratch directory and the reason
  // when the scratch file cannot be created or written (a full disk, a file size limit).
  // Invalidates spans returned earlier.
  void push_back(std::span<const Vec3> state);

  std::size_t size() const;
  bool empty() const { return size() == 0; }
  std::size_t vertices() const;

  // Frame k (k < size()), valid until the next push_back. Reading is thread-safe once
  // appending is over; the first read after an append maps the file.
  std::span<const Vec3> operator[](std::size_t k) const;
  // Frame k is not needed again soon: its pages leave this process's resident set (they
  // stay in the file, and a later read maps them back). Readers that pass over every
  // frame call it, so that the memory a pass takes does not grow with the frames.
  void forget(std::size_t k) const;

  std::span<const Vec3> front() const { return (*this)[0]; }
  std::span<const Vec3> back() const { return (*this)[size() - 1]; }

 private:
  struct File;
  std::shared_ptr<File> file_;
};

}  // namespace clothcmp
