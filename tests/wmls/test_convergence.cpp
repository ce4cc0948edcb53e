// Observed convergence of WMLS value, gradient and Laplacian for a smooth non-polynomial function under
// refinement (h proportional to the spacing), against the theory for a degree-p basis: O(h^{p+1}) for
// the value, O(h^p) for the gradient, O(h^{p-1}) for the Laplacian. docs/wmls.md holds the table this
// test prints (run `build-wmls/tests/wmls/test_wmls --gtest_filter='Refinement/Convergence.*'`); the
// orders of the finest pair are also recorded as test properties (--gtest_output=xml:FILE).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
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

Errors errors(int dim, int degree, double h_factor, int n) {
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
  // Rows: value, gradient components, then the Laplacian where the basis has second derivatives.
  std::vector<DifferentialOperator> ops{DifferentialOperator::value()};
  for (int c = 0; c < dim; ++c) ops.push_back(DifferentialOperator::first(c));
  if (degree >= 2) ops.push_back(DifferentialOperator::laplacian(dim));
  StencilBuilder builder(basis, ops);
  const mfsoil::cloud::NeighbourSearch search(p);
  // h = h_factor spacings, larger where the boundary leaves fewer than 2 D neighbours: the ratio h / dx
  // is the same at every level, as convergence under refinement requires.
  const auto h = mfsoil::cloud::adapt_smoothing_length(search, p, h_factor * dx, 2 * basis.size());
  const auto lists = search.radius_all(h);
  std::vector<double> values(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) values[i] = f(p[i]);
  Errors e{dx, 0, 0, 0};
  Stencil s;
  for (std::size_t i = 0; i < p.size(); ++i) {
    builder.build(p, p[i], static_cast<PointIndex>(i), lists.of(i), h[i], s);
    e.value += std::pow(s.apply(0, values) - f(p[i]), 2);
    for (int c = 0; c < dim; ++c) e.gradient += std::pow(s.apply(1 + c, values) - grad(p[i])[c], 2);
    if (degree >= 2) e.laplacian += std::pow(s.apply(1 + dim, values) - laplacian(p[i], dim), 2);
  }
  const double count = static_cast<double>(p.size());
  e.value = std::sqrt(e.value / count);
  e.gradient = std::sqrt(e.gradient / count);
  e.laplacian = std::sqrt(e.laplacian / count);
  return e;
}

std::string fmt(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", x);
  return b;
}

double order(double e_coarse, double e_fine, double dx_coarse, double dx_fine) {
  return std::log(e_coarse / e_fine) / std::log(dx_coarse / dx_fine);
}

struct Study {
  int dim, degree;
  double h_factor;  // smoothing length in spacings (before the boundary enlargement)
  std::vector<int> n;
};

class Convergence : public ::testing::TestWithParam<Study> {};

TEST_P(Convergence, ObservedOrdersOfValueGradientLaplacianMatchTheory) {
  const Study st = GetParam();
  const int p = st.degree;
  std::vector<Errors> e;
  for (int n : st.n) e.push_back(errors(st.dim, st.degree, st.h_factor, n));
  auto rate = [&](std::size_t l, double Errors::*field) {
    return order(e[l - 1].*field, e[l].*field, e[l - 1].spacing, e[l].spacing);
  };
  // The table of docs/wmls.md, one block per study: RMS errors over all points and observed orders.
  std::printf("| %dD, degree %d, h = %.2f dx | spacing | value RMS | order | gradient RMS | order | Laplacian RMS | order |\n",
              st.dim, p, st.h_factor);
  for (std::size_t l = 0; l < e.size(); ++l) {
    std::printf("| | %.4f | %.2e | %s | %.2e | %s |", e[l].spacing, e[l].value,
                l == 0 ? "" : fmt(rate(l, &Errors::value)).c_str(), e[l].gradient,
                l == 0 ? "" : fmt(rate(l, &Errors::gradient)).c_str());
    if (p >= 2) {
      std::printf(" %.2e | %s |\n", e[l].laplacian, l == 0 ? "" : fmt(rate(l, &Errors::laplacian)).c_str());
    } else {
      std::printf(" - | - |\n");
    }
  }
  std::printf("| theory | | | %d | | %d | | %s |\n", p + 1, p, p >= 2 ? std::to_string(p - 1).c_str() : "-");
  std::fflush(stdout);
  // The finest pair of levels. Each level is a new random jitter, and the boundary layer of one-sided
  // stencils is a shrinking fraction of the points, so observed orders scatter by a few tenths around
  // the asymptotic ones; 0.4 below the theory is the margin (an order lost to a bug is a full 1.0), and
  // an order more than 1 above it would mean the error is not the truncation error being measured.
  const std::size_t last = e.size() - 1;
  const double ov = rate(last, &Errors::value), og = rate(last, &Errors::gradient);
  ::testing::Test::RecordProperty("order_value", fmt(ov));
  ::testing::Test::RecordProperty("order_gradient", fmt(og));
  EXPECT_GT(ov, p + 1 - 0.4);
  EXPECT_GT(og, p - 0.4);
  EXPECT_LT(ov, p + 1 + 1.0);
  EXPECT_LT(og, p + 1.0);
  if (p >= 2) {
    const double ol = rate(last, &Errors::laplacian);
    ::testing::Test::RecordProperty("order_laplacian", fmt(ol));
    EXPECT_GT(ol, p - 1 - 0.4);
    EXPECT_LT(ol, p - 1 + 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Refinement, Convergence,
                         ::testing::Values(Study{2, 1, 2.0, {11, 21, 41, 81}}, Study{2, 2, 2.0, {11, 21, 41, 81}},
                                           Study{2, 3, 2.6, {11, 21, 41, 81}}, Study{2, 4, 3.0, {11, 21, 41, 81}},
                                           Study{3, 1, 2.2, {7, 11, 17, 25}}, Study{3, 2, 2.2, {7, 11, 17, 25}},
                                           Study{3, 3, 2.86, {7, 11, 17, 25}}),
                         [](const auto& param_info) {
                           return std::to_string(param_info.param.dim) + "D_degree" +
                                  std::to_string(param_info.param.degree);
                         });

}  // namespace
