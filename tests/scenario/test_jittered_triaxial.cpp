// The lubricated triaxial test on a strongly jittered cloud (docs/scenarios.md, "Irregular clouds
// between smooth plates"): between smooth plates a homogeneous sample keeps a linear velocity field,
// which the WMLS stencils reproduce on any cloud, so the jittered cloud must give the regular cloud's
// curve, not merely one near the element test. What differs from the element test (2.4 % in q after the first step, 0.8 % at
// eps1 = 0.01, 0.02 % at 0.1) is the time error of the stress update, the same on both clouds.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "../sample_profile.hpp"
#include "../sanitizer_scale.hpp"
#include "sparc/step_spectrum.hpp"

namespace mfsoil {
namespace {

struct Curve {
  std::vector<double> q, eps_v;
  double deviation = 0;  // largest |v - affine fit of v| over the points and the steps, over max |v|
};

Curve run(const std::string& method, std::vector<std::pair<std::string, std::string>> sets) {
  Curve curve;
  const scenario::RunResult r = test_support::run_example_in_process(
      method, "triaxial.toml", sets, [&](const scenario::Simulation& s) {
        curve.q.push_back(s.measurement().q);
        curve.eps_v.push_back(s.measurement().eps_v);
        if (s.state().step > 0) curve.deviation = std::max(curve.deviation, sparc::affine_misfit(s.cloud()));
      });
  std::string how;
  for (const auto& [key, value] : sets) how += " " + key + "=" + value;
  EXPECT_EQ(r.status, scenario::RunStatus::complete) << method << how << ": " << r.message;
  return curve;
}

// balance: the [sparc] or [fpm] table's `balance` ("collocated", "staggered").
Curve run(const std::string& method, const std::string& jitter, const std::string& seed,
          const std::string& balance = "\"collocated\"") {
  // Dense sand (the example's e0 = 0.67), 50 steps; under the sanitizers 5 steps of 1e-3.
  const std::string eps1_max = test::plain_or_sanitize<const char*>("0.01", "0.005");
  const std::string increment = test::plain_or_sanitize<const char*>("2e-4", "1e-3");
  return run(method, {{"geometry.jitter", jitter}, {"geometry.seed", seed}, {"loading.eps1_max", eps1_max},
                      {"time.strain_increment", increment}, {method + ".balance", balance}});
}

// Largest relative difference of q and absolute of eps_v between two curves of the same steps.
std::pair<double, double> apart(const Curve& a, const Curve& b) {
  double dq = 0, dv = 0;
  for (std::size_t k = 1; k < a.q.size(); ++k) {
    dq = std::max(dq, std::abs(a.q[k] / b.q[k] - 1.0));
    dv = std::max(dv, std::abs(a.eps_v[k] - b.eps_v[k]));
  }
  return {dq, dv};
}

// Measured (plain build, 50 steps of 2e-4 to eps1 = 0.01, seeds 1 and 2, either method): q on the
// jittered clouds equals the regular cloud's to 1.3e-7 relative, eps_v to 1.5e-11, and the velocity
// stays within 6.9e-7 of its affine fit (relative to the largest velocity); under the sanitizers' 5
// steps of 1e-3: 5.2e-9, 3.0e-12 and 1.9e-8. The bars, 1e-5 in q, 1e-7 in eps_v and 1e-4 for the
// field, are far from both and catch a spatial error of the boundary data: membrane normals tilted off
// the radial direction by at most 0.0035 rad (the jitter's axial draw times 0.01) put q 3e-3 off the
// regular cloud's and the field 0.13 off its affine fit with seed 1, and stop both methods at step 17
// with seed 2. The runs must also take the same steps (no step halved).
// The same bars hold with the staggered balance (scenario::StaggeredBalance), whose edge gradient is
// exact for a linear velocity too: measured q within 2.1e-7 (SPARC) and 2.0e-7 (FPM), eps_v
// within 1.2e-11, the velocity within 4.8e-7 of its affine field.
void expect_the_regular_clouds_curve(const std::string& method, const std::string& balance = "\"collocated\"") {
  const Curve regular = run(method, "0", "1", balance);
  ASSERT_GT(regular.q.size(), 2u);
  for (const std::string seed : {"1", "2"}) {
    const Curve jittered = run(method, "0.35", seed, balance);
    ASSERT_EQ(jittered.q.size(), regular.q.size()) << seed;
    const auto [dq, dv] = apart(jittered, regular);
    std::printf("%s, %s balance, jitter 0.35, seed %s: q within %.2e of the regular cloud's, eps_v within %.2e, velocity off "
                "its affine field by at most %.2e of the largest\n",
                method.c_str(), balance.c_str(), seed.c_str(), dq, dv, jittered.deviation);
    EXPECT_LT(dq, 1e-5) << seed;
    EXPECT_LT(dv, 1e-7) << seed;
    EXPECT_LT(jittered.deviation, 1e-4) << seed;
  }
}

// A cloud with no lattice in it (a Poisson-disk filling, docs/cloud.md), loose sand (no peak before
// eps1 = 0.12) to eps1 = 0.1 in 100 steps of 1e-3, against the regular cloud of the same spacing on the
// same steps: the mode that grows from eps1 = 0.02 on clouds jittered by 0.35 (docs/scenarios.md,
// "Irregular clouds between smooth plates") must not grow here. Measured (plain build): q within 5.4e-10
// (SPARC) and 2.3e-9 (FPM) of the regular cloud's (228.917 kPa at 0.1, 0.022 % above the element test
// at this increment), eps_v within 2e-11, the velocity within 2.5e-8 of its affine field (either
// method; the first step's). The bar on the field, 1e-6, is 40 times that and catches the mode: on
// this path a lattice jittered by 0.35 (seed 3) passes it at eps1 = 0.025 and stops at 0.075 (SPARC).
// q within 1e-5 and eps_v within 1e-7 as above.
// Under the sanitizers 10 steps to 0.01.
void expect_a_blue_noise_cloud_to_stay_homogeneous(const std::string& method) {
  const std::string eps1_max = test::plain_or_sanitize<const char*>("0.1", "0.01");
  const std::vector<std::pair<std::string, std::string>> loose{
      {"initial.e0", "0.9"}, {"loading.eps1_max", eps1_max}, {"time.strain_increment", "1e-3"}};
  const Curve regular = run(method, loose);
  auto sets = loose;
  sets.emplace_back("geometry.cloud", "\"blue-noise\"");
  const Curve blue = run(method, sets);
  ASSERT_EQ(blue.q.size(), regular.q.size());
  const auto [dq, dv] = apart(blue, regular);
  std::printf("%s, blue noise, loose sand to eps1 = %s: q within %.2e of the regular cloud's, eps_v within %.2e, "
              "velocity off its affine field by at most %.2e of the largest\n",
              method.c_str(), eps1_max.c_str(), dq, dv, blue.deviation);
  EXPECT_LT(dq, 1e-5);
  EXPECT_LT(dv, 1e-7);
  EXPECT_LT(blue.deviation, 1e-6);
}

TEST(BlueNoiseTriaxial, SparcKeepsTheHomogeneousFieldToEps1OfATenth) {
  expect_a_blue_noise_cloud_to_stay_homogeneous("sparc");
}
TEST(BlueNoiseTriaxial, FpmKeepsTheHomogeneousFieldToEps1OfATenth) {
  expect_a_blue_noise_cloud_to_stay_homogeneous("fpm");
}

TEST(JitteredTriaxial, SparcGivesTheRegularCloudsCurveBetweenSmoothPlates) { expect_the_regular_clouds_curve("sparc"); }
TEST(JitteredTriaxial, FpmGivesTheRegularCloudsCurveBetweenSmoothPlates) { expect_the_regular_clouds_curve("fpm"); }
TEST(JitteredTriaxial, SparcWithTheStaggeredBalanceGivesTheRegularCloudsCurve) {
  expect_the_regular_clouds_curve("sparc", "\"staggered\"");
}
TEST(JitteredTriaxial, FpmWithTheStaggeredBalanceGivesTheRegularCloudsCurve) {
  expect_the_regular_clouds_curve("fpm", "\"staggered\"");
}

// A run with `sets` (the regular cloud) and again jittered by 0.35 with `seed`: the jittered one must
// take the same steps and give the regular cloud's curve (the bars of expect_the_regular_clouds_curve).
void expect_the_regular_clouds_curve_with(const std::string& method, const std::string& seed,
                                          const std::vector<std::pair<std::string, std::string>>& sets) {
  const Curve regular = run(method, sets);
  auto jittered_sets = sets;
  jittered_sets.emplace_back("geometry.jitter", "0.35");
  jittered_sets.emplace_back("geometry.seed", seed);
  const Curve jittered = run(method, jittered_sets);
  ASSERT_EQ(jittered.q.size(), regular.q.size());
  const auto [dq, dv] = apart(jittered, regular);
  std::string how;
  for (const auto& [key, value] : sets) how += " " + key + "=" + value;
  std::printf("%s,%s, jitter 0.35, seed %s: q within %.2e of the regular cloud's, eps_v within %.2e, velocity off "
              "its affine field by at most %.2e of the largest\n",
              method.c_str(), how.c_str(), seed.c_str(), dq, dv, jittered.deviation);
  EXPECT_LT(dq, 1e-5);
  EXPECT_LT(dv, 1e-7);
}

// Past the peak, where the collocated balance's odd-even mode grows on a lattice jittered by 0.35: dense
// sand, seed 2, the example's step of 2e-4, to eps1 = 0.075 (SPARC's collocated balance stops at
// 0.0616 with a failed line search at a plate point, docs/sparc.md). With the staggered balance the run
// completes on the regular cloud's curve: measured q within 3.8e-8, eps_v within 4.1e-12 (the bars as
// above). Not under the sanitizers (375 steps).
TEST(JitteredTriaxial, SparcWithTheStaggeredBalanceRunsPastThePeakOnTheRegularCloudsCurve) {
  if (test::kSanitize) GTEST_SKIP() << "375 steps of 273 points: too long under the sanitizers";
  expect_the_regular_clouds_curve_with("sparc", "2", {{"loading.eps1_max", "0.075"}, {"sparc.balance", "\"staggered\""}});
}

// Where the step turned singular: loose sand on seed 3, the default (staggered) balance, the example's
// step, to eps1 = 0.04. With the plate points' neighbourhoods of the interior's 30 the step's Jacobian
// had a singular value through zero at eps1 = 0.0325 (a sideways shear of the sample) and the run left
// the regular cloud's curve there (q 2.6e-3 off by 0.04; at 1e-4 per step the run stopped at 0.0328);
// with wmls.plate_neighbours = 40 measured q within 2.6e-9, eps_v within 1.6e-11 (docs/sparc.md, "A
// singular step on irregular clouds"). Bars as above. Not under the sanitizers (twice 200 steps).
TEST(JitteredTriaxial, SparcStaysOnTheRegularCloudsCurveWhereThePlatesFitsOnceLetAModeThrough) {
  if (test::kSanitize) GTEST_SKIP() << "twice 200 steps of 273 points: too long under the sanitizers";
  expect_the_regular_clouds_curve_with("sparc", "3", {{"initial.e0", "0.9"}, {"loading.eps1_max", "0.04"}});
}

// FPM's Newton from the better of two starts: seed 3 with the staggered balance, 75 steps of 2e-4 (to
// eps1 = 0.015). When that balance still ran the defect corrections they stalled here 2e3 kPa off, and
// Newton from their best iterate crawled with line-search steps of about 0.003 and stopped at step 56;
// from the better of that and the step's own start (docs/fpm.md) the run followed the regular cloud's
// curve, measured q within 2.4e-8, eps_v within 1.2e-11 (the bars as above). The step now takes no
// corrections and starts Newton from the better of the first solve and its own start: the test keeps
// that choice on the case that needed it. Not under the sanitizers (150 steps of FPM).
TEST(JitteredTriaxial, FpmWithTheStaggeredBalanceStartsNewtonFromTheBetterOfTwoStarts) {
  if (test::kSanitize) GTEST_SKIP() << "150 FPM steps of 273 points: too long under the sanitizers";
  expect_the_regular_clouds_curve_with("fpm", "3", {{"loading.eps1_max", "0.015"}, {"fpm.balance", "\"staggered\""}});
}

// On the regular lattice itself the staggered balance must not see a mode the collocated one does not:
// loose sand (e0 = 0.9) between smooth plates, the example's step, to eps1 = 0.1, against the collocated
// balance's curve on the same cloud (the element test's to the step's error). With an edge's trace the
// ends' mean alone the volume change of a velocity alternating layer by layer was seen by no edge and
// grew: q left the collocated curve after eps1 = 0.045 and was 353 kPa at 0.1 against 228.9
// (scenario/staggered_balance.cpp, kOwnVolumeChange); with a tenth of the edge's own volume change in
// its trace measured within 6.4e-8 (SPARC) and 7.8e-8 (FPM) in q, 1.7e-12 and 1.1e-11 in eps_v. The bars
// as above. Not under the sanitizers (twice 500 steps).
void expect_the_collocated_curve_on_the_lattice(const std::string& method) {
  if (test::kSanitize) GTEST_SKIP() << "twice 500 steps of 273 points: too long under the sanitizers";
  const std::vector<std::pair<std::string, std::string>> loose{{"initial.e0", "0.9"}};
  auto collocated_sets = loose, staggered_sets = loose;
  collocated_sets.emplace_back(method + ".balance", "\"collocated\"");
  staggered_sets.emplace_back(method + ".balance", "\"staggered\"");
  const Curve collocated = run(method, collocated_sets), staggered = run(method, staggered_sets);
  ASSERT_EQ(staggered.q.size(), collocated.q.size());
  const auto [dq, dv] = apart(staggered, collocated);
  std::printf("%s, loose sand on the regular lattice to eps1 = 0.1: the staggered balance's q within %.2e of the "
              "collocated one's, eps_v within %.2e\n", method.c_str(), dq, dv);
  EXPECT_LT(dq, 1e-5);
  EXPECT_LT(dv, 1e-7);
}

TEST(RegularLatticeTriaxial, SparcsStaggeredBalanceKeepsALooseSampleOnTheCollocatedCurve) {
  expect_the_collocated_curve_on_the_lattice("sparc");
}
TEST(RegularLatticeTriaxial, FpmsStaggeredBalanceKeepsALooseSampleOnTheCollocatedCurve) {
  expect_the_collocated_curve_on_the_lattice("fpm");
}

}  // namespace
}  // namespace mfsoil
