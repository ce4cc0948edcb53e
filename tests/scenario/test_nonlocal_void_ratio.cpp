// The nonlocal void ratio of scenario/nonlocal_void_ratio.hpp: the Gaussian average itself, the offset
// MaterialStates hands the law, and that FPM and SPARC hand the law the same corrected void ratio.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "../general_state.hpp"
#include "../sample_profile.hpp"
#include "../sanitizer_scale.hpp"
#include "cloud/generators.hpp"
#include "fpm/fpm.hpp"
#include "material/barodesy.hpp"
#include "scenario/material_fields.hpp"
#include "scenario/measurement.hpp"
#include "scenario/nonlocal_void_ratio.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil {
namespace {

using scenario::nonlocal_void_ratio;

cloud::PointCloud jittered_cube(double spacing, double jitter) {
  cloud::CuboidSpec spec;
  spec.spacing = spacing;
  spec.jitter = jitter;
  return cloud::make_cuboid(spec);
}

// A uniform void ratio is kept to the last bit on an irregular cloud with unequal volumes, at the
// boundary as inside: the average is written as e_i plus a weighted mean of differences that are all 0.
// (As the plain ratio sum w V e / sum w V it is off by rounding, a few 1e-16.)
TEST(NonlocalVoidRatio, AUniformFieldIsKeptExactly) {
  const cloud::PointCloud c = jittered_cube(0.01, 0.3);
  std::vector<double> volume(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) volume[i] = 1e-6 * (1.0 + 0.5 * std::sin(17.0 * double(i)));
  for (const double e : {0.67, 0.8123456789}) {
    const std::vector<double> uniform(c.size(), e);
    for (const double length : {0.005, 0.02})
      for (const double e_nl : nonlocal_void_ratio(c.position, uniform, volume, length)) ASSERT_EQ(e_nl, e);
  }
}

// Two points: e_nl,1 = (V1 e1 + w V2 e2) / (V1 + w V2) with w = exp(-(d/l)^2); a third point beyond the
// cut-off 3 l counts for nothing.
TEST(NonlocalVoidRatio, TwoPointsAverageWithTheGaussianWeightAndTheCutOff) {
  const double l = 0.01, d = 0.012;
  const std::vector<Vector3> x{Vector3(0, 0, 0), Vector3(d, 0, 0), Vector3(-3.01 * l, 0, 0)};
  const std::vector<double> e{0.6, 0.8, 5.0}, v{2e-6, 1e-6, 1e-6};
  const std::vector<double> e_nl = nonlocal_void_ratio(x, e, v, l);
  const double w = std::exp(-(d / l) * (d / l));
  EXPECT_NEAR(e_nl[0], (v[0] * e[0] + w * v[1] * e[1]) / (v[0] + w * v[1]), 1e-15);
  EXPECT_NEAR(e_nl[1], (w * v[0] * e[0] + v[1] * e[1]) / (w * v[0] + v[1]), 1e-15);
  EXPECT_EQ(e_nl[2], e[2]);  // alone within its cut-off
}

// Inside a regular lattice, farther than the cut-off from the boundary, the neighbourhood is symmetric
// and the average of a linear field is the field itself (to rounding); the average of a step smears it
// over a few lengths, and a longer length smears it farther.
TEST(NonlocalVoidRatio, ALinearFieldIsKeptInsideAndAStepIsSmearedOverTheLength) {
  const cloud::PointCloud c = jittered_cube(0.004, 0.0);
  const std::vector<double> volume(c.size(), 0.004 * 0.004 * 0.004);
  std::vector<double> linear(c.size()), step(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vector3& x = c.position[i];
    linear[i] = 0.7 + 0.5 * (x[0] - 0.05) - 0.3 * (x[1] - 0.05) + 0.2 * (x[2] - 0.05);
    step[i] = x[0] < 0.05 ? 0.6 : 0.8;
  }
  const double l = 0.006;
  const std::vector<double> smooth = nonlocal_void_ratio(c.position, linear, volume, l);
  int inside = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vector3& x = c.position[i];
    if ((x.array() - 3 * l).minCoeff() < 1e-12 || (x.array() - (0.1 - 3 * l)).maxCoeff() > -1e-12) continue;
    ++inside;
    EXPECT_NEAR(smooth[i], linear[i], 1e-13) << i;
  }
  EXPECT_GT(inside, 100);
  // The step across x1 = 0.05: the two layers beside it (x1 = 0.048 and 0.052, symmetric about the
  // plane, as the whole lattice is) average to halfway, the farther ones tend to their side's value.
  const auto profile = [&](double length) {
    const std::vector<double> s = nonlocal_void_ratio(c.position, step, volume, length);
    std::map<long, double> by_x1;  // along the lattice's column x2 = x3 = 0.048, by layer x1 / 0.004
    for (std::size_t i = 0; i < c.size(); ++i)
      if (std::abs(c.position[i][1] - 0.048) < 1e-9 && std::abs(c.position[i][2] - 0.048) < 1e-9)
        by_x1[std::lround(c.position[i][0] / 0.004)] = s[i];
    return by_x1;
  };
  const auto short_l = profile(0.0045), long_l = profile(0.012);
  ASSERT_TRUE(short_l.count(12) && short_l.count(13)) << "the lattice is not where the test expects it";
  EXPECT_NEAR(short_l.at(12) + short_l.at(13), 1.4, 1e-12);
  EXPECT_GT(short_l.at(12), 0.6);
  // At x1 = 0.028, 0.024 m from the other side's nearest layer: settled for l = 0.0045 (beyond its
  // cut-off), not for l = 0.012. (The lengths are no divisors of the spacing: a layer exactly at the
  // cut-off would count on one side and not on the other by rounding, 1.5e-5 of the step.)
  EXPECT_LT(short_l.at(7) - 0.6, 1e-6);
  EXPECT_GT(long_l.at(7) - 0.6, 1e-4);
}

