#pragma once
// The files a run writes and later commands read back. Every file is written to a
// temporary name beside its destination, every write checked, and renamed into place
// when complete, so a reader never sees a partial file; a FileSet replaces a run
// directory's files together (core/file_set.h).
//
// states.bin (version 2; version 1 is read too), little-endian IEEE-754:
//   bytes 0-7   magic "CLTHSTAT"
//   u32         version (2)
//   u32         vertex count n
//   u32         stored frame count m
//   u32         flags (bit 0: velocities present; the other bits are 0)
//   then m records, each:
//     i64       frame index (0 = initial state)
//     f64       simulated time, s
//     f64[3n]   positions x0 y0 z0 x1 ... in m, vertex order of the Model
//     f64[3n]   velocities in m/s (when flag bit 0 is set)
//     u32       CRC-32 (zlib's crc32) of the record's bytes before it (version 2 only)
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/model.h"
#include "core/vec.h"

namespace clothcmp {

// Temporaries removed on the way out. Every temporary file (each AtomicFile's) and every
// temporary directory a caller names with RemoveOnSignal is recorded in a process-wide
// registry while it exists; install_temporary_cleanup() makes SIGINT, SIGTERM and SIGHUP
// remove what the registry holds, then end the process by that signal at its default
// action, so that its parent sees "killed by SIGINT". The handler is async-signal-safe:
// it takes no lock and allocates nothing. It does not clean up after SIGKILL, a crash, or
// a signal it does not handle, nor a temporary another thread creates while it runs.
//
// Installs the handlers, once, at the start of main(). A signal whose disposition is not
// the default (ignored under nohup, or handled by someone else) is left as it is.
void install_temporary_cleanup();

struct TemporarySlot;  // an entry of the registry, in core/run_files.cpp

// Records `path`, a temporary of this process, for install_temporary_cleanup()'s handler
// until destroyed or release()d. A file is unlinked; a directory is removed with
// everything in it, at most 8 levels deep (read with the getdents64 system call, not
// readdir, which allocates). The caller creates, renames and removes the temporary
// itself. A path of PATH_MAX bytes or more, or one recorded when memory for the registry
// runs out, is not recorded: it is then left behind by a signal, as without the handler.
class RemoveOnSignal {
 public:
  enum class Kind { file, directory };
  RemoveOnSignal(const std::filesystem::path& path, Kind kind);
  ~RemoveOnSignal() { release(); }
  RemoveOnSignal(const RemoveOnSignal&) = delete;
  RemoveOnSignal& operator=(const RemoveOnSignal&) = delete;
  // Forgets the path (after it was renamed into place or removed). Idempotent.
  void release();

 private:
  TemporarySlot* slot_ = nullptr;  // the registry's entry; null when not recorded
};

// While one lives, SIGINT, SIGTERM and SIGHUP wait: they are blocked in the thread that
// holds it, and install_temporary_cleanup()'s handler, run on another thread, waits until
// none is left before it cleans up and ends the process. For work that must not be cut in
// two, such as a FileSet's renames (core/file_set.h).
class DeferredSignals {
 public:
  DeferredSignals();
  ~DeferredSignals();
  DeferredSignals(const DeferredSignals&) = delete;
  DeferredSignals& operator=(const DeferredSignals&) = delete;

 private:
  sigset_t previous_{};  // this thread's mask before
};

// What is at `path`, for a message: "a symbolic link", "a directory", "a FIFO", ...
std::string file_kind_at(const std::filesystem::path& path);

// A file written under a temporary name beside `path` ("PATH.tmp-PID") and renamed to
// `path` by publish(); the temporary is removed if the file is destroyed unpublished, or
// by install_temporary_cleanup()'s handler if a signal ends the process first.
// Nothing at either name is followed: the temporary is created anew (O_EXCL, O_NOFOLLOW;
// a stale one of that name is removed first), and a destination that exists as anything
// but a regular file (a symbolic link, a directory, a FIFO) is refused with BadInput
// before anything is written.
// Every write is checked, flush and close included: a failure throws std::runtime_error
// "PATH: cannot write: REASON" (strerror's text), PATH the destination. SIGXFSZ is
// ignored while the process has it at its default, so a file size limit is EFBIG, an
// error, rather than the process killed.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, std::size_t size);
  void write(std::string_view bytes) { write(bytes.data(), bytes.size()); }
  // Overwrites `size` bytes at `offset`, inside what was written already.
  void overwrite(std::uint64_t offset, const void* data, std::size_t size);
  // Writes out what is buffered and closes the temporary; throws on failure. Idempotent.
  void finish();
  // finish(), then renames the temporary to the destination.
  void publish();

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temporary() const { return temporary_; }

