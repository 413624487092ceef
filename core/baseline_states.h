#pragma once
// Compact cloth states for a regression baseline kept in git: a few states per run, only
// so that a failure can draw the baseline beside the current run (the figures are stored
// elsewhere at full precision). Each coordinate is quantised to 16 bits within its frame's
// bounding box, delta-coded along the vertex index and deflated (zlib level 9).
//
// Bytes, little-endian:
//   "CLOTHCS1", u32 version (1), u64 vertex count n, u64 frame count,
//   u64 payload size (frames * (56 + 6 n)), then one zlib stream of the payload, which
//   is per frame: i64 frame, 6 f64 (box lo x y z, hi x y z, m), then the x, then the y,
//   then the z quanta of the n vertices as u16 differences from the previous vertex's
//   (the first from 0), wrapping mod 2^16.
// With no frames the vertex count is 0.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/vec.h"

namespace clothcmp {

struct CompactFrame {
  std::int64_t frame = 0;
  std::vector<Vec3> positions;  // m, one per vertex
};

// The encoded bytes; the same frames always give the same bytes (for one zlib version).
// Throws std::invalid_argument for a non-finite coordinate, a box wider than a double
// holds, or frames of different vertex counts.
std::string encode_compact_states(const std::vector<CompactFrame>& frames);

// Decodes what encode_compact_states wrote. The bytes are untrusted (read back from a
// file): throws BadInput("<source>: ...") for a wrong magic or version, a truncated or
// oversized payload, trailing bytes, a vertex count other than expected_vertices (any is
// accepted with no frames), a box that is not finite and ordered, a zlib error, or a
// declared payload larger than max_bytes or than deflate can reach from the bytes given.
// Every size is checked, overflow-safe, before anything is allocated for it.
std::vector<CompactFrame> decode_compact_states(std::string_view bytes,
                                                std::size_t expected_vertices,
                                                const std::string& source,
                                                std::size_t max_bytes = 256u << 20);

// The largest error of a decoded coordinate, m: half a quantisation step of the frame's
// box along its widest axis (0 for a frame without vertices). The decoded frame has the
// same box, so this is the same before and after a round trip.
double compact_states_resolution(const CompactFrame& frame);

}  // namespace clothcmp
