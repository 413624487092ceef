// clothcmp_calibrate_klst: fits the classic path's kLST correction factor and writes it
// as bullet_ref/klst_fit.h (docs/bullet-mapping.md, "ks to kLST (classic)").
//
// For each ks of the grid, the CS184 pinned2 cloth (at --grid points a side, the scene's
// mass, step and damping; pinned at its two top corners) hangs for --seconds under
// mycloth without its deformation cap and self-collision: the springs and nothing else.
// For each piterations n, a secant (bisection when it leaves the bracket) on log c finds
// the c at which bullet-classic, with every link's kLST = klst_formula(c * ks, w, h, n),
// sags exactly as far. Regenerate:
//   ninja -C build clothcmp_calibrate_klst
//   build/bullet_ref/clothcmp_calibrate_klst --out bullet_ref/klst_fit.h
#include <sys/utsname.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bullet_ref/bullet_ref.h"
#include "core/metrics.h"
#include "core/model.h"
#include "core/run_files.h"
#include "core/scene.h"
#include "mycloth/mycloth.h"

namespace {

using clothcmp::Model;
using clothcmp::SceneDef;
using clothcmp::Vec3;

struct Settings {
  int grid = 20;
  double seconds = 3.0;
  std::vector<double> ks = {500.0, 1500.0, 5000.0, 15000.0, 50000.0};
  std::vector<int> piterations = {1, 4, 10};
  int threads = 2;
  double tolerance = 5e-5;  // relative sag
  std::string out;
};

SceneDef pinned2(int grid, double ks) {
  SceneDef scene =
      clothcmp::load_scene(std::string(CLOTHCMP_SOURCE_DIR) + "/scenes/cs184/pinned2.json");
  scene.cloth.num_width_points = grid;
  scene.cloth.num_height_points = grid;
  scene.cloth.ks = ks;
  scene.cloth.pinned = {{0, 0}, {grid - 1, 0}};
  scene.mycloth.deformation_cap = false;
  scene.mycloth.self_collision = false;
  scene.bullet.klst_calibration = clothcmp::KlstCalibration::formula;
  return scene;
}

std::vector<Vec3> settle(clothcmp::Solver& solver, double seconds) {
  const long steps = std::lround(seconds / solver.dt());
  for (long i = 0; i < steps; ++i) solver.step();
  if (solver.failure().failed) {
    throw std::runtime_error(solver.name() + ": " + solver.failure().reason);
  }
  const auto x = solver.positions();
  return {x.begin(), x.end()};
}

double sag_of(const Model& model, const std::vector<Vec3>& x) {
  double lowest = INFINITY;
  for (const Vec3& p : x) lowest = std::min(lowest, p.y());
  return model.initial_positions[model.pinned_indices[0]].y() - lowest;
}

struct Point {
  double ks = 0.0;
  int n = 0;
  double factor = 1.0;
  double sag_error_formula = 0.0, sag_error_fit = 0.0;  // relative
  double rms_formula = 0.0, rms_fit = 0.0;              // m
  int runs = 0;
};

struct Reference {
  Model model;
  SceneDef scene;
  std::vector<Vec3> x;
  double sag = 0.0;
};

std::mutex log_mutex;

void fit_point(const Reference& ref, double seconds, double tolerance, Point& point) {
  SceneDef scene = ref.scene;
  scene.bullet.position_iterations = point.n;
  const bullet_ref::BulletParameters base =
      bullet_ref::map_parameters(bullet_ref::Path::classic, ref.model, scene);
  struct Run {
    double error = 0.0, rms = 0.0;
  };
  const auto run = [&](double c) {
    bullet_ref::BulletParameters p = base;
    p.klst_factor = c;
    for (bullet_ref::LinkMaterial& m : p.materials) {
      m.ks_effective = c * m.ks;
      m.klst = bullet_ref::klst_formula(m.ks_effective, m.inverse_mass_sum, p.dt, p.piterations);
    }
    auto solver = bullet_ref::make_solver(ref.model, std::move(p));
    const std::vector<Vec3> x = settle(*solver, seconds);
    ++point.runs;
    const Run r{sag_of(ref.model, x) / ref.sag - 1.0, clothcmp::vertex_distance(x, ref.x).rms};
    std::lock_guard<std::mutex> lock(log_mutex);
    std::fprintf(stderr, "  ks %g n %d c %.6f: sag %+.4f %%, rms %.5f m\n", point.ks, point.n, c,
                 100.0 * r.error, r.rms);
    return r;
  };
  // g(u) = relative sag error at c = e^u; a softer mesh (smaller c) sags more.
  double u0 = 0.0;
  const Run r0 = run(1.0);
  point.sag_error_formula = r0.error;
  point.rms_formula = r0.rms;
  double g0 = r0.error;
  Run best = r0;
  double u_best = 0.0;
  double u1 = g0 < 0.0 ? std::log(0.9) : std::log(1.1);
  double lo = -INFINITY, hi = INFINITY;  // bracket in u: g(lo) > 0 > g(hi)
  (g0 > 0.0 ? lo : hi) = u0;
  for (int it = 0; it < 12 && std::abs(best.error) > tolerance; ++it) {
    const Run r1 = run(std::exp(u1));
    const double g1 = r1.error;
    if (std::abs(g1) < std::abs(best.error)) {
      best = r1;
      u_best = u1;
    }
    (g1 > 0.0 ? lo : hi) = u1;
    double next = u1 - g1 * (u1 - u0) / (g1 - g0);
    if (!std::isfinite(next) ||
        (std::isfinite(lo) && std::isfinite(hi) && !(next > lo && next < hi))) {
      next = 0.5 * (lo + hi);
    }
    u0 = u1;
    g0 = g1;
    u1 = next;
  }
  point.factor = std::exp(u_best);
  point.sag_error_fit = best.error;
  point.rms_fit = best.rms;
}

std::string today() {
  const std::time_t t = std::time(nullptr);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%d", std::gmtime(&t));
  return buffer;
}

std::string machine() {
  std::string cpu = "unknown CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  utsname u{};
  uname(&u);
  return cpu + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores, " + u.sysname +
         " " + u.release + " " + u.machine + ", " + (__VERSION__) + ", Bullet " +
         (bullet_ref::uses_double_precision() ? "float64" : "float");
}

std::string escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out;
}

