// Neighbour search against brute force: radius and k-nearest queries, rebuild after the points move,
// and the adapted smoothing length.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "cloud/neighbour_search.hpp"

using namespace mfsoil::cloud;

namespace {

std::vector<Eigen::Vector3d> random_points(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> p(n);
  for (auto& x : p) x = Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng));
  return p;
}

std::vector<PointIndex> brute_radius(const std::vector<Eigen::Vector3d>& p, const Eigen::Vector3d& x, double r) {
  std::vector<PointIndex> out;
  for (std::size_t j = 0; j < p.size(); ++j)
    if ((p[j] - x).squaredNorm() < r * r) out.push_back(static_cast<PointIndex>(j));
  return out;
}

TEST(NeighbourSearch, RadiusQueryFindsExactlyThePointsInsideNearestFirst) {
  const auto p = random_points(2000, 1);
  const NeighbourSearch search(p);
  std::vector<PointIndex> found;
  for (std::size_t i = 0; i < p.size(); i += 37) {
    for (double r : {0.05, 0.12}) {
      search.radius(p[i], r, found);
      for (std::size_t j = 1; j < found.size(); ++j)
        EXPECT_LE((p[found[j - 1]] - p[i]).norm(), (p[found[j]] - p[i]).norm());
      std::vector<PointIndex> sorted = found;
      std::sort(sorted.begin(), sorted.end());
      EXPECT_EQ(sorted, brute_radius(p, p[i], r)) << "point " << i << " r " << r;
      ASSERT_FALSE(found.empty());
      EXPECT_EQ(found.front(), static_cast<PointIndex>(i));  // the point itself, at distance 0
    }
  }
}

TEST(NeighbourSearch, NearestQueryMatchesBruteForce) {
  const auto p = random_points(1500, 2);
  const NeighbourSearch search(p);
  std::vector<PointIndex> found;
  std::vector<double> dist;
  const Eigen::Vector3d x(0.3, 0.7, 0.1);  // not a cloud point
  search.nearest(x, 40, found, dist);
  ASSERT_EQ(found.size(), 40u);
  std::vector<std::pair<double, PointIndex>> all;
  for (std::size_t j = 0; j < p.size(); ++j) all.emplace_back((p[j] - x).norm(), static_cast<PointIndex>(j));
  std::sort(all.begin(), all.end());
  for (std::size_t j = 0; j < 40; ++j) {
    EXPECT_EQ(found[j], all[j].second);
    EXPECT_NEAR(dist[j], all[j].first, 1e-14);  // a square root of the same squared distance
  }
  search.nearest(x, 5000, found, dist);  // more than there are
  EXPECT_EQ(found.size(), p.size());
}

TEST(NeighbourSearch, RebuildFollowsMovedPoints) {
  auto p = random_points(800, 3);
  NeighbourSearch search(p);
  for (auto& x : p) x += Eigen::Vector3d(0.3 * x[1], -0.2, 0.1 * x[0] * x[0]);  // a shearing move
  search.rebuild();
  std::vector<PointIndex> found;
  for (std::size_t i = 0; i < p.size(); i += 29) {
    search.radius(p[i], 0.1, found);
    std::sort(found.begin(), found.end());
    EXPECT_EQ(found, brute_radius(p, p[i], 0.1));
  }
  const auto q = random_points(300, 4);  // a different cloud altogether
  search.rebuild(q);
  EXPECT_EQ(search.size(), q.size());
  search.radius(q[7], 0.2, found);
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, brute_radius(q, q[7], 0.2));
}

TEST(SmoothingLength, EveryPointGetsAtLeastTheRequestedNeighboursStrictlyInside) {
  // A cloud with a dense core and a sparse rim: a fixed h would starve the rim.
  auto p = random_points(1200, 5);
  for (std::size_t i = 0; i < 900; ++i) p[i] = Eigen::Vector3d(0.4, 0.4, 0.2) + 0.1 * (p[i] - Eigen::Vector3d(0.5, 0.5, 0.25));
  const NeighbourSearch search(p);
  const int needed = 30;
  const std::vector<double> h = adapt_smoothing_length(search, p, 0.02, needed);
  const NeighbourLists lists = search.radius_all(h);
  ASSERT_EQ(lists.size(), p.size());
  double h_lo = 1e9, h_hi = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_GE(lists.of(i).size(), static_cast<std::size_t>(needed)) << "point " << i;
    EXPECT_GE(h[i], 0.02);
    h_lo = std::min(h_lo, h[i]);
    h_hi = std::max(h_hi, h[i]);
    // nobody beyond 1/margin of h is needed: the needed-th neighbour sits at h / 1.25 or closer
    if (h[i] > 0.02) {
      EXPECT_NEAR((p[lists.of(i)[needed - 1]] - p[i]).norm(), h[i] / 1.25, 1e-12);
    }
  }
  EXPECT_GT(h_hi, 3 * h_lo) << "the smoothing length should adapt to the density";
}

TEST(SmoothingLength, RejectsImpossibleRequests) {
  const auto p = random_points(10, 6);
  const NeighbourSearch search(p);
  EXPECT_THROW(adapt_smoothing_length(search, p, 0.1, 11), std::invalid_argument);
  EXPECT_THROW(adapt_smoothing_length(search, p, 0.1, 0), std::invalid_argument);
  EXPECT_THROW(adapt_smoothing_length(search, p, 0.1, 5, 1.0), std::invalid_argument);
}

}  // namespace

