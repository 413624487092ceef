#include "core/run_files.h"

#include <dirent.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cassert>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstring>
#include <functional>
#include <mutex>
#include <new>
#include <stdexcept>
#include <system_error>

#include "core/bounded_file.h"
#include "core/json_input.h"
#include "core/text.h"

namespace clothcmp {

static_assert(std::endian::native == std::endian::little,
              "states.bin is written in the host's byte order, assumed little-endian");

namespace {

constexpr char kMagic[8] = {'C', 'L', 'T', 'H', 'S', 'T', 'A', 'T'};
constexpr std::uint32_t kVersion = 2;          // written; 1 (no checksums) is read too
constexpr std::uint32_t kVelocitiesFlag = 1u;  // the only flag
constexpr std::uint64_t kFrameCountOffset = 16;
constexpr std::size_t kBufferBytes = std::size_t{1} << 16;

// zlib's CRC-32 of `size` bytes at `data` continuing `crc` (0 to start).
std::uint32_t crc_of(std::uint32_t crc, const void* data, std::size_t size) {
  if (size == 0) return crc;  // crc32_z with no buffer returns the initial value instead
  return static_cast<std::uint32_t>(crc32_z(crc, static_cast<const Bytef*>(data), size));
}

// A file size limit (RLIMIT_FSIZE) raises SIGXFSZ, whose default kills the process; ignored,
// the write fails with EFBIG and is reported. A handler someone installed is left alone.
void ignore_file_size_signal() {
  struct sigaction current {};
  if (sigaction(SIGXFSZ, nullptr, &current) != 0) return;
  if ((current.sa_flags & SA_SIGINFO) == 0 && current.sa_handler == SIG_DFL) {
    std::signal(SIGXFSZ, SIG_IGN);
  }
}

std::string reason(int error) { return std::error_code(error, std::generic_category()).message(); }

// The registry of temporaries that install_temporary_cleanup()'s handler removes. A slot
// goes free -> writing (its registrant fills it in) -> ready -> free again on release,
// or ready -> claimed by the handler, which then ends the process. Slots come in chunks,
// the first static and the others allocated when all are taken, linked and never freed,
// so the handler walks them without a lock.
enum SlotState : int { kFree, kWriting, kReady, kClaimed };
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler reads slot states");

}  // namespace

struct TemporarySlot {
  std::atomic<int> state{kFree};
  RemoveOnSignal::Kind kind = RemoveOnSignal::Kind::file;
  char path[PATH_MAX] = {};  // absolute, NUL-terminated
};

namespace {

struct SlotChunk {
  TemporarySlot slots[256];
  std::atomic<SlotChunk*> next{nullptr};
};
static_assert(std::atomic<SlotChunk*>::is_always_lock_free);

constinit SlotChunk first_chunk;  // the registry is process-wide by nature
constinit std::atomic<bool> cleaning{false};
constinit std::atomic<int> deferring{0};  // DeferredSignals alive, in any thread
constexpr int kCleanupSignals[] = {SIGINT, SIGTERM, SIGHUP};
constexpr int kMaxTreeDepth = 8;

// A free slot, taken (state kWriting); null when memory for another chunk runs out.
TemporarySlot* take_slot() {
  for (SlotChunk* chunk = &first_chunk;;) {
    for (TemporarySlot& slot : chunk->slots) {
      int expected = kFree;
      if (slot.state.compare_exchange_strong(expected, kWriting, std::memory_order_acquire)) {
        return &slot;
      }
    }
    SlotChunk* next = chunk->next.load(std::memory_order_acquire);
    if (next == nullptr) {
      static std::mutex growing;  // held by registrants only, never by the handler
      const std::lock_guard<std::mutex> lock(growing);
      next = chunk->next.load(std::memory_order_acquire);
      if (next == nullptr) {
        next = new (std::nothrow) SlotChunk;
        if (next == nullptr) return nullptr;
        chunk->next.store(next, std::memory_order_release);
      }
    }
    chunk = next;
  }
}

// Removes the directory `name` (relative to the directory `parent`, or AT_FDCWD) and
// everything in it, down to `depth` levels below, with system calls only; true when it
// is gone.
bool remove_tree_at(int parent, const char* name, int depth) {
  const int fd = ::openat(parent, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return errno == ENOENT;
  // Entries removed while the directory is read may hide others from that reading, so it
  // is read again until a reading removes nothing (a few times at most: another thread
  // may still be writing there).
  for (int reading = 0; depth > 0 && reading < 4; ++reading) {
    bool removed = false;
    ::lseek(fd, 0, SEEK_SET);
    alignas(dirent64) char buffer[2048];
    ssize_t size = 0;
    while ((size = ::getdents64(fd, buffer, sizeof buffer)) > 0) {
      for (ssize_t at = 0; at < size;) {
        const dirent64* entry = reinterpret_cast<const dirent64*>(buffer + at);
        at += entry->d_reclen;
        const char* entry_name = entry->d_name;
        if (std::strcmp(entry_name, ".") == 0 || std::strcmp(entry_name, "..") == 0) continue;
        if (::unlinkat(fd, entry_name, 0) == 0 ||
            (errno == EISDIR && remove_tree_at(fd, entry_name, depth - 1))) {
          removed = true;
        }
      }
    }
    if (!removed) break;
  }
  ::close(fd);
  return ::unlinkat(parent, name, AT_REMOVEDIR) == 0 || errno == ENOENT;
}

// SIGINT, SIGTERM and SIGHUP: removes every recorded temporary, then ends the process by
// the same signal at its default action. Async-signal-safe: lock-free atomics, strcmp and
// system calls only.
extern "C" void remove_temporaries(int signal_number) {
  // A commit under way on another thread (which blocks these signals) finishes first.
  while (deferring.load(std::memory_order_acquire) > 0) {
    const struct timespec millisecond = {0, 1000000};
    ::nanosleep(&millisecond, nullptr);
  }
  if (!cleaning.exchange(true)) {
    for (SlotChunk* chunk = &first_chunk; chunk != nullptr;
         chunk = chunk->next.load(std::memory_order_acquire)) {
      for (TemporarySlot& slot : chunk->slots) {
        int expected = kReady;
        if (!slot.state.compare_exchange_strong(expected, kClaimed, std::memory_order_acquire)) {
          continue;
        }
        if (slot.kind == RemoveOnSignal::Kind::file) {
          ::unlink(slot.path);
        } else {
          remove_tree_at(AT_FDCWD, slot.path, kMaxTreeDepth);
        }
      }
    }
  } else {
    // Another thread is cleaning up and ends the process when done.
    for (;;) ::pause();
  }
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  sigemptyset(&default_action.sa_mask);
  ::sigaction(signal_number, &default_action, nullptr);
  sigset_t unblock;
  sigemptyset(&unblock);
  sigaddset(&unblock, signal_number);
  ::pthread_sigmask(SIG_UNBLOCK, &unblock, nullptr);
  ::raise(signal_number);  // killed here, at the default action
  ::_exit(128 + signal_number);
}

}  // namespace

void install_temporary_cleanup() {
  struct sigaction action {};
  action.sa_handler = remove_temporaries;
  sigemptyset(&action.sa_mask);  // the others wait while one cleans up
  for (const int s : kCleanupSignals) sigaddset(&action.sa_mask, s);
  for (const int s : kCleanupSignals) {
    struct sigaction current {};
    if (::sigaction(s, nullptr, &current) != 0) continue;
    if ((current.sa_flags & SA_SIGINFO) == 0 && current.sa_handler == SIG_DFL) {
      ::sigaction(s, &action, nullptr);
    }
  }
}

DeferredSignals::DeferredSignals() {
  sigset_t held;
  sigemptyset(&held);
  for (const int s : kCleanupSignals) sigaddset(&held, s);
  ::pthread_sigmask(SIG_BLOCK, &held, &previous_);
  deferring.fetch_add(1, std::memory_order_acq_rel);
}

DeferredSignals::~DeferredSignals() {
  deferring.fetch_sub(1, std::memory_order_acq_rel);
  ::pthread_sigmask(SIG_SETMASK, &previous_, nullptr);  // a signal that waited is taken now
}

std::string file_kind_at(const std::filesystem::path& path) {
  struct stat info {};
  if (::lstat(path.c_str(), &info) != 0) return "nothing";
  if (S_ISREG(info.st_mode)) return "a regular file";
  if (S_ISLNK(info.st_mode)) return "a symbolic link";
  if (S_ISDIR(info.st_mode)) return "a directory";
  if (S_ISFIFO(info.st_mode)) return "a FIFO";
  if (S_ISCHR(info.st_mode) || S_ISBLK(info.st_mode)) return "a device";
  if (S_ISSOCK(info.st_mode)) return "a socket";
  return "a file of another kind";
}

RemoveOnSignal::RemoveOnSignal(const std::filesystem::path& path, Kind kind) {
  std::error_code error;
  const std::filesystem::path absolute = std::filesystem::absolute(path, error);
  const std::string& text = error ? path.native() : absolute.native();
  if (text.size() >= PATH_MAX) return;
  slot_ = take_slot();
  if (slot_ == nullptr) return;
  slot_->kind = kind;
  std::memcpy(slot_->path, text.c_str(), text.size() + 1);
  slot_->state.store(kReady, std::memory_order_release);
}

void RemoveOnSignal::release() {
  if (slot_ == nullptr) return;
  int expected = kReady;
  if (!slot_->state.compare_exchange_strong(expected, kFree, std::memory_order_release)) {
    // Claimed by the handler on another thread, which is about to end the process.
    for (;;) ::pause();
  }
  slot_ = nullptr;
}

AtomicFile::AtomicFile(std::filesystem::path path)
    : path_(std::move(path)),
      temporary_(path_.string() + ".tmp-" + std::to_string(::getpid())),
      on_signal_(temporary_, RemoveOnSignal::Kind::file) {
  ignore_file_size_signal();
  const std::string found = file_kind_at(path_);
  if (found != "nothing" && found != "a regular file") {
    throw BadInput(path_.string() + ": expected a regular file or nothing there, found " + found +
                   "; not replaced (clothcmp never writes through a link)");
  }
  // Created anew, never opened through a link; a file of this name is a dead process's
  // (the pid is ours) or planted, and is removed, not written.
  const int flags = O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC;
  fd_ = ::open(temporary_.c_str(), flags, 0666);
  if (fd_ < 0 && errno == EEXIST && ::unlink(temporary_.c_str()) == 0) {
    fd_ = ::open(temporary_.c_str(), flags, 0666);
  }
  if (fd_ < 0) {
    throw std::runtime_error(path_.string() + ": cannot create " + temporary_.string() + ": " +
                             reason(errno));
  }
  buffer_.reserve(kBufferBytes);
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_);
  if (published_) return;
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
}  // on_signal_ releases the temporary's entry after its removal

void AtomicFile::fail(int error) const {
  throw std::runtime_error(path_.string() + ": cannot write: " + reason(error));
}

void AtomicFile::write(const void* data, std::size_t size) {
  assert(fd_ >= 0 && "written after finish()");
  const char* bytes = static_cast<const char*>(data);
  buffer_.insert(buffer_.end(), bytes, bytes + size);
  if (buffer_.size() >= kBufferBytes) drain();
}

void AtomicFile::drain() {
  const char* next = buffer_.data();
  std::size_t left = buffer_.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, next, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(n < 0 ? errno : EIO);
    next += n;
    left -= static_cast<std::size_t>(n);
    written_ += static_cast<std::uint64_t>(n);
  }
  buffer_.clear();
}

