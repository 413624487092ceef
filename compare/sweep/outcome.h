#pragma once
// What one run of the grid gave the sweep: run in process (run_sweep) or read back from its
// run directory (collect_sweep).
#include <cstdint>
#include <string>
#include <vector>

#include "compare/sweep/errors.h"
#include "core/frame_store.h"

namespace clothcmp {

struct RunOutcome {
  bool failed = false;               // stopped by a stability rule or its solver
  std::string failure;               // why
  std::vector<double> wall_seconds;  // one per timed repeat (stepping only)
  std::int64_t steps = 0;
  double simulated_seconds = 0.0;
  ErrorFigures errors;                 // against the family's reference (NaN for a reference)
  std::vector<double> rms_series;      // RMS vertex distance per frame (ErrorAccumulator)
  std::vector<double> times, kinetic;  // s and J per frame (the reference's phases)
  FrameStore frames;                   // positions, kept for references and checks
};

}  // namespace clothcmp