template <typename T>
std::string list(const std::vector<T>& v) {
  std::ostringstream out;
  out.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << v[i];
  return out.str();
}

std::string header(const Settings& s, const std::string& command, const std::string& scene,
                   const std::vector<Point>& points) {
  const std::size_t nn = s.piterations.size();
  std::ostringstream out;
  out.precision(9);
  const auto table = [&](const char* name, double Point::*field, const char* comment) {
    out << "// " << comment << "\n";
    out << "inline constexpr double " << name << "[][" << nn << "] = {\n";
    for (std::size_t i = 0; i < s.ks.size(); ++i) {
      out << "    {";
      for (std::size_t k = 0; k < nn; ++k) out << (k ? ", " : "") << points[i * nn + k].*field;
      out << "},  // ks " << s.ks[i] << "\n";
    }
    out << "};\n";
  };
  out << "// Generated by clothcmp_calibrate_klst (bullet_ref/calibrate_klst.cpp); do not edit.\n"
      << "// Regenerate: " << command << "\n"
      << "#pragma once\n// clang-format off\n\nnamespace bullet_ref::klst_fit_data {\n\n"
      << "inline constexpr char kCommand[] = \"" << escape(command) << "\";\n"
      << "inline constexpr char kDate[] = \"" << today() << "\";\n"
      << "inline constexpr char kMachine[] = \"" << escape(machine()) << "\";\n"
      << "inline constexpr char kScene[] = \"" << escape(scene) << "\";\n"
      << "inline constexpr double kKs[] = {" << list(s.ks) << "};\n"
      << "inline constexpr int kIterations[] = {" << list(s.piterations) << "};\n";
  table("kFactor", &Point::factor,
        "[ks][piterations]: kLST = klst_formula(factor * ks, w, h, n) makes the classic sag "
        "mycloth's");
  table("kSagErrorFormula", &Point::sag_error_formula,
        "classic sag / mycloth sag - 1 with factor 1 (the formula alone)");
  table("kSagErrorFit", &Point::sag_error_fit, "the same with the fitted factor");
  table("kRmsFormula", &Point::rms_formula, "m, RMS vertex distance to mycloth's shape, factor 1");
  table("kRmsFit", &Point::rms_fit, "m, the same with the fitted factor");
  out << "\n}  // namespace bullet_ref::klst_fit_data\n// clang-format on\n";
  return out.str();
}