void AtomicFile::overwrite(std::uint64_t offset, const void* data, std::size_t size) {
  assert(fd_ >= 0 && offset + size <= written_ + buffer_.size());
  drain();
  const char* next = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::pwrite(fd_, next, size, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(n < 0 ? errno : EIO);
    next += n;
    size -= static_cast<std::size_t>(n);
    offset += static_cast<std::uint64_t>(n);
  }
}

void AtomicFile::finish() {
  if (fd_ < 0) return;
  drain();
  const int fd = fd_;
  fd_ = -1;
  // On Linux the descriptor is released even when close() reports EINTR.
  if (::close(fd) != 0 && errno != EINTR) fail(errno);
}

void AtomicFile::publish() {
  finish();
  std::error_code error;
  std::filesystem::rename(temporary_, path_, error);
  if (error) {
    throw std::runtime_error(path_.string() + ": cannot rename " + temporary_.string() +
                             " into place: " + error.message());
  }
  on_signal_.release();
  published_ = true;
}

void write_file_atomically(const std::filesystem::path& path, std::string_view text) {
  AtomicFile file(path);
  file.write(text);
  file.publish();
}

StatesWriter::StatesWriter(const std::filesystem::path& path, int vertex_count,
                           bool with_velocities)
    : owned_(std::make_unique<AtomicFile>(path)),
      file_(*owned_),
      vertex_count_(vertex_count),
      with_velocities_(with_velocities) {
  write_header();
}

