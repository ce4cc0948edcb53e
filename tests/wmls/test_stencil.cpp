// Properties of WMLS stencils (Sect. 4): exact reproduction of the basis polynomials, clear errors for
// bad neighbourhoods, a meaningful condition estimate, and the 1D example of Sect. 4.2 against the
// normal equations (4.2) solved independently.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "wmls/stencil.hpp"

using namespace mfsoil::wmls;

namespace {

// n^dim lattice points on [0, 1]^dim (unused coordinates 0), each moved by up to jitter * spacing per
// coordinate; boundary points are jittered too, so one-sided neighbourhoods are irregular as well.
std::vector<Eigen::Vector3d> lattice(int dim, int n, double jitter, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  const double dx = 1.0 / (n - 1);
  std::vector<Eigen::Vector3d> p;
  for (int k = 0; k < (dim > 2 ? n : 1); ++k)
    for (int j = 0; j < (dim > 1 ? n : 1); ++j)
      for (int i = 0; i < n; ++i) {
        Eigen::Vector3d x(i * dx, j * dx, k * dx);
        for (int c = 0; c < dim; ++c) x[c] += u(rng) * dx;
        p.push_back(x);
      }
  return p;
}

// Brute force: the smoothing length is 1.3 times the distance to the m-th nearest point (so that at
// least m points have positive weight), and the neighbours are all points within it.
std::vector<PointIndex> neighbours_of(const std::vector<Eigen::Vector3d>& p, std::size_t i, int m, double& h) {
  std::vector<double> d(p.size());
  for (std::size_t j = 0; j < p.size(); ++j) d[j] = (p[j] - p[i]).norm();
  std::vector<double> sorted = d;
  std::nth_element(sorted.begin(), sorted.begin() + (m - 1), sorted.end());
  h = 1.3 * sorted[static_cast<std::size_t>(m - 1)];
  std::vector<PointIndex> out;
  for (std::size_t j = 0; j < p.size(); ++j)
    if (d[j] < h) out.push_back(static_cast<PointIndex>(j));
  return out;
}

double power(double x, int k) {
  double v = 1.0;
  for (int i = 0; i < k; ++i) v *= x;
  return v;
}

// A random polynomial of total degree p in global coordinates (not centred at any point).
struct Polynomial {
  std::vector<Exponents> terms;
  std::vector<double> coefficients;

