#include "core/baseline_states.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "core/text.h"

namespace clothcmp {
namespace {

constexpr char kMagic[8] = {'C', 'L', 'O', 'T', 'H', 'C', 'S', '1'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 8 + 4 + 3 * 8;
constexpr std::uint64_t kFrameHeaderBytes = 8 + 6 * 8;  // frame number, box
constexpr double kLevels = 65535.0;                     // the largest quantum
// Deflate emits at most 258 bytes per 2 bits (a 1-bit length code and a 1-bit distance
// code), so no stream inflates to more than 1032 times its size.
constexpr std::uint64_t kMaxDeflateRatio = 1032;
constexpr std::size_t kZlibChunk = std::size_t{1} << 30;  // fits zlib's uInt counters

struct Box {
  std::array<double, 3> lo{0.0, 0.0, 0.0}, hi{0.0, 0.0, 0.0};
};

Box box_of(const std::vector<Vec3>& positions) {
  Box box;
  if (positions.empty()) return box;
  for (int a = 0; a < 3; ++a) box.lo[a] = box.hi[a] = positions[0][a];
  for (const Vec3& p : positions) {
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = std::min(box.lo[a], p[a]);
      box.hi[a] = std::max(box.hi[a], p[a]);
    }
  }
  return box;
}

double half_step(const Box& box) {
  double widest = 0.0;
  for (int a = 0; a < 3; ++a) widest = std::max(widest, box.hi[a] - box.lo[a]);
  return 0.5 * widest / kLevels;
}

// ---- little-endian bytes, written and read one by one (no struct layout involved) ----

void put_u16(std::string& out, std::uint16_t v) {
  out.push_back(static_cast<char>(v & 0xff));
  out.push_back(static_cast<char>(v >> 8));
}
void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_f64(std::string& out, double v) { put_u64(out, std::bit_cast<std::uint64_t>(v)); }

std::uint64_t get_le(std::string_view bytes, std::size_t at, int count) {
  std::uint64_t v = 0;
  for (int i = 0; i < count; ++i) {
    v |= std::uint64_t{static_cast<unsigned char>(bytes[at + i])} << (8 * i);
  }
  return v;
}
double get_f64(std::string_view bytes, std::size_t at) {
  return std::bit_cast<double>(get_le(bytes, at, 8));
}

// ---- zlib ----

std::string deflate_bytes(const std::string& payload) {
  uLongf size = compressBound(static_cast<uLong>(payload.size()));
  std::string out(size, '\0');
  const int status = compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                               reinterpret_cast<const Bytef*>(payload.data()),
                               static_cast<uLong>(payload.size()), 9);
  if (status != Z_OK) throw std::runtime_error(format_text("compress2 failed (%d)", status));
  out.resize(size);
  return out;
}

struct Inflater {
  z_stream stream{};
  Inflater() {
    if (inflateInit(&stream) != Z_OK) throw std::runtime_error("inflateInit failed");
  }
  ~Inflater() { inflateEnd(&stream); }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;
};

// Inflates `compressed` into exactly `size` bytes; anything else is bad input.
std::string inflate_exactly(std::string_view compressed, std::size_t size,
                            const std::string& source) {
  std::string out(size, '\0');
  Inflater inflater;
  z_stream& z = inflater.stream;
  const char* in = compressed.data();
  std::size_t in_left = compressed.size();
  char* next_out = out.data();
  std::size_t out_left = size;
  unsigned char probe = 0;  // one byte past the declared size, to catch a longer stream
  bool probing = false;
  for (;;) {
    if (z.avail_in == 0 && in_left > 0) {
      const std::size_t chunk = std::min(in_left, kZlibChunk);
      z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in));
      z.avail_in = static_cast<uInt>(chunk);
      in += chunk;
      in_left -= chunk;
    }
    if (z.avail_out == 0) {
      if (out_left > 0) {
        const std::size_t chunk = std::min(out_left, kZlibChunk);
        z.next_out = reinterpret_cast<Bytef*>(next_out);
        z.avail_out = static_cast<uInt>(chunk);
        next_out += chunk;
        out_left -= chunk;
      } else if (!probing) {
        probing = true;
        z.next_out = &probe;
        z.avail_out = 1;
      }
    }
    const int status = inflate(&z, Z_NO_FLUSH);
    if (probing && z.avail_out == 0) {
      throw BadInput(source + ": the compressed states hold more than the " + std::to_string(size) +
                     " bytes their header declares");
    }
    if (status == Z_STREAM_END) break;
    if (status == Z_BUF_ERROR) {
      throw BadInput(source + ": truncated: the compressed states end early");
    }
    if (status != Z_OK) {
      throw BadInput(source + ": corrupt compressed states (zlib: " +
                     (z.msg != nullptr ? std::string(z.msg) : std::to_string(status)) + ")");
    }
  }
  const std::size_t produced = size - out_left - (probing ? 0 : z.avail_out);
  if (produced != size) {
    throw BadInput(source + ": the compressed states hold " + std::to_string(produced) +
                   " bytes, their header declares " + std::to_string(size));
  }
  if (z.avail_in > 0 || in_left > 0) {
    throw BadInput(source + ": " + std::to_string(z.avail_in + in_left) +
                   " bytes after the end of the compressed states");
  }
  return out;
}

}  // namespace