StatesWriter::StatesWriter(AtomicFile& file, int vertex_count, bool with_velocities)
    : file_(file), vertex_count_(vertex_count), with_velocities_(with_velocities) {
  write_header();
}

void StatesWriter::write_header() {
  const std::uint32_t fields[4] = {kVersion, static_cast<std::uint32_t>(vertex_count_),
                                   0,  // frame count, patched by finish()
                                   with_velocities_ ? kVelocitiesFlag : 0};
  file_.write(kMagic, sizeof kMagic);
  file_.write(fields, sizeof fields);
}

void StatesWriter::write_checksummed(const void* data, std::size_t size) {
  file_.write(data, size);
  records_crc_ = crc_of(records_crc_, data, size);
  checksummed_bytes_ += size;
}

void StatesWriter::append(std::int64_t frame, double time, std::span<const Vec3> positions,
                          std::span<const Vec3> velocities) {
  // Vec3 is three packed doubles, so a span of them is the 3n doubles the format wants.
  static_assert(sizeof(Vec3) == 3 * sizeof(double));
  std::uint32_t crc = 0;
  const auto put = [&](const void* data, std::size_t size) {
    write_checksummed(data, size);
    crc = crc_of(crc, data, size);
  };
  const std::size_t n = static_cast<std::size_t>(vertex_count_);
  put(&frame, sizeof frame);
  put(&time, sizeof time);
  put(positions.first(n).data(), n * sizeof(Vec3));
  if (with_velocities_) put(velocities.first(n).data(), n * sizeof(Vec3));
  file_.write(&crc, sizeof crc);
  ++frames_;
}

