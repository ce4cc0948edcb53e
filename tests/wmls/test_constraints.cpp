// Boundary stencils with constraint rows (FPM's Dirichlet and Neumann points): the local fit satisfies
// its constraints exactly, whatever the data, and still reproduces polynomials when the prescribed
// values are consistent with them.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "wmls/stencil.hpp"

using namespace mfsoil::wmls;

namespace {

struct Neighbourhood {
  std::vector<Eigen::Vector3d> p;
  std::vector<PointIndex> nb;
  double h;
  PointIndex centre;
};

// A jittered 2D lattice on [0, 1]^2 with the centre on the left boundary x = 0 (moved back onto it).
Neighbourhood boundary_neighbourhood(int dim) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.25, 0.25);
  Neighbourhood s;
  const int n = dim == 2 ? 9 : 6;
  const double dx = 1.0 / (n - 1);
  for (int k = 0; k < (dim == 3 ? n : 1); ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        Eigen::Vector3d x(i * dx, j * dx, k * dx);
        for (int c = 0; c < dim; ++c) x[c] += u(rng) * dx;
        if (i == 0) x[0] = 0.0;
        if (i == 0 && j == n / 2 && k == (dim == 3 ? n / 2 : 0)) s.centre = static_cast<PointIndex>(s.p.size());
        s.p.push_back(x);
      }
  s.h = (dim == 2 ? 3.6 : 3.2) * dx;
  for (std::size_t j = 0; j < s.p.size(); ++j)
    if ((s.p[j] - s.p[static_cast<std::size_t>(s.centre)]).norm() < s.h) s.nb.push_back(static_cast<PointIndex>(j));
  return s;
}

double smooth(const Eigen::Vector3d& x) { return std::sin(2.0 * x[0] + 1.0) * std::exp(x[1]) + x[2] * x[2] * x[0]; }

TEST(ConstraintStencils, PrescribedNormalDerivativeHoldsExactlyForAnyData) {
  for (int dim : {2, 3}) {
    const Neighbourhood s = boundary_neighbourhood(dim);
    const Eigen::Vector3d n(-1.0, 0.0, 0.0);  // outward normal of x = 0
    const auto dn = DifferentialOperator::normal_derivative(n);
    StencilBuilder builder(MonomialBasis(dim, 2), {dn, DifferentialOperator::value(), DifferentialOperator::laplacian(dim)});
    const Constraint neumann{dn};
    const Stencil st = builder.build(s.p, s.centre, s.nb, s.h, std::span<const Constraint>(&neumann, 1));
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-10.0, 10.0);
    std::vector<double> f(s.p.size());
    for (double& v : f) v = u(rng);  // arbitrary data: the constraint must not care
    const std::vector<double> g{0.73};
    // Exact up to rounding: the fit is a = Q1 T^{-T} g + Q2 z and C Q2 = 0, so only the O(1) term survives;
    // 1e-12 is ~5000 eps on a value of order 1.
    EXPECT_NEAR(st.apply(0, f, g), 0.73, 1e-12) << dim << "D";
    EXPECT_LT(st.coefficients.row(0).cwiseAbs().maxCoeff(), 1e-12) << "the data must not enter the constraint";
  }
}

TEST(ConstraintStencils, PrescribedValueHoldsExactlyForAnyData) {
  const Neighbourhood s = boundary_neighbourhood(2);
  StencilBuilder builder(MonomialBasis(2, 2), {DifferentialOperator::value(), DifferentialOperator::first(0)});
  const Constraint dirichlet{DifferentialOperator::value()};
  const Stencil st = builder.build(s.p, s.centre, s.nb, s.h, std::span<const Constraint>(&dirichlet, 1));
  std::vector<double> f(s.p.size());
  for (std::size_t j = 0; j < f.size(); ++j) f[j] = smooth(s.p[j]) + 0.1 * std::cos(37.0 * static_cast<double>(j));
  const std::vector<double> g{-2.5};
  EXPECT_NEAR(st.apply(0, f, g), -2.5, 1e-12);  // as above: exact to a few thousand eps
}

TEST(ConstraintStencils, ValueAndNormalDerivativeTogetherBothHold) {
  const Neighbourhood s = boundary_neighbourhood(3);
  const auto dn = DifferentialOperator::normal_derivative(Eigen::Vector3d(-1.0, 0.0, 0.0));
  StencilBuilder builder(MonomialBasis(3, 2), {DifferentialOperator::value(), dn});
  const std::vector<Constraint> both{{DifferentialOperator::value()}, {dn}};
  const Stencil st = builder.build(s.p, s.centre, s.nb, s.h, both);
  std::vector<double> f(s.p.size());
  for (std::size_t j = 0; j < f.size(); ++j) f[j] = smooth(s.p[j]);
  const std::vector<double> g{1.25, -0.5};
  EXPECT_NEAR(st.apply(0, f, g), 1.25, 1e-12);
  EXPECT_NEAR(st.apply(1, f, g), -0.5, 1e-12);
}