// MaterialStates hands the law e itself without the field e_nl (the local law, bit for bit), and e +
// (e_nl - e) at the gathering with it, the offset frozen while e changes within the step.
TEST(NonlocalVoidRatio, MaterialStatesHandTheLawTheFrozenOffset) {
  const Barodesy law(BarodesyParameters::hostun());
  auto s = test_support::general_state(0.025, scenario::Plates::smooth);
  cloud::PointCloud& c = s.cloud;
  for (std::size_t i = 0; i < c.size(); ++i) c.void_ratio[i] = 0.6 + 0.001 * double(i % 7);
  const scenario::MaterialStates local(law, c);
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_EQ(local.law_void_ratio(i, c.void_ratio[i]), c.void_ratio[i]);
    EXPECT_EQ(local.law_void_ratio(i, 0.1234567), 0.1234567);
  }
  auto& e_nl = c.add_scalar_field(scenario::kNonlocalVoidRatio);
  for (std::size_t i = 0; i < c.size(); ++i) e_nl[i] = c.void_ratio[i] + 0.03 * std::cos(double(i));
  const scenario::MaterialStates nonlocal(law, c);
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_NEAR(nonlocal.law_void_ratio(i, c.void_ratio[i]), e_nl[i], 1e-15);
    EXPECT_NEAR(nonlocal.law_void_ratio(i, c.void_ratio[i] + 0.01), e_nl[i] + 0.01, 1e-15);
  }
}

// The field of the cloud: from the positions, void ratios and solid_volume (1 + e); length 0 removes it.
TEST(NonlocalVoidRatio, TheCloudsFieldUsesThePointsVolumesAndLengthZeroRemovesIt) {
  cloud::PointCloud c = jittered_cube(0.02, 0.2);
  auto& vs = c.add_scalar_field(scenario::kSolidVolume);
  std::vector<double> volume(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    c.void_ratio[i] = 0.6 + 0.2 * c.position[i][0] / 0.1;
    vs[i] = 8e-6 * (1.0 + 0.3 * std::sin(double(i))) / (1.0 + c.void_ratio[i]);
    volume[i] = vs[i] * (1.0 + c.void_ratio[i]);
  }
  scenario::update_nonlocal_void_ratio(c, 0.03);
  ASSERT_TRUE(c.scalar_fields.count(scenario::kNonlocalVoidRatio));
  EXPECT_EQ(c.scalar_fields.at(scenario::kNonlocalVoidRatio), nonlocal_void_ratio(c.position, c.void_ratio, volume, 0.03));
  double sum = 0;
  for (const double v : volume) sum += v;
  EXPECT_NEAR(scenario::mean_spacing(c), std::cbrt(sum / double(c.size())), 1e-15);
  scenario::update_nonlocal_void_ratio(c, 0.0);
  EXPECT_FALSE(c.scalar_fields.count(scenario::kNonlocalVoidRatio));
}

