#pragma once
// What `clothcmp sweep` writes (docs/sweep.md, "Outputs"): sweep.csv, sweep.json,
// sweep.html, sweep.png and the tables it prints.
#include <nlohmann/json.hpp>
#include <string>

#include "compare/draw/image.h"
#include "compare/sweep/result.h"

namespace clothcmp {

// sweep.csv: one row per configuration (cost columns last, the only ones that vary
// between identical sweeps, with the front that depends on them).
std::string sweep_csv(const SweepResult& result);
nlohmann::json sweep_json(const SweepResult& result);
// The self-contained page: verdict, plot (SVG), tables.
std::string sweep_html(const SweepResult& result);
// The work-precision plot as a picture (sweep.png).
render::Image sweep_image(const SweepResult& result);
// The tables printed at the end.
std::string sweep_table(const SweepResult& result);

}  // namespace clothcmp
