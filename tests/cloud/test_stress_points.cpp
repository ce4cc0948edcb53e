// Stress points at the midpoints of edges: which edges a lattice gets, the edge's velocity gradient exact
// for quadratic fields, the divergence over stress points exact for quadratic stresses, and the property
// they exist for: a velocity that alternates layer by layer, which the central gradients at the points
// do not see, has its full size in the edges' gradients.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "cloud/generators.hpp"
#include "cloud/neighbour_search.hpp"
#include "cloud/stress_points.hpp"
#include "wmls/basis.hpp"
#include "wmls/differential_operator.hpp"

using namespace mfsoil;
using namespace mfsoil::cloud;

namespace {

struct Lattice {
  PointCloud cloud;
  NeighbourLists neighbours;
  std::vector<double> h;
};

// The example's 273-point cylinder (7 layers, dx = 0.1 / 6), jittered or taller.
Lattice lattice(double jitter = 0.0, double height = 0.1) {
  CylinderSpec spec;
  spec.height = height;
  spec.spacing = 0.0167;
  spec.jitter = jitter;
  spec.seed = 2;
  Lattice l{make_cylinder(spec), {}, {}};
  const NeighbourSearch search(l.cloud.position);
  l.h = l.cloud.smoothing_length;
  l.neighbours = search.radius_all(l.h);
  return l;
}

Eigen::Vector3d quadratic_velocity(const Eigen::Vector3d& x) {
  return {x[0] * x[0] + 0.5 * x[1] * x[2] - x[2], x[1] * x[1] - x[0] * x[2] + 0.2 * x[0], 0.3 * x[2] * x[2] + x[0] * x[1]};
}

Eigen::Matrix3d quadratic_gradient(const Eigen::Vector3d& x) {  // L(a, b) = dv_a/dx_b
  Eigen::Matrix3d l;
  l << 2 * x[0], 0.5 * x[2], 0.5 * x[1] - 1, -x[2] + 0.2, 2 * x[1], -x[0], x[1], x[0], 0.6 * x[2];
  return l;
}

}  // namespace

TEST(StressPoints, ALatticeGetsItsAxisAndFaceDiagonalNeighboursOnceEachAndEveryPointFourteen) {
  const Lattice l = lattice();
  const StressPoints s = make_stress_points(l.cloud.position, l.neighbours);
  std::set<std::pair<PointIndex, PointIndex>> seen;
  double longest = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const auto [i, j] = s.ends[k];
    ASSERT_LT(i, j);
    EXPECT_TRUE(seen.emplace(i, j).second) << "edge " << i << "-" << j << " twice";
    const Eigen::Vector3d& xi = l.cloud.position[static_cast<std::size_t>(i)];
    const Eigen::Vector3d& xj = l.cloud.position[static_cast<std::size_t>(j)];
    EXPECT_EQ(s.midpoint[k], 0.5 * (xi + xj));
    longest = std::max(longest, (xj - xi).norm());
    if (l.cloud.tag[static_cast<std::size_t>(i)] == BoundaryTag::interior &&
        l.cloud.tag[static_cast<std::size_t>(j)] == BoundaryTag::interior) {
      EXPECT_LT((xj - xi).norm(), 1.5 * 0.1 / 6 * 1.06) << "edge " << i << "-" << j;
    }
  }
  // Between interior points 1.5 spacings join the face diagonals (1.41 dx), not the body diagonals
  // (1.73 dx); a boundary point, with fewer neighbours on its side, is joined farther (to 14 edges).
  EXPECT_LT(longest, 2.2 * 0.1 / 6);
  for (std::size_t i = 0; i < l.cloud.size(); ++i) {
    EXPECT_GE(s.of_point[i].size(), 14u) << "point " << i;
    if (l.cloud.tag[i] == BoundaryTag::interior) {
      EXPECT_GE(s.of_point[i].size(), 16u) << "point " << i;
    }
  }
}

