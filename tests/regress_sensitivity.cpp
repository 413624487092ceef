// The coverage table of docs/regress.md: for each model term of the reduced set
// (tests/regress_terms.h), the smallest relative change, in decades up to 1e-1, that fails
// `clothcmp regress` against the stored baselines (every class from 1e-12; the measured
// class, what holds across builds, from 1e-10), the check that fails first there (the
// earliest frame), and the smallest change that fails a check naming the term. Run by
// scripts/regress_sensitivity.sh; prints a Markdown table.
//   regress_sensitivity [CLOTHCMP_BINARY]
#define CLOTHCMP_SCRATCH_DIR_NO_GTEST
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "regress_terms.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using regress_terms::FailedCheck;
using regress_terms::Row;
using regress_terms::Term;

struct Found {
  std::optional<double> caught;  // the smallest change failing a check the row owns
  std::string first;             // there, the check failing first
  std::optional<double> named;   // the smallest change failing a check naming the term
};

std::string first_failed(const std::vector<FailedCheck>& failed, const Row& row) {
  const FailedCheck* first = nullptr;
  for (const FailedCheck& c : failed) {
    if (!regress_terms::owned_by(c, row)) continue;
    const auto rank = [](const FailedCheck& x) { return x.frame < 0 ? LONG_MAX : x.frame; };
    if (first == nullptr || rank(c) < rank(*first)) first = &c;
  }
  if (first == nullptr) return "";
  return first->owner + " " + first->figure +
         (first->frame >= 0 ? " (frame " + std::to_string(first->frame) + ")" : "");
}

std::string decade(const std::optional<double>& change) {
  if (!change) return "not caught at 1e-1";
  char text[16];
  std::snprintf(text, sizeof text, "%.0e", *change);
  return text;
}

// Per row, the smallest change in decades from `from` to 1e-1 at which regress (at
// `tolerance`, "" for every class) fails a check the row owns, and one naming the term.
std::vector<Found> search(const std::string& clothcmp, const fs::path& source, const Term& term,
                          const fs::path& work, double from, const std::string& tolerance) {
  std::vector<Found> found(term.rows.size());
  for (double change = from; change < 0.5; change *= 10.0) {
    const std::vector<FailedCheck> failed =
        regress_terms::regress_scaled(clothcmp, source, term, 1.0 + change, work, false, tolerance);
    bool done = true;
    for (std::size_t i = 0; i < term.rows.size(); ++i) {
      Found& f = found[i];
      const Row& row = term.rows[i];
      if (!f.caught && !first_failed(failed, row).empty()) {
        f.caught = change;
        f.first = first_failed(failed, row);
      }
      for (const FailedCheck& c : failed) {
        if (!f.named && regress_terms::names(c, row)) f.named = change;
      }
      done = done && f.caught && f.named;
    }
    if (done) break;
  }
  return found;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string clothcmp = argc > 1 ? argv[1] : CLOTHCMP_BINARY;
  const fs::path source = CLOTHCMP_SOURCE_DIR;
  try {
    const ScratchDir work("regress_sensitivity");
    std::printf(
        "| term | scene | what is scaled | caught at (every class) | failing first there | "
        "named at | caught at `--tolerance measured` | failing first there |\n"
        "|---|---|---|---|---|---|---|---|\n");
    for (const Term& term : regress_terms::coverage_terms(source / "tests/regression")) {
      const std::vector<Found> all = search(clothcmp, source, term, work.path(), 1e-12, "");
      const std::vector<Found> measured =
          search(clothcmp, source, term, work.path(), 1e-10, "measured");
      for (std::size_t i = 0; i < term.rows.size(); ++i) {
        std::printf("| %s | %s | %s | %s | %s | %s | %s | %s |\n", term.rows[i].name.c_str(),
                    term.scene.c_str(), term.change.c_str(), decade(all[i].caught).c_str(),
                    all[i].first.c_str(), decade(all[i].named).c_str(),
                    decade(measured[i].caught).c_str(), measured[i].first.c_str());
        std::fflush(stdout);
      }
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "regress_sensitivity: %s\n", error.what());
    return 2;
  }
  return 0;
}