void StatesWriter::finish() {
  if (finished_) return;
  file_.overwrite(kFrameCountOffset, &frames_, sizeof frames_);
  file_.finish();
  finished_ = true;
}

void StatesWriter::commit() {
  assert(owned_ && "commit() is for a writer of its own file; a FileSet publishes the others");
  finish();
  owned_->publish();
}

StatesIdentity StatesWriter::identity() const {
  assert(finished_ && "the header's frame count is final only after finish()");
  const std::uint32_t fields[4] = {kVersion, static_cast<std::uint32_t>(vertex_count_), frames_,
                                   with_velocities_ ? kVelocitiesFlag : 0};
  std::uint32_t crc = crc_of(crc_of(0, kMagic, sizeof kMagic), fields, sizeof fields);
  // The header is patched last, so its CRC is joined to the records' rather than rolled.
  crc = static_cast<std::uint32_t>(
      crc32_combine(crc, records_crc_, static_cast<z_off_t>(checksummed_bytes_)));
  return {sizeof kMagic + sizeof fields + checksummed_bytes_ + std::uint64_t{frames_} * 4, crc};
}

namespace {

// A states file read front to back, keeping the CRC-32 of the bytes read as its
// StatesIdentity has it (the records' checksums left out).
class StatesInput {
 public:
  explicit StatesInput(const std::filesystem::path& path) : file_(path.string()) {}
  const std::string& name() const { return file_.name(); }
  std::uint64_t size() const { return file_.size(); }
  std::uint32_t crc() const { return crc_; }

  // Reads `size` bytes; false when the file ends first.
  bool get(void* data, std::size_t size) {
    const std::size_t count = file_.read(data, size);
    crc_ = crc_of(crc_, data, count);
    return count == size;
  }
  // A record's checksum, not part of the file's CRC.
  bool get_checksum(std::uint32_t& value) {
    return file_.read(&value, sizeof value) == sizeof value;
  }
  template <typename T>
  bool get(T& value) {
    return get(&value, sizeof value);
  }