// The largest error of the edge gradient (with the ends' mean trace and the share `own` of the edge's
// own volume change) at the midpoints of a lattice's edges for the quadratic velocity.
double worst_quadratic_error(double jitter, double own) {
  const Lattice l = lattice(jitter);
  const StressPoints s = make_stress_points(l.cloud.position, l.neighbours);
  double worst = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const Eigen::Vector3d& xi = l.cloud.position[static_cast<std::size_t>(s.ends[k][0])];
    const Eigen::Vector3d& xj = l.cloud.position[static_cast<std::size_t>(s.ends[k][1])];
    const Eigen::Matrix3d le = edge_velocity_gradient(quadratic_gradient(xi), quadratic_gradient(xj),
                                                      quadratic_velocity(xi), quadratic_velocity(xj), xj - xi, 0.5, own);
    worst = std::max(worst, (le - quadratic_gradient(s.midpoint[k])).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(StressPoints, TheEdgeGradientIsExactForAQuadraticVelocity) {
  for (const double jitter : {0.0, 0.35}) EXPECT_LT(worst_quadratic_error(jitter, 0.0), 1e-14) << "jitter " << jitter;
}

// What defines it for any field: along the edge the ends' difference, across it the ends' mean, and
// then the volumetric part the ends' mean (so that an edge adds no constraint on the volume change of
// its own: tr L = (tr L_i + tr L_j) / 2).
TEST(StressPoints, TheEdgeGradientTakesTheDifferenceAlongTheEdgeTheMeanAcrossAndTheEndsVolumeChange) {
  const Eigen::Matrix3d li = Eigen::Matrix3d::Random(), lj = Eigen::Matrix3d::Random();
  const Eigen::Vector3d vi = Eigen::Vector3d::Random(), vj = Eigen::Vector3d::Random(), d(0.3, -0.2, 0.5);
  const Eigen::Matrix3d mean = 0.5 * (li + lj);
  const Eigen::Matrix3d le = edge_velocity_gradient(li, lj, vi, vj, d);
  EXPECT_LT(std::abs(le.trace() - mean.trace()), 1e-14);
  // The same with its trace's shift undone: the difference along d, the mean across.
  const double shift = (vj - vi - mean * d).dot(d) / (3 * d.squaredNorm());
  const Eigen::Matrix3d unshifted = le + shift * Eigen::Matrix3d::Identity();
  EXPECT_LT((unshifted * d - (vj - vi)).norm(), 1e-14);
  const Eigen::Vector3d across = d.cross(Eigen::Vector3d(1, 0, 0));
  EXPECT_LT((unshifted * across - mean * across).norm(), 1e-14);
  EXPECT_GT(std::abs(shift), 1e-3);  // the random ends do differ along the edge
}

// An edge to a point without an equation of its own (a rough plate's) takes its other end's trace:
// with the first end's share w, tr L = w tr L_i + (1 - w) tr L_j, everything else as with the mean; and
// it stays exact for a linear velocity (every point's gradient the same), whatever w.
TEST(StressPoints, TheEdgeGradientTakesItsTraceFromTheEndsInTheGivenShares) {
  const Eigen::Matrix3d li = Eigen::Matrix3d::Random(), lj = Eigen::Matrix3d::Random();
  const Eigen::Vector3d vi = Eigen::Vector3d::Random(), vj = Eigen::Vector3d::Random(), d(0.3, -0.2, 0.5);
  const Eigen::Matrix3d mean_share = edge_velocity_gradient(li, lj, vi, vj, d);
  for (const double w : {0.0, 1.0, 0.25}) {
    const Eigen::Matrix3d le = edge_velocity_gradient(li, lj, vi, vj, d, w);
    EXPECT_LT(std::abs(le.trace() - (w * li.trace() + (1 - w) * lj.trace())), 1e-14) << "share " << w;
    const Eigen::Matrix3d deviator = le - le.trace() / 3 * Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d mean_deviator = mean_share - mean_share.trace() / 3 * Eigen::Matrix3d::Identity();
    EXPECT_LT((deviator - mean_deviator).cwiseAbs().maxCoeff(), 1e-14) << "share " << w;
  }
  EXPECT_GT(std::abs(li.trace() - lj.trace()), 1e-2);  // the random ends do differ in their traces
  const Eigen::Matrix3d g = Eigen::Matrix3d::Random();
  const Eigen::Vector3d xi(0.1, 0.2, -0.1);
  const Eigen::Matrix3d linear = edge_velocity_gradient(g, g, g * xi, g * (xi + d), d, 1.0);
  EXPECT_LT((linear - g).cwiseAbs().maxCoeff(), 1e-14);
}

// A share `own` of the edge's own volume change u . d joins the trace: tr L = tr Lbar + own u . d, the
// deviator as without it; and u . d vanishes for a quadratic velocity, so the edge gradient stays exact
// for one (TheEdgeGradientIsExactForAQuadraticVelocity, here with own = 0.1).
TEST(StressPoints, AShareOfTheEdgesOwnVolumeChangeJoinsItsTrace) {
  const Eigen::Matrix3d li = Eigen::Matrix3d::Random(), lj = Eigen::Matrix3d::Random();
  const Eigen::Vector3d vi = Eigen::Vector3d::Random(), vj = Eigen::Vector3d::Random(), d(0.3, -0.2, 0.5);
  const Eigen::Matrix3d mean = 0.5 * (li + lj);
  const double own_change = (vj - vi - mean * d).dot(d) / d.squaredNorm();
  ASSERT_GT(std::abs(own_change), 1e-2);
  const Eigen::Matrix3d without = edge_velocity_gradient(li, lj, vi, vj, d);
  const Eigen::Matrix3d with = edge_velocity_gradient(li, lj, vi, vj, d, 0.5, 0.1);
  EXPECT_LT(std::abs(with.trace() - (mean.trace() + 0.1 * own_change)), 1e-14);
  EXPECT_LT((with - without - (0.1 * own_change / 3) * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  for (const double jitter : {0.0, 0.35}) EXPECT_LT(worst_quadratic_error(jitter, 0.1), 1e-14) << "jitter " << jitter;
}

TEST(StressPoints, TheDivergenceOverStressPointsIsExactForAQuadraticStress) {
  using wmls::DifferentialOperator;
  for (const double jitter : {0.0, 0.35}) {
    const Lattice l = lattice(jitter);
    const StressPoints s = make_stress_points(l.cloud.position, l.neighbours);
    std::vector<char> interior(l.cloud.size());
    for (std::size_t i = 0; i < l.cloud.size(); ++i) interior[i] = l.cloud.tag[i] == BoundaryTag::interior;
    wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2), {DifferentialOperator::first(0), DifferentialOperator::first(1),
                                                              DifferentialOperator::first(2)});
    const std::vector<wmls::Stencil> div = stress_point_stencils(builder, l.cloud.position, s, interior);
    // A quadratic stress component f(x) = x^2 - 3 y z + 2 x z + y: grad f = (2 x + 2 z, -3 z + 1, -3 y + 2 x).
    const auto f = [](const Eigen::Vector3d& x) { return x[0] * x[0] - 3 * x[1] * x[2] + 2 * x[0] * x[2] + x[1]; };
    std::vector<double> values(s.size());
    for (std::size_t k = 0; k < s.size(); ++k) values[k] = f(s.midpoint[k]);
    double worst = 0;
    int checked = 0;
    for (std::size_t i = 0; i < l.cloud.size(); ++i) {
      if (!interior[i]) {
        EXPECT_EQ(div[i].size(), 0);
        continue;
      }
      const Eigen::Vector3d& x = l.cloud.position[i];
      const Eigen::Vector3d exact(2 * x[0] + 2 * x[2], -3 * x[2] + 1, -3 * x[1] + 2 * x[0]);
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(div[i].apply(c, values) - exact[c]));
      ++checked;
    }
    EXPECT_GT(checked, 90);
    EXPECT_LT(worst, 1e-9) << "jitter " << jitter;
  }
}

// The mode of docs/sparc.md ("What drives the layers' odd-even mode"): v1 = +-1 layer by layer. Central
// WMLS gradients at the interior points of the middle layers (more than h from the plates, so that their
// neighbourhoods are symmetric along the axis) give it no axial stretching at all (and next to none
// across: where a neighbourhood is cut by the membrane the fit of a mode no quadratic reproduces leans a
// little); the axial edges between them give it its full 2 / dx. On a cylinder twice the example's
// height: 7 such layers.
// Midpoints on a sphere about the point make a quadratic fit degenerate (x^2 + y^2 + z^2 is constant
// there, as the constant monomial), a linear one not: with a linear fallback the point gets a fit that
// reproduces a linear field's derivatives, without one the quadratic fit is refused.
TEST(StressPoints, APointWhoseQuadraticFitIsDegenerateGetsTheFallbacksFit) {
  std::vector<Eigen::Vector3d> x{Eigen::Vector3d::Zero()};
  StressPoints s;
  s.of_point.resize(1);
  for (int k = 0; k < 20; ++k) {
    const double z = -0.95 + 1.9 * k / 19.0, phi = 2.4 * k;  // a spiral over the sphere of radius 2
    x.emplace_back(2.0 * std::sqrt(1 - z * z) * std::cos(phi), 2.0 * std::sqrt(1 - z * z) * std::sin(phi), 2.0 * z);
    s.ends.push_back({0, static_cast<PointIndex>(k + 1)});
    s.of_point[0].push_back(k);
    s.of_point.emplace_back(std::vector<PointIndex>{static_cast<PointIndex>(k)});
  }
  move_stress_points(x, s);
  using wmls::DifferentialOperator;
  const std::vector<DifferentialOperator> gradient{DifferentialOperator::first(0), DifferentialOperator::first(1),
                                                   DifferentialOperator::first(2)};
  wmls::StencilBuilder quadratic(wmls::MonomialBasis(3, 2), gradient), linear(wmls::MonomialBasis(3, 1), gradient);
  std::vector<char> at(x.size(), 0);
  at[0] = 1;
  EXPECT_THROW(stress_point_stencils(quadratic, x, s, at), wmls::StencilError);
  const std::vector<wmls::Stencil> fits = stress_point_stencils(quadratic, x, s, at, &linear, 1e4);
  ASSERT_EQ(fits[0].size(), 20);
  const Eigen::Vector3d g(0.3, -1.2, 2.5);  // f = 4 + g . x
  for (int c = 0; c < 3; ++c) {
    double derivative = 0.0;
    for (int kk = 0; kk < fits[0].size(); ++kk)
      derivative += fits[0].coefficients(c, kk) * (4.0 + g.dot(s.midpoint[static_cast<std::size_t>(fits[0].neighbours[kk])]));
    EXPECT_NEAR(derivative, g[c], 1e-10) << c;
  }
}

TEST(StressPoints, TheEdgesSeeTheLayersOddEvenModeThatCentralGradientsSkip) {
  using wmls::DifferentialOperator;
  const double height = 0.2, dx = height / 12;
  Lattice l = lattice(0.0, height);
  const std::size_t n = l.cloud.size();
  std::vector<Eigen::Vector3d> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = Eigen::Vector3d(std::lround(l.cloud.position[i][0] / dx) % 2 == 0 ? 1 : -1, 0, 0);
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2), {DifferentialOperator::first(0), DifferentialOperator::first(1),
                                                            DifferentialOperator::first(2)});
  const NeighbourSearch search(l.cloud.position);
  const std::vector<wmls::Stencil> g = build_all_stencils(search, l.cloud.position, l.h, builder);
  std::vector<Eigen::Matrix3d> grad(n);
  for (std::size_t i = 0; i < n; ++i) {
    grad[i].setZero();
    for (int kk = 0; kk < g[i].size(); ++kk)
      for (int b = 0; b < 3; ++b) grad[i].col(b) += g[i].coefficients(b, kk) * v[static_cast<std::size_t>(g[i].neighbours[static_cast<std::size_t>(kk)])];
  }
  const auto middle = [&](std::size_t i) {
    const double x = l.cloud.position[i][0];
    return l.cloud.tag[i] == BoundaryTag::interior && x > l.h[i] && x < height - l.h[i];
  };
  int points = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (middle(i)) {
      EXPECT_LT(std::abs(grad[i](0, 0)), 1e-9 / dx) << "point " << i;
      EXPECT_LT(grad[i].norm(), 1e-3 * 2 / dx) << "point " << i;
      ++points;
    }
  EXPECT_GT(points, 10);
  const StressPoints s = make_stress_points(l.cloud.position, l.neighbours);
  int axial = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const auto i = static_cast<std::size_t>(s.ends[k][0]), j = static_cast<std::size_t>(s.ends[k][1]);
    const Eigen::Vector3d d = l.cloud.position[j] - l.cloud.position[i];
    if (!middle(i) || !middle(j) || std::abs(d[0]) < 0.9 * dx || d.tail<2>().norm() > 1e-9) continue;
    const Eigen::Matrix3d le = edge_velocity_gradient(grad[i], grad[j], v[i], v[j], d);
    // The mode's stretching along the edge, 2 / dx, less its volumetric third (the ends' mean, 0 here).
    EXPECT_NEAR(std::abs(le(0, 0)), 4 / (3 * dx), 1e-8 / dx) << "edge " << i << "-" << j;
    EXPECT_NEAR(std::abs(le(1, 1)), 2 / (3 * dx), 1e-8 / dx) << "edge " << i << "-" << j;
    ++axial;
  }
  EXPECT_GT(axial, 5);
}
