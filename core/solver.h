#pragma once
// The interface every solver implements (mycloth's integrators, Bullet's two paths),
// so that running, comparing and sweeping treat them alike. A solver owns its mutable
// state; the Model it was built from is read-only and outlives it. Solvers share no
// global state, so many can run at once in one process.
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>

#include "core/model.h"
#include "core/vec.h"

namespace clothcmp {

// Why a run stopped early. A solver reports numeric trouble here instead of crashing.
struct Failure {
  bool failed = false;
  double time = 0.0;  // s, simulated time of the step that failed
  int vertex = -1;    // first offending vertex, or -1
  std::string reason;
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
};

}  // namespace clothcmp