namespace {

// On a regular lattice, 2 D = 20 neighbours of a face point of a 3D degree-2 stencil can lie in only two
// layers, which no quadratic in z can be fitted to: the fallback must grow h there, and only there.
TEST(BuildAllStencils, GrowsTheSmoothingLengthWhereTheNeighbourhoodIsDegenerate) {
  std::vector<Eigen::Vector3d> p;
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) p.emplace_back(i, j, k);
  const NeighbourSearch search(p);
  std::vector<double> h = adapt_smoothing_length(search, p, 1.0, 10, 1.01);
  const std::vector<double> h_start = h;
  mfsoil::wmls::StencilBuilder builder(mfsoil::wmls::MonomialBasis(3, 2),
                                       {mfsoil::wmls::DifferentialOperator::laplacian(3)});
  const auto stencils = build_all_stencils(search, p, h, builder);
  ASSERT_EQ(stencils.size(), p.size());
  std::vector<double> h_cells = h_start;  // the cell list must make the same choices
  build_all_stencils(CellList(p, 2.0), p, h_cells, builder);
  EXPECT_EQ(h_cells, h);
  int grown = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_GE(h[i], h_start[i]);
    if (h[i] > h_start[i]) ++grown;
    // x^2 + y^2 + z^2 has Laplacian 6 everywhere: every stencil, grown or not, must be right.
    std::vector<double> f(p.size());
    for (std::size_t j = 0; j < p.size(); ++j) f[j] = p[j].squaredNorm();
    EXPECT_NEAR(stencils[i].apply(0, f), 6.0, 1e-9 * 100) << "point " << i;  // values up to 75, cond < 1e4
  }
  EXPECT_GT(grown, 0);
  EXPECT_LT(grown, static_cast<int>(p.size()));
}

TEST(BuildAllStencils, GivesUpWithTheErrorOfThePointWhenGrowthCannotHelp) {
  std::vector<Eigen::Vector3d> plane;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 5; ++i) plane.emplace_back(i, j, 0.0);  // coplanar: no 3D basis fits
  const NeighbourSearch search(plane);
  std::vector<double> h(plane.size(), 3.0);
  mfsoil::wmls::StencilBuilder builder(mfsoil::wmls::MonomialBasis(3, 1), {mfsoil::wmls::DifferentialOperator::value()});
  EXPECT_THROW(build_all_stencils(search, plane, h, builder), mfsoil::wmls::StencilError);
}

}  // namespace

namespace {

TEST(CellList, RadiusQueryFindsExactlyThePointsInsideForSmallAndLargeRadii) {
  const auto p = random_points(2000, 8);
  const CellList cells(p, 0.06);
  std::vector<PointIndex> found;
  for (std::size_t i = 0; i < p.size(); i += 41) {
    for (double r : {0.03, 0.06, 0.2}) {  // inside one cell, exactly one, several cells
      cells.radius(p[i], r, found);
      std::sort(found.begin(), found.end());
      EXPECT_EQ(found, brute_radius(p, p[i], r)) << "point " << i << " r " << r;
    }
  }
  const Eigen::Vector3d outside(2.0, -1.0, 0.3);  // a query far outside the grid
  cells.radius(outside, 1.3, found);
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, brute_radius(p, outside, 1.3));
}

TEST(CellList, RebuildFollowsMovedPointsAndCoarsensSparseGrids) {
  auto p = random_points(500, 9);
  CellList cells(p, 0.05);
  for (auto& x : p) x = 3.0 * x + Eigen::Vector3d(x[1], 0, 0);  // stretch beyond the old grid
  cells.rebuild();
  std::vector<PointIndex> found;
  for (std::size_t i = 0; i < p.size(); i += 23) {
    cells.radius(p[i], 0.3, found);
    std::sort(found.begin(), found.end());
    EXPECT_EQ(found, brute_radius(p, p[i], 0.3));
  }
  const std::vector<Eigen::Vector3d> far{{0, 0, 0}, {1e6, 1e6, 1e6}};  // a tiny cell would need 1e21 cells
  const CellList sparse(far, 1e-3);
  EXPECT_GT(sparse.cell_size(), 1e-3);
  sparse.radius(far[1], 1.0, found);
  EXPECT_EQ(found, std::vector<PointIndex>{1});
}

}  // namespace

namespace {

// radius_all into reused lists (a time loop) must give exactly the fresh lists, whatever the lists held
// before: here those of a larger cloud with a larger radius.
TEST(NeighbourSearch, RadiusAllIntoReusedListsEqualsFreshLists) {
  const auto big = random_points(1500, 10);
  const auto p = random_points(700, 11);
  const std::vector<double> h_big(big.size(), 0.2), h(p.size(), 0.08);
  NeighbourLists reused = NeighbourSearch(big).radius_all(h_big);
  const NeighbourSearch search(p);
  search.radius_all(h, reused);
  const NeighbourLists fresh = search.radius_all(h);
  EXPECT_EQ(reused.offsets, fresh.offsets);
  EXPECT_EQ(reused.indices, fresh.indices);
  ASSERT_EQ(fresh.size(), p.size());
  for (std::size_t i = 0; i < p.size(); i += 53) {
    std::vector<PointIndex> sorted(fresh.of(i).begin(), fresh.of(i).end());
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, brute_radius(p, p[i], 0.08)) << "point " << i;
  }
  NeighbourLists cell_lists = CellList(big, 0.2).radius_all(h_big);
  const CellList cells(p, 0.08);
  cells.radius_all(h, cell_lists);
  EXPECT_EQ(cell_lists.offsets, fresh.offsets);  // same counts; the cell list's order differs
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::vector<PointIndex> a(cell_lists.of(i).begin(), cell_lists.of(i).end()), b(fresh.of(i).begin(), fresh.of(i).end());
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    ASSERT_EQ(a, b) << "point " << i;
  }
}

}  // namespace
