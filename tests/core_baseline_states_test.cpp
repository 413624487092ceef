// Compact stored cloth states: the round trip within the stated resolution, the size of a
// draped sheet, and untrusted bytes (truncated, tampered, oversized) refused as bad input.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/baseline_states.h"
#include "core/text.h"

namespace clothcmp {
namespace {

constexpr std::size_t kSide = 50;
constexpr std::size_t kHeader = 36;  // magic, version, three u64

// A 1 m square sheet of kSide x kSide vertices draped over a bump, rippled: smooth, as a
// cloth state is. `phase` moves the ripples so that frames differ.
CompactFrame draped_sheet(std::int64_t frame, double phase) {
  CompactFrame f;
  f.frame = frame;
  for (std::size_t j = 0; j < kSide; ++j) {
    for (std::size_t i = 0; i < kSide; ++i) {
      const double x = static_cast<double>(i) / (kSide - 1) - 0.5;
      const double z = static_cast<double>(j) / (kSide - 1) - 0.5;
      const double r2 = x * x + z * z;
      const double y = 0.5 + 0.3 * std::exp(-r2 / 0.05) - 0.4 * r2 +
                       0.01 * std::sin(9.0 * x + phase) * std::cos(7.0 * z);
      // Drawn in towards the bump a little, as a drape is.
      f.positions.emplace_back(x * (1.0 - 0.1 * r2), y, z * (1.0 - 0.1 * r2));
    }
  }
  return f;
}

std::vector<CompactFrame> draped_frames() {
  return {draped_sheet(0, 0.0), draped_sheet(45, 0.7), draped_sheet(90, 1.9)};
}

void put_u64(std::string& out, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out[at + i] = static_cast<char>((v >> (8 * i)) & 0xff);
}

std::string deflate(const std::string& payload) {
  uLongf size = compressBound(payload.size());
  std::string out(size, '\0');
  EXPECT_EQ(compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                      reinterpret_cast<const Bytef*>(payload.data()), payload.size(), 9),
            Z_OK);
  out.resize(size);
  return out;
}

// Header + the given payload, deflated, with the counts stated independently.
std::string hand_made(std::uint64_t vertices, std::uint64_t frames, std::uint64_t declared,
                      const std::string& payload) {
  std::string out("CLOTHCS1\x01\x00\x00\x00", 12);
  out.resize(kHeader);
  put_u64(out, 12, vertices);
  put_u64(out, 20, frames);
  put_u64(out, 28, declared);
  return out + deflate(payload);
}

void expect_bad_input(std::string_view bytes, std::size_t vertices, const std::string& what) {
  try {
    decode_compact_states(bytes, vertices, "states.bin");
    ADD_FAILURE() << what << ": decoded";
  } catch (const BadInput& error) {
    EXPECT_EQ(std::string(error.what()).rfind("states.bin: ", 0), 0u) << error.what();
  } catch (const std::exception& error) {
    ADD_FAILURE() << what << ": not BadInput but " << error.what();
  }
}

TEST(BaselineStates, RoundTripIsWithinTheResolution) {
  const std::vector<CompactFrame> frames = draped_frames();
  const std::string bytes = encode_compact_states(frames);
  const std::vector<CompactFrame> back = decode_compact_states(bytes, kSide * kSide, "s");
  ASSERT_EQ(back.size(), frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    EXPECT_EQ(back[f].frame, frames[f].frame);
    ASSERT_EQ(back[f].positions.size(), frames[f].positions.size());
    // Half a step of the widest axis, worked out here from the sheet itself.
    double widest = 0.0;
    for (int a = 0; a < 3; ++a) {
      double lo = INFINITY, hi = -INFINITY;
      for (const Vec3& p : frames[f].positions) {
        lo = std::min(lo, p[a]);
        hi = std::max(hi, p[a]);
      }
      widest = std::max(widest, hi - lo);
    }
    const double resolution = compact_states_resolution(frames[f]);
    EXPECT_DOUBLE_EQ(resolution, 0.5 * widest / 65535.0);
    EXPECT_EQ(compact_states_resolution(back[f]), resolution);
    double worst = 0.0;
    for (std::size_t i = 0; i < frames[f].positions.size(); ++i) {
      worst =
          std::max(worst, (back[f].positions[i] - frames[f].positions[i]).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst, resolution * (1.0 + 1e-9));
    EXPECT_GT(worst, 0.1 * resolution);  // it is quantised, not stored whole
  }
}

TEST(BaselineStates, DegenerateAxesAndBoxCornersRoundTripExactly) {
  CompactFrame flat = draped_sheet(3, 0.0);
  for (Vec3& p : flat.positions) p.y() = 0.731;  // a flat sheet: y is one value
  CompactFrame point;
  point.frame = -7;
  point.positions.assign(kSide * kSide, Vec3(0.1, -0.2, 1e-3));
  const std::vector<CompactFrame> back =
      decode_compact_states(encode_compact_states({flat, point}), kSide * kSide, "s");
  for (std::size_t i = 0; i < flat.positions.size(); ++i) {
    EXPECT_EQ(back[0].positions[i].y(), 0.731);
    EXPECT_EQ(back[1].positions[i], point.positions[i]);
  }
  EXPECT_EQ(back[1].frame, -7);
  EXPECT_EQ(compact_states_resolution(point), 0.0);
  // The vertices on the box's faces are stored exactly.
  for (int a = 0; a < 3; ++a) {
    std::size_t lo = 0, hi = 0;
    for (std::size_t i = 0; i < flat.positions.size(); ++i) {
      if (flat.positions[i][a] < flat.positions[lo][a]) lo = i;
      if (flat.positions[i][a] > flat.positions[hi][a]) hi = i;
    }
    EXPECT_EQ(back[0].positions[lo][a], flat.positions[lo][a]) << a;
    EXPECT_EQ(back[0].positions[hi][a], flat.positions[hi][a]) << a;
  }
}

TEST(BaselineStates, SameFramesGiveTheSameBytes) {
  const std::string a = encode_compact_states(draped_frames());
  const std::string b = encode_compact_states(draped_frames());
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.substr(0, 8), "CLOTHCS1");
  EXPECT_NE(a, encode_compact_states({draped_sheet(0, 0.1)}));
}

TEST(BaselineStates, DrapedSheetTakesLessThanHalfOfRaw16Bit) {
  const std::size_t raw = 3 * 2 * kSide * kSide;  // one frame as plain 16-bit quanta
  const std::size_t one = encode_compact_states({draped_sheet(0, 0.0)}).size();
  const std::size_t three = encode_compact_states(draped_frames()).size();
  std::printf(
      "50 x 50 sheet: raw 16-bit %zu bytes a frame; encoded %zu bytes (1 frame), "
      "%zu bytes (3 frames, %.0f a frame)\n",
      raw, one, three, three / 3.0);
  EXPECT_LT(one, raw / 2);
  EXPECT_LT(three, 3 * raw / 2);
}

TEST(BaselineStates, NoFramesRoundTrip) {
  const std::string bytes = encode_compact_states({});
  EXPECT_TRUE(decode_compact_states(bytes, 2500, "s").empty());
}

TEST(BaselineStates, HighlyCompressibleStatesAreNotMistakenForABomb) {
  CompactFrame still;
  still.positions.assign(200000, Vec3(1.0, 2.0, 3.0));  // every difference 0
  const std::string bytes = encode_compact_states({still, still});
  std::printf("2 x 200000 equal vertices: %zu bytes\n", bytes.size());
  EXPECT_EQ(decode_compact_states(bytes, 200000, "s").size(), 2u);
}

TEST(BaselineStates, BadFramesAreRefusedWhenEncoding) {
  CompactFrame nan = draped_sheet(0, 0.0);
  nan.positions[17].z() = std::nan("");
  EXPECT_THROW(encode_compact_states({nan}), std::invalid_argument);
  CompactFrame inf = draped_sheet(0, 0.0);
  inf.positions[0].x() = INFINITY;
  EXPECT_THROW(encode_compact_states({inf}), std::invalid_argument);
  CompactFrame fewer = draped_sheet(1, 0.0);
  fewer.positions.pop_back();
  EXPECT_THROW(encode_compact_states({draped_sheet(0, 0.0), fewer}), std::invalid_argument);
  CompactFrame wide = draped_sheet(0, 0.0);
  wide.positions[0].x() = -1e308;
  wide.positions[1].x() = 1e308;
  EXPECT_THROW(encode_compact_states({wide}), std::invalid_argument);
}

TEST(BaselineStates, EveryTruncationIsBadInput) {
  const std::string bytes = encode_compact_states(draped_frames());
  for (std::size_t size = 0; size < bytes.size(); ++size) {
    expect_bad_input(std::string_view(bytes).substr(0, size), kSide * kSide,
                     "truncated to " + std::to_string(size));
  }
}

TEST(BaselineStates, TrailingBytesAreBadInput) {
  expect_bad_input(encode_compact_states(draped_frames()) + "x", kSide * kSide, "trailing");
}

TEST(BaselineStates, WrongMagicOrVersionIsBadInput) {
  std::string bytes = encode_compact_states(draped_frames());
  std::string magic = bytes;
  magic[5] = 'X';
  expect_bad_input(magic, kSide * kSide, "magic");
  std::string version = bytes;
  version[8] = 2;
  expect_bad_input(version, kSide * kSide, "version");
}

TEST(BaselineStates, WrongVertexCountIsBadInput) {
  const std::string bytes = encode_compact_states(draped_frames());
  try {
    decode_compact_states(bytes, 2499, "states.bin");
    ADD_FAILURE() << "decoded";
  } catch (const BadInput& error) {
    EXPECT_NE(std::string(error.what()).find("2500 vertices, expected 2499"), std::string::npos)
        << error.what();
  }
}

TEST(BaselineStates, HugeDeclaredSizesAreBadInputNotBadAlloc) {
  const std::string bytes = encode_compact_states(draped_frames());
  const std::uint64_t huge = std::uint64_t{1} << 62;
  std::string vertices = bytes;
  put_u64(vertices, 12, huge);
  expect_bad_input(vertices, kSide * kSide, "2^62 vertices, other count expected");
  expect_bad_input(vertices, huge, "2^62 vertices, as expected");
  // 2^62 vertices with a payload size that overflows to a consistent-looking value.
  put_u64(vertices, 20, 4);
  put_u64(vertices, 28, 4 * (56 + 6 * huge));  // wraps mod 2^64
  expect_bad_input(vertices, huge, "2^62 vertices, wrapped payload size");

  std::string frames = bytes;
  put_u64(frames, 20, std::uint64_t{1} << 40);
  expect_bad_input(frames, kSide * kSide, "2^40 frames");
  put_u64(frames, 28, (std::uint64_t{1} << 40) * (56 + 6 * kSide * kSide));
  expect_bad_input(frames, kSide * kSide, "2^40 frames, payload consistent");
}

TEST(BaselineStates, LimitsOnTheDeclaredPayload) {
  const std::string bytes = encode_compact_states(draped_frames());
  const std::size_t payload = 3 * (56 + 6 * kSide * kSide);
  EXPECT_NO_THROW(decode_compact_states(bytes, kSide * kSide, "s", payload));
  EXPECT_THROW(decode_compact_states(bytes, kSide * kSide, "s", payload - 1), BadInput);

  // 1000 frames of a sheet declared in a stream of a few bytes: refused before inflating.
  std::string bomb = hand_made(kSide * kSide, 1000, 1000 * (56 + 6 * kSide * kSide), "");
  expect_bad_input(bomb, kSide * kSide, "declared far more than the stream holds");
}

TEST(BaselineStates, EveryFlippedByteOfTheStreamIsBadInput) {
  const std::string bytes = encode_compact_states(draped_frames());
  for (std::size_t at = kHeader; at < bytes.size(); ++at) {
    std::string flipped = bytes;
    flipped[at] = static_cast<char>(flipped[at] ^ 0xff);
    expect_bad_input(flipped, kSide * kSide, "flipped byte " + std::to_string(at));
  }
}

TEST(BaselineStates, StreamLongerOrShorterThanDeclaredIsBadInput) {
  const std::string frame(56 + 6 * 4, '\0');  // one frame of 4 vertices, all zero
  EXPECT_EQ(decode_compact_states(hand_made(4, 1, frame.size(), frame), 4, "s").size(), 1u);
  expect_bad_input(hand_made(4, 1, frame.size(), frame + "x"), 4, "longer");
  expect_bad_input(hand_made(4, 1, frame.size(), frame.substr(1)), 4, "shorter");
}

TEST(BaselineStates, ABoxThatIsNotFiniteAndOrderedIsBadInput) {
  std::string frame(56 + 6 * 4, '\0');
  const auto put_f64 = [&](std::size_t at, double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, 8);
    put_u64(frame, at, u);
  };
  put_f64(8, 1.0);  // lo x = 1 > hi x = 0
  expect_bad_input(hand_made(4, 1, frame.size(), frame), 4, "reversed box");
  put_f64(8, std::nan(""));
  expect_bad_input(hand_made(4, 1, frame.size(), frame), 4, "NaN box");
}

}  // namespace
}  // namespace clothcmp
