#pragma once
// Whether a run has gone wrong, checked the same way for every solver while it runs
// (docs/stability.md). A NaN is not the only blow-up: a run can reach 1e15 J and 1 km away
// with every number finite, so energy growth, strain, distance from the scene and
// penetration are rules too. Tunnelling (the cloth surface passing through a collider)
// is a verdict of its own and does not stop the run unless the scene asks.
#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <vector>

#include "core/energy.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "core/solver.h"
#include "core/vec.h"

namespace clothcmp {

// The bounds a run is held to, in SI units, from the scene's stability section and the
// model (what "the scene size" and "the initial energy" are).
struct StabilityBounds {
  double scene_size = 0.0;     // m, diagonal of the box of the cloth and the spheres
  Vec3 box_lo = Vec3::Zero();  // m, that box
  Vec3 box_hi = Vec3::Zero();
  double energy_scale = 0.0;      // J, KE(0) + elastic(0) + M |g| scene_size
  double energy_tolerance = 0.0;  // J, energy_growth * energy_scale
  double max_strain = 0.0;
  double overstretch_strain = 0.0;
  double max_penetration = 0.0;  // m
  double escape_margin = 0.0;    // m, escape_margin * scene_size
  double initial_speed = 0.0;    // m/s, fastest vertex at t = 0
  double gravity = 0.0;          // m/s^2, |g|
  bool stop_on_tunnelling = false;
};
StabilityBounds stability_bounds(const Model& model, const StabilityDef& def,
                                 const Energies& initial);

// Farthest a vertex may be from the scene's box at time t: the margin plus the distance
// a ballistic vertex covers, |v0| t + |g| t^2 / 2 (no force in a dissipative scene can
// carry it farther).
double escape_distance(const StabilityBounds& bounds, double time);

// One time the cloth surface went through a collider.
struct TunnelEvent {
  double time = 0.0;      // s, of the check that saw it
  std::int64_t step = 0;  // steps taken at that check
  std::string collider;   // "sphere 0", "plane 1"
  int triangle = -1;      // sphere events: the triangle
  int vertex = -1;        // plane events: the vertex; sphere events: the triangle's first
  std::string how;        // one line
};

struct TunnellingSummary {
  std::int64_t events = 0;         // checks at which some triangle or vertex went through
  std::vector<TunnelEvent> first;  // the first event of each collider that had one
};

// The last `capacity` checked states, kept for the lead-up of a failure; frame holds the
// step number.
class StateRing {
 public:
  explicit StateRing(int capacity) : capacity_(capacity) {}
  void push(std::int64_t step, double time, std::span<const Vec3> positions,
            std::span<const Vec3> velocities);
  const std::deque<StoredFrame>& states() const { return states_; }

 private:
  std::size_t capacity_;
  std::deque<StoredFrame> states_;
};

// Checks states of one run in order. start() takes the initial state (the energy and
// the bounds are measured on it); each check() a later one, returning the first rule it
// breaks (failed = false when none), in the order non_finite, energy, strain, escape,
// penetration, tunnelling (only with stop_on_tunnelling); the reason names the others.
class StabilityMonitor {
 public:
  StabilityMonitor(const Model& model, const StabilityDef& def);

  void start(std::span<const Vec3> positions, std::span<const Vec3> velocities);
  // `energies` of this state when the caller has them (an output frame), else null.
  Failure check(double time, std::int64_t step, std::span<const Vec3> positions,
                std::span<const Vec3> velocities, const Energies* energies = nullptr);

  const StabilityBounds& bounds() const { return bounds_; }
  const TunnellingSummary& tunnelling() const { return tunnelling_; }
  double peak_strain() const { return peak_strain_; }  // over every check
  double peak_strain_time() const { return peak_strain_time_; }
  double peak_penetration() const { return peak_penetration_; }

 private:
  struct TriangleSide {     // a triangle against one sphere's centre, at the last check
    double distance = 0.0;  // signed, along the triangle's normal
    Vec3 normal = Vec3::Zero();
    bool over = false;  // the centre projects into the triangle
  };
  // The rules after non_finite, in check()'s order; each adds what it finds broken.
  void check_energy(double time, std::int64_t step, std::span<const Vec3> velocities,
                    const Energies& energies, std::vector<Failure>& broken) const;
  void check_strain(double time, std::int64_t step, std::span<const Vec3> positions,
                    std::vector<Failure>& broken);
  void check_escape(double time, std::int64_t step, std::span<const Vec3> positions,
                    std::vector<Failure>& broken) const;
  void check_penetration(double time, std::int64_t step, std::span<const Vec3> positions,
                         std::vector<Failure>& broken);
  void check_tunnelling(double time, std::int64_t step, std::span<const Vec3> positions);
  // Counts an event and keeps it when it is its collider's first.
  void note_tunnelling(TunnelEvent event, double time, std::int64_t step, std::string collider);

  const Model& model_;
  StabilityDef def_;
  StabilityBounds bounds_;  // set by start()
  double initial_energy_ = 0.0;
  std::vector<std::vector<TriangleSide>> sides_;     // [sphere][triangle]
  std::vector<std::vector<double>> plane_distance_;  // [plane][vertex], last check
  std::vector<std::vector<std::uint8_t>> beyond_;    // [plane][vertex]: went through
  TunnellingSummary tunnelling_;
  double peak_strain_ = 0.0;
  double peak_strain_time_ = 0.0;
  double peak_penetration_ = 0.0;
};

}  // namespace clothcmp
