// The study behind wmls::FitSettings::condition_bound (docs/wmls.md, Sect. 7): the error of the gradient
// stencils against their condition number on irregular clouds, degree 1 to 3, with and without growing
// the ill-conditioned stencils to a bound. Prints the table of docs/wmls.md:
//   build-wmls/tests/wmls/test_wmls --gtest_filter='ConditionStudy.*'
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "cloud/blue_noise.hpp"
#include "cloud/generators.hpp"
#include "cloud/neighbour_search.hpp"
#include "wmls/fit_settings.hpp"

namespace mfsoil {
namespace {

// A smooth field with a few wavelengths over the 0.1 m sample, and its gradient.
double field(const Eigen::Vector3d& x) { return std::sin(20 * x[0] + 0.4) * std::cos(15 * x[1] - 0.2) * std::exp(8 * x[2]); }
Eigen::Vector3d gradient(const Eigen::Vector3d& x) {
  const double s = std::sin(20 * x[0] + 0.4), c = std::cos(20 * x[0] + 0.4), e = std::exp(8 * x[2]);
  return {20 * c * std::cos(15 * x[1] - 0.2) * e, -15 * s * std::sin(15 * x[1] - 0.2) * e, 8 * field(x)};
}
const double kGradientScale = 20 * std::exp(0.4);  // the largest |df/dx| on the sample

struct Row {
  double condition_p99 = 0, condition_max = 0, error_rms = 0, error_p99 = 0, error_max = 0, neighbours = 0;
  std::size_t grown = 0, points = 0;
};

// Triaxial clouds of 1045-1060 points: the lattice jittered by 0.35 (two seeds) and blue noise.
const std::vector<cloud::PointCloud>& clouds() {
  static const std::vector<cloud::PointCloud> all = [] {
    std::vector<cloud::PointCloud> c;
    for (const std::uint64_t seed : {1, 2}) {
      cloud::CylinderSpec s;
      s.spacing = 0.01;
      s.jitter = 0.35;
      s.seed = seed;
      c.push_back(cloud::make_cylinder(s));
    }
    c.push_back(cloud::make_blue_noise(cloud::SampleShape::cylinder(0.1, 0.1), {0.01, 1, 2.5}));
    return c;
  }();
  return all;
}

Row study(int degree, int neighbours, double bound) {
  wmls::FitSettings fit;
  fit.degree = degree;
  wmls::StencilBuilder builder =
      fit.builder({wmls::DifferentialOperator::first(0), wmls::DifferentialOperator::first(1), wmls::DifferentialOperator::first(2)});
  std::vector<double> error, condition;
  Row row;
  for (const cloud::PointCloud& c : clouds()) {
    const std::span<const Eigen::Vector3d> x(c.position);
    const cloud::NeighbourSearch search(x);
    const std::vector<double> h0 = cloud::adapt_smoothing_length(search, x, 0.0, neighbours);
    std::vector<double> h = h0;
    const auto stencils = cloud::build_all_stencils(search, x, h, builder, 1.25, 4, bound);
    std::vector<double> f(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) f[i] = field(x[i]);
    for (std::size_t i = 0; i < c.size(); ++i) {
      const wmls::Stencil& s = stencils[i];
      const Eigen::Vector3d g(s.apply(0, f), s.apply(1, f), s.apply(2, f));
      error.push_back((g - gradient(x[i])).norm() / kGradientScale);
      condition.push_back(s.condition);
      row.grown += h[i] > h0[i];
      row.neighbours += s.size();
    }
  }
  std::sort(error.begin(), error.end());
  std::sort(condition.begin(), condition.end());
  const auto p99 = [](const std::vector<double>& v) { return v[static_cast<std::size_t>(0.99 * static_cast<double>(v.size() - 1))]; };
  row.points = error.size();
  row.condition_p99 = p99(condition);
  row.condition_max = condition.back();
  row.error_p99 = p99(error);
  row.error_max = error.back();
  for (const double e : error) row.error_rms += e * e;
  row.error_rms = std::sqrt(row.error_rms / static_cast<double>(error.size()));
  row.neighbours /= static_cast<double>(error.size());
  return row;
}

TEST(ConditionStudy, GrowingToTheBoundHelpsWhereTheConditionIsHighAndCostsNothingElsewhere) {
  constexpr double none = std::numeric_limits<double>::infinity();
  const double bound = wmls::FitSettings{}.condition_bound;
  std::map<std::tuple<int, int, double>, Row> rows;
  std::printf("| degree | neighbours | bound | kappa p99 | kappa max | gradient error rms | p99 | max | grown | mean neighbours |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (int p = 1; p <= 3; ++p)
    for (const int n : {20, 30, 60})
      for (const double b : {none, 1e4, 3e3, 1e3}) {
        const Row r = study(p, n, b);
        rows[{p, n, b}] = r;
        std::printf("| %d | %d | %s | %.2g | %.2g | %.2e | %.2e | %.2e | %zu of %zu | %.1f |\n", p, n,
                    std::isinf(b) ? "none" : fmt::format("{:.0e}", b).c_str(), r.condition_p99, r.condition_max, r.error_rms,
                    r.error_p99, r.error_max, r.grown, r.points, r.neighbours);
      }
  // The error follows kappa: degree 3 on the default 30 neighbours, grown to 3e3, halves its largest
  // error and cuts the p99 by a third, to about what 60 neighbours everywhere give.
  const Row& plain = rows[{3, 30, none}];
  const Row& accurate = rows[{3, 30, 3e3}];
  const Row& wide = rows[{3, 60, none}];
  const Row& tight = rows[{3, 30, 1e3}];
  EXPECT_LT(accurate.error_max, 0.5 * plain.error_max);
  EXPECT_LT(accurate.error_p99, 0.67 * plain.error_p99);
  EXPECT_LT(accurate.error_max, 1.2 * wide.error_max);
  // A tighter bound (1e3) grows most stencils and the larger supports cost accuracy: no better.
  EXPECT_GT(tight.error_rms, accurate.error_rms);
  EXPECT_GT(tight.grown, 2 * accurate.grown);
  // With the chosen bound (1e4, chosen for SPARC's sake: docs/wmls.md) degree 3 on irregular clouds grows
  // only its worst stencils, caps kappa and is no less accurate than without it.
  const Row& chosen = rows[{3, 30, bound}];
  EXPECT_LE(chosen.condition_max, bound);
  EXPECT_GT(chosen.grown, 0u);
  EXPECT_LT(chosen.grown, chosen.points / 100);
  EXPECT_LE(chosen.error_max, plain.error_max);
  const Row& few = rows[{3, 20, none}];
  const Row& few_grown = rows[{3, 20, bound}];
  EXPECT_LT(few_grown.error_max, 0.25 * few.error_max);
  // Degrees 1 and 2 with 30 or more neighbours never reach it: nothing grows.
  for (int p = 1; p <= 2; ++p)
    for (const int n : {30, 60}) {
      const Row& r = rows[{p, n, bound}];
      EXPECT_EQ(r.grown, 0u) << p << " " << n;
    }
}

}  // namespace
}  // namespace mfsoil
