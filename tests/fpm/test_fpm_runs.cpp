// `mfsoil run examples/... --method fpm` against the element test of the same path, on clouds small
// enough for CI: the shipped examples with a coarser cloud and a slower plate (the quasi-static choice
// of docs/sparc.md, which FPM shares), everything else as shipped. Measured the same way as SPARC's
// tests (tests/sparc/test_sparc_runs.cpp), with the same reference (tests/lab_reference.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "../lab_reference.hpp"
#include "element/lab_tests.hpp"

namespace {

using namespace mfsoil;
using test::Csv;
using test::oedometer_error;
using test::run_example;
using test::Reference;
using test::scratch;

// Loading to 400 kPa, unloading to 100 kPa, reloading to 800 kPa from 10 kPa (e0 = 0.8). The stress
// update (5.11) is explicit in T, so the error is first order in the strain increment, largest after
// the reversals. The bar: 0.5 % at every step, and the error halving with the step (within 15 %).
// Measured: 0.46 % at 1e-5 per step, 0.23 % at 5e-6 (ratio 1.99), like SPARC's 0.50 % and 0.25 %; the
// test runs 2e-5 and 1e-5 to stay fast.
TEST(FpmRun, OedometerLoadingAndUnloadingFollowsTheElementTestAtFirstOrder) {
  const Reference ref(element::oedometer_test(0.8, 10.0, 1.0,
                                              {element::StressTarget{400}, element::StressTarget{100},
                                               element::StressTarget{800}}));
  const std::string cloud = "--set geometry.spacing=0.034 --set loading.plate_velocity=1e-4 --set output.field_interval=0";
  const double coarse = oedometer_error(run_example("fpm", "oedometer.toml", "fpm-oed-1", cloud + " --set time.strain_increment=2e-5"), ref);
  const double fine = oedometer_error(run_example("fpm", "oedometer.toml", "fpm-oed-2", cloud + " --set time.strain_increment=1e-5"), ref);
  std::printf("oedometer: worst sigma1 error %.4f (2e-5 per step), %.4f (1e-5), ratio %.3f\n", coarse, fine, coarse / fine);
  EXPECT_LT(fine, 0.005);
  EXPECT_GT(coarse / fine, 1.7);
  EXPECT_LT(coarse / fine, 2.3);
}

struct TriaxialCase {
  double e0, eps1_max, strain_increment;
};

// The lubricated triaxial test stays homogeneous, so FPM must follow the drained element test: q within
// 2 % at every step and eps_v within 2 % of its largest magnitude (eps_v passes through zero for the
// dense sample, where a relative error means nothing), dense to the peak (eps1 = 0.04) and loose to
// eps1 = 0.1. Measured: q 0.63 % and 1.52 %, eps_v 0.19 % and 0.10 % (SPARC: 0.61 %, 1.44 %).
class FpmTriaxialRun : public ::testing::TestWithParam<TriaxialCase> {};

TEST_P(FpmTriaxialRun, FollowsTheDrainedElementTest) {
  const auto [e0, eps1_max, increment] = GetParam();
  const Reference ref(element::triaxial_test(e0, 100.0, eps1_max + 0.001));
  const Csv c = run_example("fpm", "triaxial.toml", "fpm-tri-" + std::to_string(e0),
                            "--set geometry.spacing=0.025 --set loading.plate_velocity=1e-4 --set output.field_interval=0"
                            " --set initial.e0=" + std::to_string(e0) + " --set loading.eps1_max=" +
                                std::to_string(eps1_max) + " --set time.strain_increment=" + std::to_string(increment));
  const auto worst = test::triaxial_errors(c, ref);
  std::printf("triaxial e0 = %.2f to %.2f: worst q error %.4f, eps_v error %.4f of its largest\n", e0, eps1_max,
              worst.q, worst.eps_v);
  ASSERT_NEAR(c.rows.back()[c.column("eps1")], eps1_max, 1e-9);
  EXPECT_LT(worst.q, 0.02);
  EXPECT_LT(worst.eps_v, 0.02);
}

INSTANTIATE_TEST_SUITE_P(DenseAndLoose, FpmTriaxialRun,
                         ::testing::Values(TriaxialCase{0.67, 0.04, 1e-4}, TriaxialCase{0.9, 0.1, 2e-4}),
                         [](const auto& param_info) { return param_info.param.e0 < 0.8 ? "Dense" : "Loose"; });

// Corrections that cannot converge (one allowed, an unreachable tolerance) stop the run cleanly: exit 1,
// one line naming the step, no complete curves, no NaN anywhere.
TEST(FpmRun, CorrectionsThatDoNotConvergeStopCleanly) {
  const auto dir = scratch("fpm-fail");
  const auto r = test::mfsoil("run " + std::string(MFSOIL_SOURCE_DIR) +
                                  "/examples/triaxial.toml --method fpm --quiet --out " + (dir / "out").string() +
                                  " --set geometry.spacing=0.025 --set fpm.max_corrections=1 --set fpm.tolerance=1e-14",
                              dir);
  test::expect_clean_failure(r, dir / "out", "FPM: the corrections did not converge");
}

}  // namespace