std::string encode_compact_states(const std::vector<CompactFrame>& frames) {
  const std::size_t n = frames.empty() ? 0 : frames[0].positions.size();
  std::string payload;
  payload.reserve(frames.size() * (kFrameHeaderBytes + 6 * n));
  std::vector<std::uint16_t> quanta(n);
  for (const CompactFrame& frame : frames) {
    if (frame.positions.size() != n) {
      throw std::invalid_argument(
          format_text("encode_compact_states: frame %lld has %zu vertices, the first frame %zu",
                      static_cast<long long>(frame.frame), frame.positions.size(), n));
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!frame.positions[i].allFinite()) {
        throw std::invalid_argument(
            format_text("encode_compact_states: frame %lld, vertex %zu is not finite",
                        static_cast<long long>(frame.frame), i));
      }
    }
    const Box box = box_of(frame.positions);
    put_u64(payload, static_cast<std::uint64_t>(frame.frame));
    for (double v : box.lo) put_f64(payload, v);
    for (double v : box.hi) put_f64(payload, v);
    for (int a = 0; a < 3; ++a) {
      const double extent = box.hi[a] - box.lo[a];
      if (!std::isfinite(extent)) {
        throw std::invalid_argument(format_text(
            "encode_compact_states: frame %lld spans more than a double holds along axis %d",
            static_cast<long long>(frame.frame), a));
      }
      for (std::size_t i = 0; i < n; ++i) {
        // A degenerate axis quantises to 0 and decodes to lo exactly.
        const double u =
            extent > 0.0 ? (frame.positions[i][a] - box.lo[a]) / extent * kLevels : 0.0;
        quanta[i] = static_cast<std::uint16_t>(std::lround(std::clamp(u, 0.0, kLevels)));
      }
      // Neighbouring vertices of a smooth sheet are close: small differences deflate well.
      std::uint16_t previous = 0;
      for (std::uint16_t q : quanta) {
        put_u16(payload, static_cast<std::uint16_t>(q - previous));
        previous = q;
      }
    }
  }

  std::string out(kMagic, sizeof kMagic);
  put_u32(out, kVersion);
  put_u64(out, n);
  put_u64(out, frames.size());
  put_u64(out, payload.size());
  out += deflate_bytes(payload);
  return out;
}

