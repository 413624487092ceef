#pragma once
// The interface every solver implements (mycloth's integrators, Bullet's two paths),
// so that running, comparing and sweeping treat them alike. A solver owns its mutable
// state; the Model it was built from is read-only and outlives it. Solvers share no
// global state, so many can run at once in one process.
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/model.h"
#include "core/vec.h"

namespace clothcmp {

// Why a run stopped early. A solver reports numeric trouble here instead of crashing.
struct Failure {
  bool failed = false;
  double time = 0.0;       // s, simulated time of the step that failed
  int vertex = -1;         // first offending vertex, or -1
  std::string reason;      // one line: what was seen, against which bound
  std::string rule;        // non_finite, energy, strain, escape, penetration, tunnelling
  std::int64_t step = -1;  // steps taken when it was seen (-1: not known)
  double value = 0.0;      // the figure the rule measured
  double bound = 0.0;      // the bound it exceeded

  // What a solver reports from inside a step (simulate() fills the step).
  static Failure at(double time, int vertex, std::string reason, std::string rule) {
    Failure f;
    f.failed = true;
    f.time = time;
    f.vertex = vertex;
    f.reason = std::move(reason);
    f.rule = std::move(rule);
    return f;
  }
};

class Solver {
 public:
  virtual ~Solver() = default;

  // Stable name used on the command line and in outputs, e.g. "mycloth".
  virtual std::string name() const = 0;
  // Settings that define the run (integrator, dt, iterations...), for summaries.
  virtual nlohmann::json settings() const = 0;
  // The solver's own time step in seconds; it must divide the scene's frame interval.
  virtual double dt() const = 0;
  // Advances the state by one step of dt().
  virtual void step() = 0;
  // Simulated time in seconds.
  virtual double time() const = 0;
  // Vertex positions in m, in the Model's vertex order.
  virtual std::span<const Vec3> positions() const = 0;
  // Vertex velocities in m/s, in the Model's vertex order, written into `out`.
  virtual void velocities(std::span<Vec3> out) const = 0;
  // Set once a step detects numeric trouble; the run stops there.
  virtual const Failure& failure() const = 0;
  // Work counters so far (iterations, corrections...), for summaries; {} when none.
  virtual nlohmann::json counters() const { return nlohmann::json::object(); }
  // Things the solver knows about its own settings that a user should hear once, such as
  // a step above the stability bound it can estimate; empty when none.
  virtual std::vector<std::string> warnings() const { return {}; }
};

}  // namespace clothcmp
