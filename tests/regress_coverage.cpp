// ctest -L regression: every model term of the reduced set (tests/regress_terms.h), scaled
// by 1 % alone in a copy of its scene, fails `clothcmp regress` against the stored
// baselines with a failed check that names it (docs/regress.md, "Coverage"). One test per
// term, so that ctest runs them in parallel.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "regress_terms.h"
#include "scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using regress_terms::FailedCheck;
using regress_terms::Term;

const fs::path kSource = CLOTHCMP_SOURCE_DIR;

const std::vector<Term>& terms() {
  static const std::vector<Term> all = regress_terms::coverage_terms(kSource / "tests/regression");
  return all;
}

std::string failed_list(const std::vector<FailedCheck>& failed) {
  std::string text;
  for (const FailedCheck& c : failed) text += " " + c.owner + "/" + c.figure;
  return text.empty() ? " none" : text;
}

class TermScaledByOnePercent : public ScratchDirTest,
                               public testing::WithParamInterface<std::size_t> {};

TEST_P(TermScaledByOnePercent, FailsACheckThatNamesIt) {
  const Term& term = terms().at(GetParam());
  // One thread each: ctest runs the terms side by side.
  const std::vector<FailedCheck> failed =
      regress_terms::regress_scaled(CLOTHCMP_BINARY, kSource, term, 1.01, dir_, true);
  for (const regress_terms::Row& row : term.rows) {
    bool named = false;
    for (const FailedCheck& check : failed) named = named || regress_terms::names(check, row);
    EXPECT_TRUE(named) << term.scene << ": " << row.name << " (" << term.change
                       << " x 1.01) failed no check that names it; failed:" << failed_list(failed);
  }
}

// What holds across builds still sees a Bullet mapping's change on the double build: its
// measured band is its own class's (0 spread between GCC and Clang), not the float twin's
// millimetres. Every Bullet run's ks 2 % lower (their kLST and spring stiffness with it).
class BulletKsTwoPercentLower : public ScratchDirTest,
                                public testing::WithParamInterface<std::string> {};

TEST_P(BulletKsTwoPercentLower, FailsTheMeasuredClassOnTheDoubleBuild) {
  const std::string& scene = GetParam();
  const auto term = std::find_if(terms().begin(), terms().end(), [&scene](const Term& t) {
    return t.scene == scene && t.rows.size() > 1;  // the ks of each run
  });
  ASSERT_NE(term, terms().end()) << scene;
  const std::vector<FailedCheck> failed =
      regress_terms::regress_scaled(CLOTHCMP_BINARY, kSource, *term, 0.98, dir_, true, "measured");
  for (const std::string bullet : {"bullet-classic", "bullet-deformable"}) {
    bool own = false;
    for (const FailedCheck& c : failed) own = own || c.owner == bullet;
    EXPECT_TRUE(own) << scene << ": no figure of " << bullet
                     << " failed --tolerance measured; failed:" << failed_list(failed);
  }
}

INSTANTIATE_TEST_SUITE_P(Reduced, BulletKsTwoPercentLower,
                         testing::Values("drape_sphere_small", "pinned_plane_small"),
                         [](const testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

std::string term_name(const testing::TestParamInfo<std::size_t>& info) {
  const Term& term = terms().at(info.param);
  std::string name =
      term.scene + "_" + (term.rows.size() == 1 ? term.rows[0].name : "ks_of_each_run");
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Reduced, TermScaledByOnePercent,
                         testing::Range<std::size_t>(0, terms().size()), term_name);

}  // namespace