std::vector<CompactFrame> decode_compact_states(std::string_view bytes,
                                                std::size_t expected_vertices,
                                                const std::string& source, std::size_t max_bytes) {
  if (bytes.size() < kHeaderBytes) {
    throw BadInput(source + ": truncated: " + std::to_string(bytes.size()) +
                   " bytes, expected a header of " + std::to_string(kHeaderBytes));
  }
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    throw BadInput(source + ": expected compact cloth states (starting \"CLOTHCS1\")");
  }
  const auto version = static_cast<std::uint32_t>(get_le(bytes, 8, 4));
  if (version != kVersion) {
    throw BadInput(source + ": compact cloth states of version " + std::to_string(version) +
                   ", expected " + std::to_string(kVersion));
  }
  const std::uint64_t n = get_le(bytes, 12, 8);
  const std::uint64_t frame_count = get_le(bytes, 20, 8);
  const std::uint64_t payload_bytes = get_le(bytes, 28, 8);
  if (frame_count > 0 && n != expected_vertices) {
    throw BadInput(source + ": states of " + std::to_string(n) + " vertices, expected " +
                   std::to_string(expected_vertices));
  }
  // frame_count * (56 + 6 n), each step checked against overflow.
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  if (n > (kMax - kFrameHeaderBytes) / 6) {
    throw BadInput(source + ": a header declaring " + std::to_string(n) + " vertices");
  }
  const std::uint64_t frame_bytes = kFrameHeaderBytes + 6 * n;
  if (frame_count > kMax / frame_bytes || frame_count * frame_bytes != payload_bytes) {
    throw BadInput(source + ": the header declares " + std::to_string(payload_bytes) +
                   " bytes for " + std::to_string(frame_count) + " frames of " + std::to_string(n) +
                   " vertices");
  }
  if (payload_bytes > max_bytes) {
    throw BadInput(source + ": the header declares " + std::to_string(payload_bytes) +
                   " bytes of states, more than the limit of " + std::to_string(max_bytes));
  }
  const std::string_view compressed = bytes.substr(kHeaderBytes);
  if (payload_bytes / kMaxDeflateRatio > compressed.size()) {
    throw BadInput(source + ": the header declares " + std::to_string(payload_bytes) +
                   " bytes of states, more than " + std::to_string(compressed.size()) +
                   " compressed bytes can hold");
  }

  const std::string payload =
      inflate_exactly(compressed, static_cast<std::size_t>(payload_bytes), source);
  std::vector<CompactFrame> frames(static_cast<std::size_t>(frame_count));
  std::size_t at = 0;
  for (CompactFrame& frame : frames) {
    frame.frame = static_cast<std::int64_t>(get_le(payload, at, 8));
    Box box;
    for (int a = 0; a < 3; ++a) box.lo[a] = get_f64(payload, at + 8 + 8 * a);
    for (int a = 0; a < 3; ++a) box.hi[a] = get_f64(payload, at + 32 + 8 * a);
    at += kFrameHeaderBytes;
    for (int a = 0; a < 3; ++a) {
      if (!(std::isfinite(box.lo[a]) && std::isfinite(box.hi[a]) && box.lo[a] <= box.hi[a] &&
            std::isfinite(box.hi[a] - box.lo[a]))) {
        throw BadInput(source + format_text(": frame %lld has the box [%g, %g] along axis %d",
                                            static_cast<long long>(frame.frame), box.lo[a],
                                            box.hi[a], a));
      }
    }
    frame.positions.resize(static_cast<std::size_t>(n));
    for (int a = 0; a < 3; ++a) {
      const double extent = box.hi[a] - box.lo[a];
      std::uint16_t q = 0;
      for (Vec3& p : frame.positions) {
        q = static_cast<std::uint16_t>(q + get_le(payload, at, 2));
        at += 2;
        // The ends decode exactly, and nothing decodes outside the box.
        const double x = q == 0       ? box.lo[a]
                         : q == 65535 ? box.hi[a]
                                      : box.lo[a] + extent * (static_cast<double>(q) / kLevels);
        p[a] = std::clamp(x, box.lo[a], box.hi[a]);
      }
    }
  }
  return frames;
}

double compact_states_resolution(const CompactFrame& frame) {
  return half_step(box_of(frame.positions));
}

}  // namespace clothcmp
