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
#include <vector>

#include "../sample_profile.hpp"
#include "../sanitizer_scale.hpp"

namespace mfsoil {
namespace {

struct Curve {
  std::vector<double> q, eps_v;
  double deviation = 0;  // largest |v - affine fit of v| over the points and the steps, over max |v|
};

// The velocity's misfit against its least-squares affine field, relative to the largest velocity.
double affine_misfit(const cloud::PointCloud& c) {
  const auto n = static_cast<Eigen::Index>(c.size());
  Eigen::MatrixXd a(n, 4), v(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    a.row(i) << c.position[static_cast<std::size_t>(i)].transpose(), 1.0;
    v.row(i) = c.velocity[static_cast<std::size_t>(i)].transpose();
  }
  const double largest = v.cwiseAbs().maxCoeff();
  if (!(largest > 0)) return 0;
  const Eigen::MatrixXd fit = a * a.colPivHouseholderQr().solve(v);
  return (v - fit).cwiseAbs().maxCoeff() / largest;
}

Curve run(const std::string& method, const std::string& jitter, const std::string& seed) {
  // Dense sand (the example's e0 = 0.67), 50 steps; under the sanitizers 5 steps of 1e-3.
  const std::string eps1_max = test::plain_or_sanitize<const char*>("0.01", "0.005");
  const std::string increment = test::plain_or_sanitize<const char*>("2e-4", "1e-3");
  Curve curve;
  const scenario::RunResult r = test_support::run_example_in_process(
      method, "triaxial.toml",
      {{"geometry.jitter", jitter}, {"geometry.seed", seed}, {"loading.eps1_max", eps1_max},
       {"time.strain_increment", increment}},
      [&](const scenario::Simulation& s) {
        curve.q.push_back(s.measurement().q);
        curve.eps_v.push_back(s.measurement().eps_v);
        if (s.state().step > 0) curve.deviation = std::max(curve.deviation, affine_misfit(s.cloud()));
      });
  EXPECT_EQ(r.status, scenario::RunStatus::complete) << method << " jitter " << jitter << " seed " << seed << ": "
                                                     << r.message;
  return curve;
}

// Measured (plain build, 50 steps of 2e-4 to eps1 = 0.01, seeds 1 and 2, either method): q on the
// jittered clouds equals the regular cloud's to 1.3e-7 relative, eps_v to 1.5e-11, and the velocity
// stays within 6.9e-7 of its affine fit (relative to the largest velocity); under the sanitizers' 5
// steps of 1e-3: 5.2e-9, 3.0e-12 and 1.9e-8. The bars, 1e-5 in q, 1e-7 in eps_v and 1e-4 for the
// field, are far from both and catch a spatial error of the boundary data: membrane normals tilted off
// the radial direction by at most 0.0035 rad (the jitter's axial draw times 0.01) put q 3e-3 off the
// regular cloud's and the field 0.13 off its affine fit with seed 1, and stop both methods at step 17
// with seed 2. The runs must also take the same steps (no step halved).
void expect_the_regular_clouds_curve(const std::string& method) {
  const Curve regular = run(method, "0", "1");
  ASSERT_GT(regular.q.size(), 2u);
  for (const std::string seed : {"1", "2"}) {
    const Curve jittered = run(method, "0.35", seed);
    ASSERT_EQ(jittered.q.size(), regular.q.size()) << seed;
    double dq = 0, dv = 0;
    for (std::size_t k = 1; k < regular.q.size(); ++k) {
      dq = std::max(dq, std::abs(jittered.q[k] / regular.q[k] - 1.0));
      dv = std::max(dv, std::abs(jittered.eps_v[k] - regular.eps_v[k]));
    }
    std::printf("%s, jitter 0.35, seed %s: q within %.2e of the regular cloud's, eps_v within %.2e, velocity off "
                "its affine field by at most %.2e of the largest\n",
                method.c_str(), seed.c_str(), dq, dv, jittered.deviation);
    EXPECT_LT(dq, 1e-5) << seed;
    EXPECT_LT(dv, 1e-7) << seed;
    EXPECT_LT(jittered.deviation, 1e-4) << seed;
  }
}

TEST(JitteredTriaxial, SparcGivesTheRegularCloudsCurveBetweenSmoothPlates) { expect_the_regular_clouds_curve("sparc"); }
TEST(JitteredTriaxial, FpmGivesTheRegularCloudsCurveBetweenSmoothPlates) { expect_the_regular_clouds_curve("fpm"); }

}  // namespace
}  // namespace mfsoil