 private:
  void drain();                             // writes the buffer out
  [[noreturn]] void fail(int error) const;  // throws "PATH: cannot write: REASON"

  std::filesystem::path path_;
  std::filesystem::path temporary_;
  RemoveOnSignal on_signal_;  // the temporary's entry, released when renamed or removed
  int fd_ = -1;
  std::vector<char> buffer_;
  std::uint64_t written_ = 0;  // bytes handed to the kernel
  bool published_ = false;
};

// Writes `text` to `path` atomically.
void write_file_atomically(const std::filesystem::path& path, std::string_view text);

struct StoredFrame {
  std::int64_t frame = 0;
  double time = 0.0;
  std::vector<Vec3> positions;
  std::vector<Vec3> velocities;  // empty when the file has none
};

// What identifies one states.bin, recorded in the summary written beside it so that a
// reader can tell the two belong together: its size and the CRC-32 (zlib's crc32) of its
// bytes but the records' own checksums. (A record followed by its CRC-32 changes a running
// CRC-32 by the same amount whatever the record holds, so a CRC of every byte would be the
// same for all files of one size.)
struct StatesIdentity {
  std::uint64_t bytes = 0;
  std::uint32_t crc32 = 0;
  bool operator==(const StatesIdentity&) const = default;
};

// Writes a states.bin of the current version.
class StatesWriter {
 public:
  // Into a file of its own, renamed into place by commit().
  StatesWriter(const std::filesystem::path& path, int vertex_count, bool with_velocities);
  // Into `file` (of a FileSet, which publishes it), closed by finish().
  StatesWriter(AtomicFile& file, int vertex_count, bool with_velocities);
  void append(std::int64_t frame, double time, std::span<const Vec3> positions,
              std::span<const Vec3> velocities);
  void finish();  // patches the frame count in the header and closes the file
  void commit();  // finish(), then renames into place (a writer of its own file only)
  // The finished file's size and checksum (after finish()).
  StatesIdentity identity() const;

 private:
  void write_header();
  void write_checksummed(const void* data, std::size_t size);  // and adds them to the CRCs

  std::unique_ptr<AtomicFile> owned_;
  AtomicFile& file_;
  int vertex_count_;
  bool with_velocities_;
  std::uint32_t frames_ = 0;
  std::uint64_t checksummed_bytes_ = 0;  // of the records, their checksums left out
  std::uint32_t records_crc_ = 0;        // CRC-32 of those; the header's is joined at the end
  bool finished_ = false;
};

// A states.bin's header, read and checked against the file's size.
struct StatesHeader {
  std::uint32_t version = 0;
  std::uint32_t vertices = 0;
  std::uint32_t frames = 0;  // records
  bool velocities = false;
  std::uint64_t bytes = 0;  // the file's size
};

// What a reader checks of a states file besides its format, each when given: the header,
// before anything is allocated for a record, and the whole file's identity once its last
// record is read, before for_each_state returns. Each throws to refuse the file.
struct StatesChecks {
  std::function<void(const StatesHeader&)> header;
  std::function<void(const StatesIdentity&)> identity;
};

// Reads a whole states.bin, version 1 or 2; throws BadInput (a std::runtime_error)
// naming the file and what was wrong on any defect: not a regular file (a FIFO or a
// device is refused without being waited on), bad magic, version or flags, a header whose
// sizes do not match the file's or declare more than kMaxStatesVertices vertices (checked
// before anything is allocated), a truncated file or extra bytes, and in version 2 a record
// whose checksum does not match, named by its place in the file ("PATH: record 3 (frame
// 3): checksum mismatch (corrupt file)").
std::vector<StoredFrame> read_states(const std::filesystem::path& path,
                                     const StatesChecks& checks = {});
// As read_states, but hands each frame to `each` as it is read and checked, so a reader
// holds one frame at a time; a defect throws as soon as it is reached (frames before it
// were handed over, so a caller keeps nothing of them until it returns).
void for_each_state(const std::filesystem::path& path,
                    const std::function<void(const StoredFrame&)>& each,
                    const StatesChecks& checks = {});

// The most vertices a states file may declare: the scene loader's largest grid.
inline constexpr std::uint32_t kMaxStatesVertices = std::uint32_t{1} << 24;

// Wavefront OBJ of the mesh in the given positions (vertices then triangles).
std::string mesh_obj(const Model& model, std::span<const Vec3> positions);

// Shortest decimal text that reads back to exactly `value` (std::to_chars).
std::string format_double(double value);
// A CSV cell: format_double, or empty where the value is not finite (no figure).
std::string csv_number(double value);

}  // namespace clothcmp
