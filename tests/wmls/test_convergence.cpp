// Observed convergence of WMLS value, gradient and Laplacian for a smooth non-polynomial function under
// refinement (h proportional to the spacing), against the theory for a degree-p basis: O(h^{p+1}) for
// the value, O(h^p) for the gradient, O(h^{p-1}) for the Laplacian. docs/wmls.md holds the table this
// test prints.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "cloud/neighbour_search.hpp"
#include "wmls/stencil.hpp"

using namespace mfsoil::wmls;

namespace {

double f(const Eigen::Vector3d& x) { return std::sin(1.3 * x[0] + 0.4) * std::cos(0.9 * x[1] - 0.2) * std::exp(0.5 * x[2]); }
Eigen::Vector3d grad(const Eigen::Vector3d& x) {
  const double s = std::sin(1.3 * x[0] + 0.4), c = std::cos(1.3 * x[0] + 0.4);
  const double cy = std::cos(0.9 * x[1] - 0.2), sy = std::sin(0.9 * x[1] - 0.2), e = std::exp(0.5 * x[2]);
  return {1.3 * c * cy * e, -0.9 * s * sy * e, 0.5 * s * cy * e};
}
double laplacian(const Eigen::Vector3d& x, int dim) { return (dim == 3 ? -1.69 - 0.81 + 0.25 : -1.69 - 0.81) * f(x); }

struct Errors {
  double spacing, value, gradient, laplacian;  // root-mean-square over all points, boundary included
};

Errors errors(int dim, int degree, int n) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-0.25, 0.25);
  const double dx = 1.0 / (n - 1);
  std::vector<Eigen::Vector3d> p;
  for (int k = 0; k < (dim == 3 ? n : 1); ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        Eigen::Vector3d x(i * dx, j * dx, k * dx);
        for (int c = 0; c < dim; ++c) x[c] += u(rng) * dx;
        p.push_back(x);
      }
  const MonomialBasis basis(dim, degree);
  std::vector<DifferentialOperator> ops{DifferentialOperator::value(), DifferentialOperator::laplacian(dim)};
  for (int c = 0; c < dim; ++c) ops.push_back(DifferentialOperator::first(c));
  StencilBuilder builder(basis, ops);
  const mfsoil::cloud::NeighbourSearch search(p);
  // h = 2 (2D) or 2.2 (3D) spacings, larger where the boundary leaves fewer than 2 D neighbours: the
  // ratio h / dx is the same at every level, as convergence under refinement requires.
  const auto h = mfsoil::cloud::adapt_smoothing_length(search, p, (dim == 2 ? 2.0 : 2.2) * (degree == 3 ? 1.3 : 1.0) * dx,
                                                       2 * basis.size());
  const auto lists = search.radius_all(h);
  std::vector<double> values(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) values[i] = f(p[i]);
  Errors e{dx, 0, 0, 0};
  Stencil s;
  for (std::size_t i = 0; i < p.size(); ++i) {
    builder.build(p, p[i], static_cast<PointIndex>(i), lists.of(i), h[i], s);
    e.value += std::pow(s.apply(0, values) - f(p[i]), 2);
    e.laplacian += std::pow(s.apply(1, values) - laplacian(p[i], dim), 2);
    for (int c = 0; c < dim; ++c) e.gradient += std::pow(s.apply(2 + c, values) - grad(p[i])[c], 2);
  }
  const double count = static_cast<double>(p.size());
  e.value = std::sqrt(e.value / count);
  e.gradient = std::sqrt(e.gradient / count);
  e.laplacian = std::sqrt(e.laplacian / count);
  return e;
}

double order(double e_coarse, double e_fine, double dx_coarse, double dx_fine) {
  return std::log(e_coarse / e_fine) / std::log(dx_coarse / dx_fine);
}

struct Study {
  int dim, degree;
  std::vector<int> n;
};

class Convergence : public ::testing::TestWithParam<Study> {};

TEST_P(Convergence, ObservedOrdersOfValueGradientLaplacianMatchTheory) {
  const Study st = GetParam();
  std::vector<Errors> e;
  for (int n : st.n) e.push_back(errors(st.dim, st.degree, n));
  std::printf("| %dD degree %d | spacing | value RMS | order | gradient RMS | order | Laplacian RMS | order |\n", st.dim,
              st.degree);
  for (std::size_t l = 0; l < e.size(); ++l) {
    if (l == 0) {
      std::printf("| | %.4f | %.2e | | %.2e | | %.2e | |\n", e[l].spacing, e[l].value, e[l].gradient, e[l].laplacian);
      continue;
    }
    const auto& c = e[l - 1];
    const auto& fi = e[l];
    std::printf("| | %.4f | %.2e | %.2f | %.2e | %.2f | %.2e | %.2f |\n", fi.spacing, fi.value,
                order(c.value, fi.value, c.spacing, fi.spacing), fi.gradient,
                order(c.gradient, fi.gradient, c.spacing, fi.spacing), fi.laplacian,
                order(c.laplacian, fi.laplacian, c.spacing, fi.spacing));
  }
  // The finest pair of levels. Each level is a new random jitter, and the boundary layer of one-sided
  // stencils is a shrinking fraction of the points, so observed orders scatter by a few tenths around
  // the asymptotic ones; 0.4 below the theory is the margin (an order lost to a bug is a full 1.0), and
  // an order far above it would mean the error is not the truncation error being measured.
  const auto& c = e[e.size() - 2];
  const auto& fi = e.back();
  const int p = st.degree;
  const double ov = order(c.value, fi.value, c.spacing, fi.spacing);
  const double og = order(c.gradient, fi.gradient, c.spacing, fi.spacing);
  const double ol = order(c.laplacian, fi.laplacian, c.spacing, fi.spacing);
  EXPECT_GT(ov, p + 1 - 0.4);
  EXPECT_GT(og, p - 0.4);
  EXPECT_GT(ol, p - 1 - 0.4);
  EXPECT_LT(ov, p + 1 + 1.0);
  EXPECT_LT(og, p + 1.0);
  EXPECT_LT(ol, p - 1 + 1.0);
}

INSTANTIATE_TEST_SUITE_P(Refinement, Convergence,
                         ::testing::Values(Study{2, 2, {11, 21, 41, 81}}, Study{2, 3, {11, 21, 41, 81}},
                                           Study{3, 2, {7, 11, 17, 25}}, Study{3, 3, {7, 11, 17, 25}}),
                         [](const auto& param_info) {
                           return std::to_string(param_info.param.dim) + "D_degree" +
                                  std::to_string(param_info.param.degree);
                         });

}  // namespace