 private:
  RegularFile file_;
  std::uint32_t crc_ = 0;
};

// The header of `in`, checked, and against the file's size: nothing is allocated before.
StatesHeader read_states_header(StatesInput& in) {
  const std::string& name = in.name();
  char magic[8];
  StatesHeader header;
  std::uint32_t flags = 0;
  if (!in.get(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0) {
    throw BadInput(one_line(name + ": not a clothcmp states file (bad magic)"));
  }
  if (!in.get(header.version) || header.version < 1 || header.version > kVersion) {
    throw BadInput(one_line(name + ": unsupported states version " +
                            std::to_string(header.version) + " (this build reads versions 1 to " +
                            std::to_string(kVersion) + ")"));
  }
  if (!in.get(header.vertices) || !in.get(header.frames) || !in.get(flags)) {
    throw BadInput(one_line(name + ": truncated header"));
  }
  if ((flags & ~kVelocitiesFlag) != 0) {
    throw BadInput(one_line(name + ": unknown flags " + std::to_string(flags) +
                            " in its header (expected 0 or 1)"));
  }
  header.velocities = (flags & kVelocitiesFlag) != 0;
  header.bytes = in.size();
  const std::uint32_t n = header.vertices, m = header.frames;
  if (n > kMaxStatesVertices) {
    throw BadInput(one_line(name + ": its header declares " + std::to_string(m) + " frames of " +
                            std::to_string(n) +
                            " vertices, more vertices than any scene has (at most " +
                            std::to_string(kMaxStatesVertices) + ")"));
  }
  const std::uint64_t record =
      16 + std::uint64_t{n} * 24 * (header.velocities ? 2 : 1) + (header.version >= 2 ? 4 : 0);
  const std::uint64_t expected = 24 + record * m;  // below 2^63: n < 2^25, m < 2^32
  if (header.bytes != expected) {
    const std::string declared = "its header declares " + std::to_string(m) + " frames of " +
                                 std::to_string(n) + " vertices" +
                                 (header.velocities ? " with velocities" : "") + ", " +
                                 std::to_string(expected) + " bytes";
    throw BadInput(one_line(name + (header.bytes < expected ? ": truncated: " : ": extra bytes: ") +
                            std::to_string(header.bytes) + " bytes, but " + declared));
  }
  return header;
}

}  // namespace

void for_each_state(const std::filesystem::path& path,
                    const std::function<void(const StoredFrame&)>& each,
                    const StatesChecks& checks) {
  StatesInput in(path);
  const std::string& name = in.name();
  const StatesHeader header = read_states_header(in);
  if (checks.header) checks.header(header);
  const bool checksums = header.version >= 2;
  const std::size_t n = header.vertices;
  // One frame at a time, into the same buffers: memory does not grow with the frames.
  StoredFrame frame;
  for (std::uint32_t k = 0; k < header.frames; ++k) {
    frame.positions.resize(n);
    if (header.velocities) frame.velocities.resize(n);
    std::uint32_t stored = 0;
    const bool read = in.get(frame.frame) && in.get(frame.time) &&
                      in.get(frame.positions.data(), n * sizeof(Vec3)) &&
                      in.get(frame.velocities.data(), frame.velocities.size() * sizeof(Vec3)) &&
                      (!checksums || in.get_checksum(stored));
    if (!read) throw BadInput(one_line(name + ": truncated"));  // it shrank while being read
    if (checksums) {
      std::uint32_t crc = 0;
      crc = crc_of(crc, &frame.frame, sizeof frame.frame);
      crc = crc_of(crc, &frame.time, sizeof frame.time);
      crc = crc_of(crc, frame.positions.data(), frame.positions.size() * sizeof(Vec3));
      crc = crc_of(crc, frame.velocities.data(), frame.velocities.size() * sizeof(Vec3));
      if (crc != stored) {
        throw BadInput(one_line(name + ": record " + std::to_string(k) + " (frame " +
                                std::to_string(frame.frame) +
                                "): checksum mismatch (corrupt file)"));
      }
    }
    each(frame);
  }
  char more = 0;
  if (in.get(&more, 1)) throw BadInput(one_line(name + ": extra bytes: it grew while being read"));
  if (checks.identity) checks.identity({header.bytes, in.crc()});
}

std::vector<StoredFrame> read_states(const std::filesystem::path& path,
                                     const StatesChecks& checks) {
  std::vector<StoredFrame> frames;
  for_each_state(
      path, [&frames](const StoredFrame& frame) { frames.push_back(frame); }, checks);
  return frames;
}

std::string csv_number(double value) { return std::isfinite(value) ? format_double(value) : ""; }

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