// Barodesy that notes the void ratio of every evaluation by point: what a scheme hands the law.
class RecordingLaw : public Material {
 public:
  std::string name() const override { return "recording"; }
  Parameters parameters() const override { return inner_.parameters(); }
  std::optional<MaterialError> inadmissible(const Tensor& t, double e, std::span<const double> q) const override {
    return inner_.inadmissible(t, e, q);
  }
  mutable std::map<int, std::vector<double>> seen;  // point -1: evaluated without a point

 protected:
  Tensor rate(const Tensor& t, const Tensor& d, double e, const PointState& q) const override {
    seen[q.point].push_back(e);
    return inner_.stress_rate(t, d, e, q);
  }
  Jacobian6 tangent(const Tensor& t, const Tensor& d, double e, const PointState& q, Tensor* h) const override {
    seen[q.point].push_back(e);
    return inner_.stress_rate_tangent(t, d, e, q, h);
  }

 private:
  Barodesy inner_{BarodesyParameters::hostun()};
};

// Every evaluation of the law in a step of either method and either balance gets its void ratio through
// MaterialStates::law_void_ratio. Collocated: with e_nl 0.05 above the points' own e (which varies from
// point to point), SPARC hands the law e_nl (its e^n + the offset) and FPM e_nl plus the change of e to
// its predicted e^{n+1} under the iterate's or a checking stretching (measured: at most 2.3e-3 here, a
// step of 5e-4 in eps1). A call site that took the point's own e would be 0.05 off; the bar for FPM,
// 1e-2, lies between. Staggered: the edges' law sees the edge's own e plus its ends' mean offset; with
// e 0.67 and e_nl 0.72 at every point that is 0.72 at every edge and point (SPARC; FPM within its
// change of e as above). The staggered state has no variation of e: from the varying one SPARC's
// staggered Newton does not converge (it stalls at 0.09 kPa at a top rim point, a residual that scales
// with the step; the collocated one converges in 3 iterations), which runs from rest with a random
// field of e0 do not meet.
TEST(NonlocalVoidRatio, FpmAndSparcHandTheLawTheSameNonlocalVoidRatio) {
  for (const bool staggered : {false, true}) {
    auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
    test_support::moving_with_the_plate(s);
    cloud::PointCloud& c = s.cloud;
    auto& e_nl = c.add_scalar_field(scenario::kNonlocalVoidRatio);
    for (std::size_t i = 0; i < c.size(); ++i) {
      c.void_ratio[i] = staggered ? 0.67 : 0.67 + 0.02 * std::sin(40.0 * c.position[i][0]);
      e_nl[i] = c.void_ratio[i] + 0.05;
    }
    std::map<std::string, std::map<int, std::vector<double>>> seen;
    for (const std::string method : {"sparc", "fpm"}) {
      RecordingLaw law;
      std::unique_ptr<scenario::Scheme> scheme;
      if (method == "sparc") {
        sparc::SparcSettings settings;
        settings.staggered = staggered;
        scheme = std::make_unique<sparc::Sparc>(law, settings);
      } else {
        fpm::FpmSettings settings;
        settings.staggered = staggered;
        scheme = std::make_unique<fpm::Fpm>(law, settings);
      }
      scenario::StepReport report;
      test_support::stepped(s, *scheme, 0.5, report);
      seen[method] = law.seen;
    }
    for (const auto& [method, by_point] : seen) {
      const std::string what = method + (staggered ? ", staggered" : ", collocated");
      EXPECT_FALSE(by_point.count(-1)) << what << " evaluated the law without a point";
      // Collocated, every point's law is called; staggered, an edge names its first end.
      if (!staggered) {
        ASSERT_EQ(by_point.size(), c.size()) << what;
      }
      ASSERT_FALSE(by_point.empty()) << what;
      double largest = 0;
      for (const auto& [point, es] : by_point)
        for (const double e : es) largest = std::max(largest, std::abs(e - e_nl[static_cast<std::size_t>(point)]));
      std::printf("%s: the law's e within %.2e of e_nl\n", what.c_str(), largest);
      EXPECT_LT(largest, method == "sparc" ? 1e-15 : 1e-2) << what;
    }
  }
}

