// FPM against SPARC between rough end plates without the Jaumann terms, where the paper finds the two
// "almost exactly the same" (Sect. 6.3), on the shipped example's cloud (273 points, dense). Both solve
// the same momentum balance with the law's stress; they differ in H at e^{n+1} (FPM's (5.11)) against
// e^n (SPARC), a first-order difference in the time step, measured at 0.1 % of q. The run stops at
// eps1 = 0.025, past the step where FPM's defect corrections alone stall (step 79, eps1 = 0.0198), so
// that the Newton-Krylov corrections are needed; the comparison to eps1 = 0.05, with and without the
// Jaumann terms, is in docs/fpm.md (scripts/compare-rough-plates). Under the sanitizers the same on the
// coarsest cloud (100 points) at 5e-4 per step to eps1 = 0.045, past the step where the defect
// corrections alone stall there (step 80, eps1 = 0.040).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "../lab_reference.hpp"
#include "../sanitizer_scale.hpp"

namespace {

using namespace mfsoil;

constexpr double kEps1Max = test::plain_or_sanitize(0.025, 0.045);
const std::string kRough = fmt::format(
    "--set loading.plates=rough --set jaumann=false --set loading.eps1_max={} --set loading.plate_velocity=1e-4 "
    "--set time.strain_increment={} --set output.field_interval=0{}",
    kEps1Max, test::plain_or_sanitize(2.5e-4, 5e-4), test::plain_or_sanitize("", " --set geometry.spacing=0.025"));

TEST(FpmRoughPlates, FollowsSparcWithoutJaumannTerms) {
  const test::Csv fpm = test::run_example("fpm", "triaxial.toml", "fpm-rough", kRough);
  const test::Csv sparc = test::run_example("sparc", "triaxial.toml", "sparc-rough", kRough);
  ASSERT_EQ(fpm.rows.size(), sparc.rows.size());
  ASSERT_FALSE(fpm.rows.empty());
  ASSERT_NEAR(fpm.rows.back()[fpm.column("eps1")], kEps1Max, 1e-9);
  double worst = 0.0;
  for (std::size_t k = 0; k < fpm.rows.size(); ++k) {
    ASSERT_NEAR(fpm.rows[k][fpm.column("eps1")], sparc.rows[k][sparc.column("eps1")], 1e-12);
    const double qs = sparc.rows[k][sparc.column("q")];
    if (qs > 10.0) worst = std::max(worst, std::abs(fpm.rows[k][fpm.column("q")] / qs - 1.0));
  }
  std::printf("rough plates, %s points, no Jaumann terms, to eps1 = %g: FPM's q within %.4f of SPARC's\n",
              test::plain_or_sanitize("273", "100"), kEps1Max, worst);
  // Measured 7e-4 (largest at the end; under the sanitizers 2.2e-3, twice the step); the bar is 2 %, and
  // the methods' first-order difference in the time step leaves far less.
  EXPECT_LT(worst, 0.005);
}

// Without Newton's method the defect corrections stall on the same run with the collocated balance
// (the staggered one does without them, next test) and the plate points' neighbourhoods of the
// interior's size: the stall rule must end them cleanly. With the default 40 plate neighbours they
// converge to eps1 = 0.025 here.
TEST(FpmRoughPlates, TheDefectCorrectionsAloneStall) {
  const auto dir = test::scratch("fpm-rough-defect");
  const auto r = test::mfsoil("run " + std::string(MFSOIL_SOURCE_DIR) + "/examples/triaxial.toml --method fpm --quiet --out " +
                                  (dir / "out").string() + " " + kRough + " --set fpm.max_newton_iterations=0 "
                                  "--set time.max_step_halvings=0 --set fpm.balance='\"collocated\"' "
                                  "--set wmls.plate_neighbours=30",
                              dir);
  EXPECT_EQ(r.exit_code, 1);
  // Stalled: |R| no longer halved in six corrections, or a correction that no longer reduces it.
  EXPECT_TRUE(r.err.find("the corrections stalled") != std::string::npos ||
              r.err.find("does not reduce the residual") != std::string::npos)
      << r.err;
}

// The staggered balance's step is Newton's alone: asking for the corrections alone is bad input.
TEST(FpmRoughPlates, TheStaggeredBalanceRefusesTheCorrectionsAlone) {
  const auto dir = test::scratch("fpm-staggered-no-newton");
  const auto r = test::mfsoil("run " + std::string(MFSOIL_SOURCE_DIR) + "/examples/triaxial.toml --method fpm --quiet --out " +
                                  (dir / "out").string() + " --set fpm.max_newton_iterations=0",
                              dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("fpm.max_newton_iterations = 0 with the staggered balance"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

}  // namespace
