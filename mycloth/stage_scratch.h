#pragma once
// Scratch buffers of the force, deformation-cap and self-collision stages (State::scratch).
// Made on a state's first step and resized when the grid changes; they carry no result
// from one step to the next, so a state copy may share them within one thread.
#include <cstdint>
#include <memory>
#include <vector>

#include "mycloth/mycloth.h"

namespace mycloth {

// forces.cpp (with AVX-512): rings of three rows, each row cut into chunks of 8 points
// with one chunk of +0 padding at each end; positions as [axis][lane] per chunk, spring
// forces as [direction][axis][lane]. Lanes where a direction has no spring hold +0.
struct ForceScratch {
  int nw = -1;
  int chunks = 0;
  std::vector<double> position;     // m, [row % 3][chunk][axis][lane], 64-byte aligned inside
  std::vector<double> spring;       // N, [row % 3][chunk][direction][axis][lane]
  std::vector<std::uint8_t> lanes;  // [chunk][direction]: lanes with a spring
};

// constraints.cpp: positions as structure of arrays with `front` slots before vertex 0
// (partners before the grid read as 0); per vertex, the directions whose spring is to be
// checked, the directions in which it has a spring (CS184's grid), and how far the
// corrections so far have moved it (0 between passes).
struct CapScratch {
  int nw = -1;
  int nh = -1;
  int front = 0;
  std::vector<double> position;            // m, [axis][front + n + 8]
  std::vector<std::uint8_t> check;         // per vertex, in words of 64 (plus one spare byte)
  std::vector<std::uint8_t> springs;       // per vertex
  std::vector<double> moved;               // m, per vertex: bound on how far the pass moved it
  std::vector<std::int32_t> moved_points;  // where `moved` is not 0
};

// self_collision.cpp: boxes as groups of points, found through a hash table from box
// key to group; SpatialHashScratch::order holds each group's points together.
struct HashGroupScratch {
  std::vector<std::int32_t> group;        // per point: its box's group, numbered by first point
  std::vector<std::int32_t> rank;         // per point: its place among its group's points
  std::vector<std::int32_t> group_size;   // per group
  std::vector<std::int32_t> group_start;  // per group and one past: first slot in `order`
  std::vector<double> sorted;             // m, [axis][slot]: positions in slot order
  // Open addressing from box key to group; an entry is live when its stamp equals
  // `stamp`, so the table is never cleared between steps.
  std::vector<std::uint64_t> table_key;
  std::vector<std::int32_t> table_group;
  std::vector<std::uint32_t> table_stamp;
  std::uint32_t stamp = 0;
};

struct StageScratch {
  ForceScratch forces;
  CapScratch cap;
  HashGroupScratch hash;
};

inline StageScratch& stage_scratch(State& state) {
  if (!state.scratch) state.scratch = std::make_shared<StageScratch>();
  return *state.scratch;
}

}  // namespace mycloth
