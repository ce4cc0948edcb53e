// `mfsoil run examples/... --method fpm` against the element test of the same path, on clouds small
// enough for CI: the shipped examples with a coarser cloud and a slower plate (the quasi-static choice
// of docs/sparc.md, which FPM shares), everything else as shipped. Measured the same way as SPARC's
// tests (tests/sparc/test_sparc_runs.cpp), with the same reference (tests/lab_reference.hpp).
#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "../lab_reference.hpp"

namespace {

using namespace mfsoil;
using test::TriaxialCase;

// The bar of test::expect_oedometer_at_first_order. Measured: 0.92 % at 2e-5 per step, 0.46 % at 1e-5
// (ratio 1.98; 0.23 % at 5e-6), like SPARC's 0.50 % and 0.25 % at 1e-5 and 5e-6; the test runs 2e-5 and
// 1e-5 to stay fast. Under the sanitizers: 6.32 % at 1.6e-4, 3.43 % at 8e-5 (ratio 1.84).
TEST(FpmRun, OedometerLoadingAndUnloadingFollowsTheElementTestAtFirstOrder) {
  test::expect_oedometer_at_first_order("fpm", test::plain_or_sanitize(2e-5, 1.6e-4));
}

// The dense and the loose sample of test::expect_drained_triaxial. Measured: q 0.63 % and 1.52 %, eps_v
// 0.19 % and 0.10 % (SPARC: 0.61 %, 1.44 %); under the sanitizers q 2.46 % and 3.78 %, eps_v 0.72 % and
// 0.36 % (SPARC: 2.39 %, 3.59 %).
class FpmTriaxialRun : public ::testing::TestWithParam<TriaxialCase> {};

TEST_P(FpmTriaxialRun, FollowsTheDrainedElementTest) { test::expect_drained_triaxial("fpm", GetParam()); }

INSTANTIATE_TEST_SUITE_P(DenseAndLoose, FpmTriaxialRun,
                         ::testing::Values(test::kDense, test::kLoose),
                         [](const auto& param_info) { return param_info.param.e0 < 0.8 ? "Dense" : "Loose"; });

// A step that cannot converge (one correction and one Newton iteration allowed, an unreachable
// tolerance) stops the run cleanly: exit 1, one line naming the step, no complete curves, no NaN
// anywhere. With the collocated balance the corrections fail first; the staggered one goes straight to
// Newton, which fails.
TEST(FpmRun, StepsThatDoNotConvergeStopCleanly) {
  for (const auto& [balance, why] : {std::pair{"collocated", "FPM: the corrections did not converge"},
                                     std::pair{"staggered", "FPM: Newton did not converge in 1 iterations"}}) {
    const auto dir = test::scratch(std::string("fpm-fail-") + balance);
    const auto r = test::mfsoil("run " + std::string(MFSOIL_SOURCE_DIR) +
                                    "/examples/triaxial.toml --method fpm --quiet --out " + (dir / "out").string() +
                                    " --set geometry.spacing=0.025 --set fpm.max_corrections=1 --set fpm.max_newton_iterations=1 "
                                    "--set fpm.tolerance=1e-14 --set fpm.balance='\"" + balance + "\"'",
                                dir);
    test::expect_clean_failure(r, dir / "out", why);
  }
}

}  // namespace
