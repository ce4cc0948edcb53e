// wmls::correct_boundary_gradient: the boundary gradient stencil that sees its own point stays exact for
// the basis's polynomials, adds beta n (f_i - fit(x_i)) / h and nothing else, and beta = 0 changes nothing.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <random>
#include <vector>

#include "wmls/boundary_correction.hpp"
#include "wmls/stencil.hpp"

using namespace mfsoil::wmls;

namespace {

struct OneSided {
  std::vector<Eigen::Vector3d> x;
  std::vector<PointIndex> neighbours;
  PointIndex centre = -1;
  double h = 0.0;
};

// A jittered 7^3 lattice on [0, 1]^3 and its point in the middle of the face z = 0 (not jittered off it),
// whose neighbourhood within h = 0.45 is one-sided.
OneSided face_point() {
  OneSided s;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  const double dx = 1.0 / 6;
  for (int k = 0; k < 7; ++k)
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 7; ++i) {
        Eigen::Vector3d p(i * dx + u(rng) * dx, j * dx + u(rng) * dx, k == 0 ? 0.0 : k * dx + u(rng) * dx);
        if (i == 3 && j == 3 && k == 0) p = Eigen::Vector3d(0.5, 0.5, 0.0), s.centre = static_cast<PointIndex>(s.x.size());
        s.x.push_back(p);
      }
  s.h = 0.45;
  for (std::size_t q = 0; q < s.x.size(); ++q)
    if ((s.x[q] - s.x[static_cast<std::size_t>(s.centre)]).norm() < s.h) s.neighbours.push_back(static_cast<PointIndex>(q));
  return s;
}

Stencil gradient_and_value(const OneSided& s) {
  StencilBuilder builder(MonomialBasis(3, 2), {DifferentialOperator::first(0), DifferentialOperator::first(1),
                                               DifferentialOperator::first(2), DifferentialOperator::value()});
  return builder.build(s.x, s.centre, s.neighbours, s.h);
}

constexpr std::array<int, 3> kGradient{0, 1, 2};
constexpr int kValue = 3;

TEST(BoundaryCorrection, KeepsQuadraticsExactAndAddsTheFitsMisfitAlongTheNormal) {
  const OneSided s = face_point();
  const Stencil plain = gradient_and_value(s);
  Stencil corrected = plain;
  const Eigen::Vector3d n(0, 0, -1);
  const double beta = 10.0;
  correct_boundary_gradient(corrected, s.centre, n, s.h, beta, kGradient, kValue);

  // A quadratic: the fit reproduces it, so the correction adds nothing and the gradient stays exact.
  const auto f = [](const Eigen::Vector3d& p) { return 1 + 2 * p[0] - p[1] + 3 * p[2] + p[0] * p[2] - 2 * p[1] * p[1]; };
  std::vector<double> values;
  for (const auto& p : s.x) values.push_back(f(p));
  const Eigen::Vector3d& c = s.x[static_cast<std::size_t>(s.centre)];
  const Eigen::Vector3d exact(2 + c[2], -1 - 4 * c[1], 3 + c[0]);
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(corrected.apply(d, values), exact[d], 1e-10) << d;

  // Every coefficient: the normal derivative gains beta n (delta_ij - value_j) / h, the value row none.
  int own = -1;
  for (int j = 0; j < plain.size(); ++j)
    if (plain.neighbours[static_cast<std::size_t>(j)] == s.centre) own = j;
  ASSERT_GE(own, 0);
  for (int j = 0; j < plain.size(); ++j) {
    const double misfit = (j == own ? 1.0 : 0.0) - plain.coefficients(kValue, j);
    for (int d = 0; d < 3; ++d)
      EXPECT_NEAR(corrected.coefficients(d, j), plain.coefficients(d, j) + beta * n[d] * misfit / s.h, 1e-12) << d << " " << j;
    EXPECT_EQ(corrected.coefficients(kValue, j), plain.coefficients(kValue, j));
  }
  // What it is for: the normal derivative sees a motion of the point alone more strongly (here 6.4
  // against 2.2 of the plain stencil, with the fit keeping 0.81 of the point's own value).
  EXPECT_GT(std::abs(corrected.coefficients(2, own)), 2 * std::abs(plain.coefficients(2, own)));

  Stencil untouched = plain;
  correct_boundary_gradient(untouched, s.centre, n, s.h, 0.0, kGradient, kValue);
  EXPECT_EQ(untouched.coefficients, plain.coefficients);
}

}  // namespace
