#pragma once
// The grid of a sweep: one family per solver and fixed options (a mycloth integrator, a
// Bullet path and its iterations) over a ladder of steps per frame, and each family's
// converged reference, the same run at a step several times finer than its finest
// (docs/sweep.md, "Families and ladders").
#include <string>
#include <utility>
#include <vector>

#include "compare/run/solvers.h"
#include "compare/sweep/settings.h"
#include "core/run_spec.h"
#include "core/scene.h"

namespace clothcmp {

// The families run when none are given, the registry's (today every mycloth integrator,
// bullet-classic at two iteration counts, bullet-deformable).
std::vector<std::string> default_sweep_families();
// A solver's ladder when neither the family nor --steps gives one (its sweep_ladder).
std::vector<int> default_ladder(const std::string& solver);

// One solver with fixed options over a ladder of steps per frame.
struct SweepFamily {
  std::string name;          // names its runs and its curve: "mycloth-implicit_euler"
  RunSpec base;              // the spec without its step option, label empty
  std::string steps_option;  // "steps_per_frame" or "substeps_per_frame"
  std::vector<int> ladder;   // ascending, distinct
  int reference_steps = 0;   // reference_factor x ladder.back()
  int check_steps = 0;       // reference_steps / 2 (0 when odd): shows the reference converged
  bool bullet = false;       // a Bullet path (the verdict compares mycloth with Bullet)
  int expected_order = 1;    // the integrator's order (compare/run/solvers.h's expected_order)
  // A bullet-deformable family beside its mycloth-matched family: `twin` is that family,
  // whose reference (reference_factor x this family's reference_steps, cheap) is this
  // family's; this family's run at reference_steps (its finest) and the twin's at the same
  // step show the twin follows it (compare/sweep/twin.h). -1 when none.
  int twin = -1;
  int twin_of = -1;  // of the matched family: the Bullet family it is the twin of
};

// twin: a run at the Bullet family's reference_steps, of the Bullet family or its twin,
// kept to show the twin follows it.
enum class SweepRole { ladder, check, reference, twin };

// One run of the grid (a family at one step). A step both in the ladder and the check is
// one run.
struct SweepRun {
  int family = 0;
  int steps = 0;  // per output frame
  SweepRole role = SweepRole::ladder;
  RunSpec spec;  // complete and labelled "<family>-s<steps>"
};

struct SweepGrid {
  std::vector<SweepFamily> families;
  std::vector<SweepRun> runs;             // by family: ladder ascending, then check, then reference
  std::vector<PreparedRun> prepared;      // one per run, checked against the registry
  int find(int family, int steps) const;  // index into runs, -1 when absent
  // The run whose frames `family`'s errors are against: its reference, or its twin's.
  int reference_run(int family) const;
  bool is_reference_run(std::size_t run) const;  // some family's reference_run
  // The two runs of the twin check (compare/sweep/twin.h), {-1, -1} without a twin.
  std::pair<int, int> twin_runs(int bullet_family) const;
  bool keeps_frames(std::size_t run) const;  // a reference or a twin-check run
};
// The grid of `settings` on `scene`. mycloth families run the step-independent laws
// (damping_model and friction_model per_second); asking for per_step is bad input. Throws
// BadInput before anything runs: an unknown solver or option, a bad ladder, a duplicate
// family, runs that do not share the scene's mesh and frames.
SweepGrid make_grid(const SceneDef& scene, const SweepSettings& settings);

}  // namespace clothcmp
