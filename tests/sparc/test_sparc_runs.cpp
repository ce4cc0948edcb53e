// `mfsoil run examples/... --method sparc` against the element test of the same path, on clouds small
// enough for CI: the shipped examples with a coarser cloud and a slower plate (the quasi-static choice
// of docs/sparc.md), everything else as shipped.
#include <gtest/gtest.h>

#include <string>

#include "../lab_reference.hpp"

namespace {

using namespace mfsoil;
using test::TriaxialCase;

// The bar of test::expect_oedometer_at_first_order. Measured: 0.50 % at 1e-5 per step, 0.25 % at 5e-6
// (ratio 1.99); under the sanitizers 6.86 % at 1.6e-4, 3.73 % at 8e-5 (ratio 1.84).
TEST(SparcRun, OedometerLoadingAndUnloadingFollowsTheElementTestAtFirstOrder) {
  test::expect_oedometer_at_first_order("sparc", test::plain_or_sanitize(1e-5, 1.6e-4));
}

// The dense and the loose sample of test::expect_drained_triaxial. Measured: q 0.61 % and 1.44 %, eps_v
// 0.2 % and 0.13 %, largest at the first step; under the sanitizers q 2.39 % and 3.59 %, eps_v 0.74 % and
// 0.45 %.
class SparcTriaxialRun : public ::testing::TestWithParam<TriaxialCase> {};

TEST_P(SparcTriaxialRun, FollowsTheDrainedElementTest) { test::expect_drained_triaxial("sparc", GetParam()); }

INSTANTIATE_TEST_SUITE_P(DenseAndLoose, SparcTriaxialRun,
                         ::testing::Values(test::kDense, test::kLoose),
                         [](const auto& param_info) { return param_info.param.e0 < 0.8 ? "Dense" : "Loose"; });

// A Newton solve that cannot converge (one iteration allowed) stops the run cleanly: exit 1, a message
// naming the step, the curves so far marked incomplete, no NaN anywhere.
TEST(SparcRun, ANewtonSolveThatFailsStopsCleanly) {
  const auto dir = test::scratch("sparc-fail");
  const auto r = test::mfsoil("run " + std::string(MFSOIL_SOURCE_DIR) +
                                  "/examples/triaxial.toml --method sparc --quiet --out " + (dir / "out").string() +
                                  " --set geometry.spacing=0.025 --set sparc.max_iterations=1"
                                  " --set sparc.tolerance=1e-14",
                              dir);
  test::expect_clean_failure(r, dir / "out", "Newton");
}

}  // namespace