// q at the steps of a lubricated FPM run of examples/triaxial.toml (dense sand, e0 = 0.67) with a random
// field of e0 (std 0.03, correlation length 20 mm, the same field on every cloud), 1e-3 in eps1 a step,
// up to eps1_max, on the cloud of `spacing` with the regularisation length `length`: eps1 -> q.
std::map<long, double> q_by_permille(double spacing, double length, double eps1_max, scenario::RunStatus& status) {
  std::map<long, double> q;
  const scenario::RunResult r = test_support::run_example_in_process(
      "fpm", "triaxial.toml",
      {{"geometry.spacing", std::to_string(spacing)}, {"initial.e0_field.std", "0.03"},
       {"initial.e0_field.correlation_length", "0.02"}, {"time.strain_increment", "1e-3"},
       {"loading.eps1_max", std::to_string(eps1_max)}, {"regularisation.length", std::to_string(length)}},
      [&](const scenario::Simulation& s) { q[std::lround(1e3 * s.measurement().eps1)] = s.measurement().q; });
  status = r.status;
  return q;
}

// The convergence that the length is for, on two small clouds (100 and 273 points, spacings 25 and 16.7
// mm) with l = 30 mm fixed (the default, staggered balance). Without the length the 100-point sample
// localises early: its q peaks at 333.7 kPa at eps1 = 0.031, the 273-point one at 371.7 kPa at 0.037,
// and at eps1 = 0.05 they are 16.4 % apart (300.8 and 359.6 kPa). With it both peak at eps1 = 0.04
// (396.1 and 393.8 kPa) and at 0.05 they differ by 0.8 % (390.6 and 387.4 kPa). The bars: with the
// length at most 2 % apart (twice the measured 0.8 %, rounded up, for other platforms' rounding over a
// post-peak run), without it at least 8 % apart (half the measured 16.4 %): a length that did nothing
// or did not regularise would leave the 16 %. (With the collocated balance the local 100-point run
// failed at 0.036, a plate point in tension, 21 % below the 273-point one at 0.03.) Part of what the
// average cures here is the field itself: averaged over l, its point-to-point scatter, which the
// 100-point cloud samples coarsely, is smoothed on both clouds (docs/refinement.md, "Past the peak").
// About 50 s; the sanitizers' 20-30 times would take 20 min, so there it is left to the plain build (the
// averaging in a run is exercised there by the restart test of tests/app/test_run_regularisation.cpp).
TEST(NonlocalVoidRatio, PastThePeakTwoCloudsAgreeWithTheLengthAndNotWithout) {
  if (test::kSanitize) GTEST_SKIP() << "a 20-minute run under the sanitizers";
  scenario::RunStatus status{};
  const auto coarse = q_by_permille(0.025, 0.03, 0.05, status);
  ASSERT_EQ(status, scenario::RunStatus::complete);
  const auto fine = q_by_permille(0.0167, 0.03, 0.05, status);
  ASSERT_EQ(status, scenario::RunStatus::complete);
  const double nonlocal = std::abs(coarse.at(50) - fine.at(50)) / fine.at(50);
  // Past the peak: q has fallen from its largest on both clouds.
  for (const auto* q : {&coarse, &fine}) {
    double peak = 0;
    for (const auto& [eps, value] : *q) peak = std::max(peak, value);
    EXPECT_LT(q->at(50), peak - 3.0);
  }
  const auto coarse_local = q_by_permille(0.025, 0.0, 0.05, status);
  ASSERT_EQ(status, scenario::RunStatus::complete);
  const auto fine_local = q_by_permille(0.0167, 0.0, 0.05, status);
  ASSERT_EQ(status, scenario::RunStatus::complete);
  const double local = std::abs(coarse_local.at(50) - fine_local.at(50)) / fine_local.at(50);
  std::printf("q of 100 and 273 points at eps1 = 0.05: with l = 30 mm %.1f and %.1f kPa (%.1f %% apart); without, "
              "%.1f and %.1f kPa (%.1f %%)\n",
              coarse.at(50), fine.at(50), 100 * nonlocal, coarse_local.at(50), fine_local.at(50), 100 * local);
  EXPECT_LT(nonlocal, 0.02);
  EXPECT_GT(local, 0.08);
}

}  // namespace
}  // namespace mfsoil