// With g taken from the polynomial itself, the constrained fit is still exact for the basis degree:
// every derivative of a quadratic at the boundary point comes out to round-off.
TEST(ConstraintStencils, ConsistentConstraintKeepsPolynomialReproduction) {
  const Neighbourhood s = boundary_neighbourhood(2);
  const Eigen::Vector3d n = Eigen::Vector3d(-1.0, 0.4, 0.0).normalized();
  const auto dn = DifferentialOperator::normal_derivative(n);
  StencilBuilder builder(MonomialBasis(2, 2),
                         {DifferentialOperator::value(), DifferentialOperator::first(0), DifferentialOperator::first(1),
                          DifferentialOperator::second(0, 1), DifferentialOperator::laplacian(2)});
  const Constraint c{dn};
  const Stencil st = builder.build(s.p, s.centre, s.nb, s.h, std::span<const Constraint>(&c, 1));
  auto q = [](const Eigen::Vector3d& x) { return 0.5 - x[0] + 2 * x[1] + 0.7 * x[0] * x[0] - 1.1 * x[0] * x[1] + 0.3 * x[1] * x[1]; };
  const Eigen::Vector3d x = s.p[static_cast<std::size_t>(s.centre)];
  const double qx = -1 + 1.4 * x[0] - 1.1 * x[1], qy = 2 - 1.1 * x[0] + 0.6 * x[1];
  std::vector<double> f(s.p.size());
  for (std::size_t j = 0; j < f.size(); ++j) f[j] = q(s.p[j]);
  const std::vector<double> g{n[0] * qx + n[1] * qy};
  // Rounding relative to O(1..10) derivatives on a stencil of condition < 1e3: 1e-10 absolute.
  EXPECT_NEAR(st.apply(0, f, g), q(x), 1e-10);
  EXPECT_NEAR(st.apply(1, f, g), qx, 1e-10);
  EXPECT_NEAR(st.apply(2, f, g), qy, 1e-10);
  EXPECT_NEAR(st.apply(3, f, g), -1.1, 1e-10);
  EXPECT_NEAR(st.apply(4, f, g), 2.0, 1e-10);
  EXPECT_LT(st.condition, 1e3);
}

// A value and a normal-derivative row differ in length by 1/h; the builder scales them, so the same
// neighbourhood shrunk by 1e-6 (h ~ 4e-7: a fine cloud in small units) is accepted with the same
// condition and both constraints still hold exactly. Unscaled, T's condition would be ~1/h = 2.5e6 times
// larger. Tolerances as above, relative to g (the normal derivative g is O(1/h) here).
TEST(ConstraintStencils, ValueAndNormalDerivativeRowsAreScaleInvariant) {
  Neighbourhood s = boundary_neighbourhood(2);
  const auto dn = DifferentialOperator::normal_derivative(Eigen::Vector3d(-1.0, 0.0, 0.0));
  StencilBuilder builder(MonomialBasis(2, 2), {DifferentialOperator::value(), dn});
  const std::vector<Constraint> both{{DifferentialOperator::value()}, {dn}};
  const Stencil large = builder.build(s.p, s.centre, s.nb, s.h, both);
  for (Eigen::Vector3d& x : s.p) x *= 1e-6;
  const Stencil small = builder.build(s.p, s.centre, s.nb, 1e-6 * s.h, both);
  EXPECT_NEAR(small.condition / large.condition, 1.0, 1e-6);
  std::vector<double> f(s.p.size());
  for (std::size_t j = 0; j < f.size(); ++j) f[j] = std::cos(3.0 * static_cast<double>(j));
  const std::vector<double> g{0.4, 2.0e6};
  EXPECT_NEAR(small.apply(0, f, g), 0.4, 1e-12);
  EXPECT_NEAR(small.apply(1, f, g) / 2.0e6, 1.0, 1e-12);
}

TEST(ConstraintStencils, ZeroConstraintIsRejectedNamingIt) {
  const Neighbourhood s = boundary_neighbourhood(2);
  StencilBuilder builder(MonomialBasis(2, 2), {DifferentialOperator::value()});
  const Constraint zero{DifferentialOperator::normal_derivative(Eigen::Vector3d::Zero())};
  try {
    builder.build(s.p, s.centre, s.nb, s.h, std::span<const Constraint>(&zero, 1));
    FAIL() << "a zero constraint row was accepted";
  } catch (const StencilError& e) {
    EXPECT_NE(std::string(e.what()).find("normal derivative"), std::string::npos) << e.what();
  }
}

TEST(ConstraintStencils, DependentConstraintsAreRejected) {
  const Neighbourhood s = boundary_neighbourhood(2);
  StencilBuilder builder(MonomialBasis(2, 2), {DifferentialOperator::value()});
  const std::vector<Constraint> twice{{DifferentialOperator::value()}, {DifferentialOperator::value()}};
  EXPECT_THROW(builder.build(s.p, s.centre, s.nb, s.h, twice), StencilError);
}

}  // namespace
