// Between rough plates the membrane barrels smoothly, without the layer-by-layer zig-zag that the
// boundary points' one-sided gradient stencils let through (docs/wmls.md, Sect. 6a), with SPARC and FPM.
#include <gtest/gtest.h>

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "../sample_profile.hpp"
#include "scenario/measurement.hpp"

namespace mfsoil {
namespace {

// The shipped example's sample (273 points in 7 layers, dense sand, e0 = 0.67) between rough plates,
// to eps1 = 0.045 at the example's increment, 2e-4 (225 steps). The zig-zag: the RMS of the 5 inner
// layers' mean membrane radius about their least-squares quadratic in x1, over the bulge (the largest
// inner layer's radius minus R0); a smooth barrel leaves the fit's own error, a zig-zag of the layers
// its amplitude. The inner layers: all but the two on the plates, whose rim the plates hold at R0. The
// bulge is the largest layer's, not the inner layers' mean, which the zig-zag's inward layers lower.
// Measured, SPARC and FPM alike to three digits: 0.168 (radii 1.033, 1.021, 1.037, 1.021, 1.033 R0);
// with wmls.boundary_correction = 0, 0.316 (1.034, 1.009, 1.036, 1.009, 1.034), which fails. The bar,
// a quarter of the bulge, lies between the two. The zig-zag grows with the number of steps to the same
// strain (docs/wmls.md, Sect. 6a: 0.213 at 1e-4 per step, 0.042 at 1e-3), so a coarser increment would
// pass without the correction too (0.077 at 1e-3): the run has the example's increment. The void ratio
// on the axis is printed, not held: its mid-height layer's jump is halved by the correction, not gone
// (0.691 against 0.677 beside it; 0.683 against 0.656 at beta = 0), and a dilating middle is no error.
void expect_a_smooth_barrel(const std::string& method) {
#ifdef MFSOIL_SANITIZE
  // No cheaper run could fail (above), and this one would take 10 to 20 minutes there.
  GTEST_SKIP() << "225 steps of 273 points: too long under the sanitizers, and no shorter run can fail";
#endif
  cloud::PointCloud initial;
  std::vector<test_support::Layer> layers;
  const scenario::RunResult r = test_support::run_example_in_process(
      method, "triaxial.toml", {{"loading.plates", "rough"}, {"loading.eps1_max", "0.045"}},
      [&](const scenario::Simulation& s) {
        if (s.state().step == 0) initial = s.cloud();
        layers = test_support::layers(initial, s.cloud());
      });
  ASSERT_EQ(r.status, scenario::RunStatus::complete) << r.message;
  ASSERT_EQ(layers.size(), 7u);
  const double zig_zag = test_support::zig_zag(layers, 0.05);
  std::printf("%s, rough plates, 273 points, eps1 = 0.045: layer radii / R0", method.c_str());
  for (const auto& l : layers) std::printf(" %.4f", l.radius / 0.05);
  std::printf(", zig-zag %.3f of the bulge; void ratio on the axis", zig_zag);
  for (const auto& l : layers) std::printf(" %.4f", l.axis_void_ratio);
  std::printf("\n");
  EXPECT_LT(zig_zag, 0.25);
}

// The same run with the staggered balance, measured as the summary does (scenario::barrel_profile: the
// largest distance of an inner layer's mean radius from the quadratic through the inner layers, over the
// bulge): SPARC and FPM 0.103 (0.059 while an edge to a rough plate point took that point's trace into
// its mean, and the sample locked; 0.081 before an edge's trace was its ends'); the collocated balance
// gives 0.272 on this measure (SPARC), above the bar of a quarter of the bulge.
void expect_a_quadratic_barrel_with_the_staggered_balance(const std::string& method) {
#ifdef MFSOIL_SANITIZE
  GTEST_SKIP() << "225 steps of 273 points: too long under the sanitizers";
#endif
  std::optional<scenario::BarrelProfile> barrel;
  const scenario::RunResult r = test_support::run_example_in_process(
      method, "triaxial.toml",
      {{"loading.plates", "rough"}, {"loading.eps1_max", "0.045"}, {method + ".balance", "\"staggered\""}},
      [&](const scenario::Simulation& s) { barrel = scenario::barrel_profile(s.cloud()); });
  ASSERT_EQ(r.status, scenario::RunStatus::complete) << r.message;
  ASSERT_TRUE(barrel && barrel->zig_zag);
  std::printf("%s, staggered balance, rough plates, eps1 = 0.045: %zu layers, residual %.3g m of a bulge of %.3g m: %.3f\n",
              method.c_str(), barrel->layers.size(), barrel->residual, barrel->bulge, *barrel->zig_zag);
  EXPECT_LT(*barrel->zig_zag, 0.25);
}

TEST(RoughPlatesBarrel, WithSparcTheMembraneLayersFollowASmoothProfile) { expect_a_smooth_barrel("sparc"); }
TEST(RoughPlatesBarrel, WithSparcsStaggeredBalanceTheInnerLayersFollowTheirQuadratic) {
  expect_a_quadratic_barrel_with_the_staggered_balance("sparc");
}
TEST(RoughPlatesBarrel, WithFpmTheMembraneLayersFollowASmoothProfile) { expect_a_smooth_barrel("fpm"); }
TEST(RoughPlatesBarrel, WithFpmsStaggeredBalanceTheInnerLayersFollowTheirQuadratic) {
  expect_a_quadratic_barrel_with_the_staggered_balance("fpm");
}

}  // namespace
}  // namespace mfsoil