template <typename T>
std::vector<T> parse_list(const std::string& text) {
  std::vector<T> out;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');)
    out.push_back(static_cast<T>(std::stod(item)));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Settings s;
  std::string command = "clothcmp_calibrate_klst";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + ": expected a value");
      return argv[++i];
    };
    if (a == "--grid") {
      s.grid = std::stoi(value());
    } else if (a == "--seconds") {
      s.seconds = std::stod(value());
    } else if (a == "--ks") {
      s.ks = parse_list<double>(value());
    } else if (a == "--piterations") {
      s.piterations = parse_list<int>(value());
    } else if (a == "--threads") {
      s.threads = std::max(1, std::stoi(value()));
      continue;  // does not change the result
    } else if (a == "--tolerance") {
      s.tolerance = std::stod(value());
    } else if (a == "--out") {
      s.out = value();
      command += " --out " + s.out;
      continue;
    } else {
      std::cerr << "usage: clothcmp_calibrate_klst [--grid N] [--seconds S] [--ks a,b,..] "
                   "[--piterations a,b,..] [--threads T] [--tolerance R] [--out FILE]\n";
      return 2;
    }
    command += " " + a + " " + argv[i];
  }
  std::sort(s.ks.begin(), s.ks.end());
  std::sort(s.piterations.begin(), s.piterations.end());

  std::vector<Reference> refs(s.ks.size());
  std::vector<Point> points;
  for (double ks : s.ks) {
    for (int n : s.piterations) points.push_back({ks, n});
  }
  std::atomic<std::size_t> next_ref{0}, next_point{0};
  const auto work = [&] {
    for (std::size_t i; (i = next_ref++) < refs.size();) {
      Reference& r = refs[i];
      r.scene = pinned2(s.grid, s.ks[i]);
      r.model = clothcmp::build_model(r.scene);
      auto mine = mycloth::make_solver(r.model, mycloth::options_from(r.scene));
      r.x = settle(*mine, s.seconds);
      r.sag = sag_of(r.model, r.x);
      std::lock_guard<std::mutex> lock(log_mutex);
      std::fprintf(stderr, "mycloth ks %g: sag %.5f m\n", s.ks[i], r.sag);
    }
  };
  {
    std::vector<std::thread> pool;
    for (int t = 0; t < s.threads; ++t) pool.emplace_back(work);
    for (std::thread& t : pool) t.join();
  }
  // Longest first (more passes cost more), so the threads finish together.
  std::vector<std::size_t> order(points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return points[a].n > points[b].n; });
  const auto fit = [&] {
    for (std::size_t k; (k = next_point++) < order.size();) {
      Point& p = points[order[k]];
      const std::size_t i = std::find(s.ks.begin(), s.ks.end(), p.ks) - s.ks.begin();
      fit_point(refs[i], s.seconds, s.tolerance, p);
    }
  };
  {
    std::vector<std::thread> pool;
    for (int t = 0; t < s.threads; ++t) pool.emplace_back(fit);
    for (std::thread& t : pool) t.join();
  }
  const Model& m0 = refs.front().model;
  std::ostringstream scene;
  scene << "CS184 pinned2 at " << s.grid << "x" << s.grid << " (node mass " << m0.mass[0]
        << " kg, h " << refs.front().scene.step_dt() << " s), hung " << s.seconds
        << " s, vs mycloth without cap and self-collision";
  const std::string text = header(s, command, scene.str(), points);
  for (const Point& p : points) {
    std::fprintf(
        stderr, "ks %g n %d: factor %.5f  sag %+.3f %% -> %+.4f %%  rms %.4f -> %.4f m (%d runs)\n",
        p.ks, p.n, p.factor, 100.0 * p.sag_error_formula, 100.0 * p.sag_error_fit, p.rms_formula,
        p.rms_fit, p.runs);
  }
  if (s.out.empty()) {
    std::cout << text;
  } else {
    try {  // checked, and under a temporary name until complete
      clothcmp::write_file_atomically(s.out, text);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "clothcmp_calibrate_klst: %s\n", error.what());
      return 1;
    }
  }
  return 0;
}