  double derivative(const Exponents& order, const Eigen::Vector3d& x) const {
    double s = 0.0;
    for (std::size_t t = 0; t < terms.size(); ++t) {
      double v = coefficients[t];
      for (int c = 0; c < 3; ++c) {
        const int e = terms[t][c], o = order[c];
        if (o > e) {
          v = 0.0;
          break;
        }
        for (int q = 0; q < o; ++q) v *= e - q;
        v *= power(x[c] + 0.3, e - o);  // shifted so that no point is the origin of the polynomial
      }
      s += v;
    }
    return s;
  }
};

Polynomial random_polynomial(const MonomialBasis& basis, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Polynomial f{basis.exponents(), {}};
  for (std::size_t t = 0; t < f.terms.size(); ++t) f.coefficients.push_back(u(rng));
  return f;
}

// Every derivative the basis can represent, plus the Laplacian.
std::vector<DifferentialOperator> all_derivatives(const MonomialBasis& basis) {
  std::vector<DifferentialOperator> ops;
  for (const Exponents& e : basis.exponents()) ops.push_back(DifferentialOperator::derivative(e));
  if (basis.degree() >= 2) ops.push_back(DifferentialOperator::laplacian(basis.dimension()));
  return ops;
}

double exact(const DifferentialOperator& op, const Polynomial& f, const Eigen::Vector3d& x) {
  double s = 0.0;
  for (const auto& t : op.terms) s += t.coefficient * f.derivative(t.order, x);
  return s;
}

struct ReproductionCase {
  int dim, degree;
  double jitter;
  WeightKind weight = WeightKind::truncated_gaussian;
};

class PolynomialReproduction : public ::testing::TestWithParam<ReproductionCase> {};

// A stencil of degree p is exact for every polynomial of degree <= p, so applying it to one gives every
// derivative to round-off, at interior and boundary points alike.
TEST_P(PolynomialReproduction, EveryDerivativeExactToRoundOffAtEveryPointIncludingBoundary) {
  const auto [dim, degree, jitter, weight] = GetParam();
  const MonomialBasis basis(dim, degree);
  const int n = dim == 1 ? 25 : (dim == 2 ? 11 : 7);
  const auto p = lattice(dim, n, jitter);
  const Polynomial f = random_polynomial(basis, 11u + static_cast<unsigned>(degree));
  std::vector<double> values(p.size());
  for (std::size_t j = 0; j < p.size(); ++j) values[j] = f.derivative({0, 0, 0}, p[j]);
  StencilBuilder builder(basis, all_derivatives(basis), {Weight{weight, 6.0}});
  for (std::size_t i = 0; i < p.size(); ++i) {
    // 2 D neighbours, more where a regular lattice leaves too few distinct planes for the degree (at a
    // face of the 3D lattice, z^4 needs five layers): the builder rightly refuses those.
    Stencil s;
    std::vector<PointIndex> nb;
    for (int m = 2 * basis.size();; m = m * 3 / 2) {
      double h = 0.0;
      nb = neighbours_of(p, i, std::min<int>(m, static_cast<int>(p.size())), h);
      try {
        s = builder.build(p, static_cast<PointIndex>(i), nb, h);
        break;
      } catch (const StencilError&) {
        ASSERT_LT(m, static_cast<int>(p.size())) << "no stencil at point " << i;
      }
    }
    // The rounding bound below holds only for a well-conditioned stencil; a bad one must not hide.
    ASSERT_LT(s.condition, 1e6) << "point " << i;
    for (int k = 0; k < static_cast<int>(builder.operators().size()); ++k) {
      double magnitude = 0.0;  // the size of the terms summed: rounding is relative to it
      for (int j = 0; j < s.size(); ++j) magnitude += std::abs(s.coefficients(k, j) * values[nb[j]]);
      // Rounding: each coefficient carries a relative error ~ condition * eps <= 1e6 * 2.2e-16, so the sum
      // errs by at most ~2e-10 * magnitude (degree 4 in 3D reaches condition ~1e5). 1e-9 * magnitude
      // leaves margin and is still 1e9 times smaller than the O(magnitude) error of a stencil that does
      // not reproduce the polynomial.
      const double tol = 1e-9 * magnitude;
      EXPECT_NEAR(s.apply(k, values), exact(builder.operators()[k], f, p[i]), tol)
          << builder.operators()[k].name << " at point " << i << " (" << p[i].transpose() << ")";
    }
  }
}

std::vector<ReproductionCase> reproduction_cases() {
  std::vector<ReproductionCase> cases;
  for (int dim = 1; dim <= 3; ++dim)
    for (int degree = 1; degree <= 4; ++degree)
      for (double jitter : {0.0, 0.3}) cases.push_back({dim, degree, jitter});
  // The reproduction does not depend on the weight's shape, only on its positivity inside h.
  for (int dim = 1; dim <= 3; ++dim)
    for (WeightKind w : {WeightKind::exponential, WeightKind::wendland_c2}) cases.push_back({dim, 3, 0.3, w});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(AllBases, PolynomialReproduction, ::testing::ValuesIn(reproduction_cases()),
                         [](const auto& param_info) {
                           const ReproductionCase& c = param_info.param;
                           return std::to_string(c.dim) + "D_degree" + std::to_string(c.degree) +
                                  (c.jitter > 0 ? "_jittered" : "_regular") +
                                  (c.weight == WeightKind::truncated_gaussian ? "" : "_" + std::string(name(c.weight)));
                         });

// The test above can fail: one degree more than the basis is not reproduced.
TEST(PolynomialReproduction, PolynomialAboveTheDegreeIsNotReproduced) {
  const auto p = lattice(2, 9, 0.2);
  StencilBuilder builder(MonomialBasis(2, 2), {DifferentialOperator::second(0, 0)});
  std::vector<double> cubic(p.size());
  for (std::size_t j = 0; j < p.size(); ++j) cubic[j] = power(p[j][0], 3);
  double h = 0.0;
  const auto nb = neighbours_of(p, 0, 12, h);  // a corner: one-sided, so the cubic term is felt
  const Stencil s = builder.build(p, 0, nb, h);
  EXPECT_GT(std::abs(s.apply(0, cubic) - 6.0 * p[0][0]), 1e-3);
}

TEST(StencilErrors, TooFewNeighboursNamesThePointAndTheCount) {
  const auto p = lattice(3, 4, 0.0);
  StencilBuilder builder(MonomialBasis(3, 2), {DifferentialOperator::value()});
  const std::vector<PointIndex> nb{5, 6, 9, 1, 4};
  try {
    builder.build(p, 5, nb, 2.0);
    FAIL() << "no error for 5 neighbours and 10 basis functions";
  } catch (const StencilError& e) {
    EXPECT_EQ(e.point(), 5);
    EXPECT_NE(std::string(e.what()).find("point 5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("needs at least 10"), std::string::npos) << e.what();
  }
}

TEST(StencilErrors, NeighboursBeyondTheSmoothingLengthDoNotCount) {
  const auto p = lattice(1, 10, 0.0);
  StencilBuilder builder(MonomialBasis(1, 2), {DifferentialOperator::value()});
  std::vector<PointIndex> all(10);
  std::iota(all.begin(), all.end(), 0);
  // h = 1.5 spacings: only 3 points (4 with the one exactly at r = h... which has weight 0) near point 0
  EXPECT_THROW(builder.build(p, 0, all, 1.5 / 9.0), StencilError);
  EXPECT_NO_THROW(builder.build(p, 0, all, 3.5 / 9.0));
}

TEST(StencilErrors, CoplanarNeighboursForA3DBasisAreDegenerate) {
  const auto plane = lattice(2, 6, 0.2);  // z = 0 for all points
  StencilBuilder builder(MonomialBasis(3, 1), {DifferentialOperator::first(2)});
  std::vector<PointIndex> all(plane.size());
  std::iota(all.begin(), all.end(), 0);
  try {
    builder.build(plane, 14, all, 1.0);
    FAIL() << "no error for coplanar points";
  } catch (const StencilError& e) {
    EXPECT_EQ(e.point(), 14);
    EXPECT_NE(std::string(e.what()).find("degenerate"), std::string::npos) << e.what();
  }
}

TEST(StencilErrors, CollinearPointsFor2DQuadraticAreDegenerate) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 12; ++i) line.emplace_back(0.1 * i, 0.05 * i, 0.0);
  StencilBuilder builder(MonomialBasis(2, 2), {DifferentialOperator::value()});
  std::vector<PointIndex> all(line.size());
  std::iota(all.begin(), all.end(), 0);
  EXPECT_THROW(builder.build(line, 6, all, 1.0), StencilError);
}

TEST(StencilBuilderErrors, DerivativeAboveTheDegreeIsRejected) {
  EXPECT_THROW(StencilBuilder(MonomialBasis(2, 1), {DifferentialOperator::laplacian(2)}), std::invalid_argument);
  EXPECT_THROW(StencilBuilder(MonomialBasis(1, 2), {DifferentialOperator::first(1)}), std::invalid_argument);
  EXPECT_THROW(MonomialBasis(4, 1), std::invalid_argument);
  EXPECT_THROW(MonomialBasis(2, -1), std::invalid_argument);
}

// The estimate is the 1-norm condition of R, and kappa_1(R) lies within a factor D of
// kappa_2(R) = kappa_2(W Phi), the number that governs the rounding of the least-squares solve.
TEST(StencilCondition, EstimateWithinFactorDOfTheTwoNormConditionOfWPhi) {
  const auto p = lattice(3, 6, 0.3);
  const MonomialBasis basis(3, 2);
  const Weight w;
  StencilBuilder builder(basis, {DifferentialOperator::value()});
  for (std::size_t i : {0u, 50u, 107u, 215u}) {
    double h = 0.0;
    const auto nb = neighbours_of(p, i, 25, h);
    const Stencil s = builder.build(p, static_cast<PointIndex>(i), nb, h);
    // W Phi, row-major so that evaluate() fills one contiguous row
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> ar(static_cast<Eigen::Index>(nb.size()), basis.size());
    for (std::size_t j = 0; j < nb.size(); ++j) {
      const Eigen::Vector3d dx = p[nb[j]] - p[i];
      basis.evaluate(dx / h, ar.row(static_cast<Eigen::Index>(j)).data());
      ar.row(static_cast<Eigen::Index>(j)) *= w(dx.norm(), h);
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(ar);
    const double kappa2 = svd.singularValues()(0) / svd.singularValues()(basis.size() - 1);
    EXPECT_GE(s.condition, kappa2 / basis.size()) << "point " << i;
    EXPECT_LE(s.condition, kappa2 * basis.size()) << "point " << i;
  }
}

// The estimate follows a neighbourhood squeezed towards the plane z = 1/2: the z column of W Phi shrinks
// like eps, the z^2 column like eps^2, so kappa grows like eps^-p for a degree-p basis; past
// max_condition the builder refuses with an error naming the point instead of returning garbage.
TEST(StencilCondition, GrowsAsTheNeighbourhoodFlattensAndIsRefusedPastTheLimit) {
  const auto cube = lattice(3, 5, 0.3);
  std::vector<PointIndex> all(cube.size());
  std::iota(all.begin(), all.end(), 0);
  const PointIndex centre = 62;  // the middle of the 5^3 lattice
  auto squeezed = [&](double eps) {
    std::vector<Eigen::Vector3d> p = cube;
    for (Eigen::Vector3d& x : p) x[2] = 0.5 + eps * (x[2] - 0.5);
    return p;
  };
  for (int degree : {1, 2}) {
    StencilBuilder builder(MonomialBasis(3, degree), {DifferentialOperator::value()});
    // h = 2 covers the whole unit cube: the same 125 neighbours whatever eps.
    const double c3 = builder.build(squeezed(1e-3), centre, all, 2.0).condition;
    const double c4 = builder.build(squeezed(1e-4), centre, all, 2.0).condition;
    const double expected = std::pow(10.0, degree);
    // Asymptotically the ratio is exactly 10^p; the factor 2 allows for the eps-dependent weights and the
    // lower-order columns mixing in at eps = 1e-3. A constant estimate would miss by 10^p.
    EXPECT_GT(c4 / c3, expected / 2) << "degree " << degree << ": " << c3 << " -> " << c4;
    EXPECT_LT(c4 / c3, expected * 2) << "degree " << degree << ": " << c3 << " -> " << c4;
    EXPECT_LT(builder.build(cube, centre, all, 2.0).condition, 1e3) << "the unsqueezed cube is healthy";
    try {
      builder.build(squeezed(degree == 1 ? 1e-13 : 1e-7), centre, all, 2.0);
      FAIL() << "degree " << degree << ": no error for a neighbourhood flat to 1e-13 / 1e-7";
    } catch (const StencilError& e) {
      EXPECT_EQ(e.point(), centre);
      EXPECT_NE(std::string(e.what()).find("point 62"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("degenerate"), std::string::npos) << e.what();
    }
  }
}

// Sect. 4.2: the stencil at an evaluation point x (a free centre) against the normal equations (4.2)
// in the plain basis (1, x, x^2, ...) solved in long double, then differentiated at x.
TEST(PaperExample, MatchesNormalEquationsSolvedDirectly) {
  const std::vector<Eigen::Vector3d> gamma{{0.5, 0, 0}, {1.6, 0, 0}, {2.4, 0, 0}, {3.2, 0, 0}, {3.8, 0, 0}};
  const std::vector<double> f{-0.6, 0.0, -0.2, 2.0, 3.4};
  const std::vector<PointIndex> all{0, 1, 2, 3, 4};
  for (int degree : {2, 3}) {
    for (double h : {3.0, 5.0}) {
      StencilBuilder builder(MonomialBasis(1, degree), {DifferentialOperator::value(), DifferentialOperator::first(0),
                                                        DifferentialOperator::second(0, 0)});
      for (double x : {0.5, 1.0, 2.0, 2.9, 3.8}) {
        if (degree == 3 && h < 3.5 && x < 0.8) continue;  // fewer than 4 points within h
        Stencil s;
        builder.build(gamma, Eigen::Vector3d(x, 0, 0), -1, all, h, s);
        const int d = degree + 1;
        Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic> normal =
            Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>::Zero(d, d);
        Eigen::Matrix<long double, Eigen::Dynamic, 1> rhs = Eigen::Matrix<long double, Eigen::Dynamic, 1>::Zero(d);
        for (int i = 0; i < 5; ++i) {
          const long double r = std::abs(gamma[i][0] - x) / h;
          if (r >= 1) continue;
          const long double w = std::exp(-6.0L * r * r) - std::exp(-6.0L);  // (4.3), our reading
          for (int a = 0; a < d; ++a) {
            rhs[a] += w * w * std::pow(static_cast<long double>(gamma[i][0]), a) * f[i];
            for (int b = 0; b < d; ++b)
              normal(a, b) += w * w * std::pow(static_cast<long double>(gamma[i][0]), a + b);
          }
        }
        const Eigen::Matrix<long double, Eigen::Dynamic, 1> coef = normal.fullPivLu().solve(rhs);
        long double value = 0, d1 = 0, d2 = 0;
        for (int a = 0; a < d; ++a) {
          value += coef[a] * std::pow(static_cast<long double>(x), a);
          if (a >= 1) d1 += a * coef[a] * std::pow(static_cast<long double>(x), a - 1);
          if (a >= 2) d2 += a * (a - 1) * coef[a] * std::pow(static_cast<long double>(x), a - 2);
        }
        // Both are exact up to rounding amplified by the (long double, unscaled) normal equations'
        // condition (~1e8 at most here): 1e-8 absolute on O(1..10) values.
        EXPECT_NEAR(s.apply(0, f), static_cast<double>(value), 1e-8) << degree << " " << h << " " << x;
        EXPECT_NEAR(s.apply(1, f), static_cast<double>(d1), 1e-8) << degree << " " << h << " " << x;
        EXPECT_NEAR(s.apply(2, f), static_cast<double>(d2), 1e-8) << degree << " " << h << " " << x;
      }
    }
  }
}

}  // namespace
