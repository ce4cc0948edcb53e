#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "cloud/cloud_quality.hpp"
#include "cloud/generators.hpp"

namespace mfsoil::cloud {
namespace {

// Normals and tangents are built from a handful of operations on unit vectors: round-off 1e-15.
constexpr double kRoundOff = 1e-14;

CuboidSpec box(double jitter = 0.0) {
  CuboidSpec s;
  s.height = 0.1;
  s.width_y = 0.06;
  s.width_z = 0.04;
  s.spacing = 0.01;
  s.jitter = jitter;
  return s;
}

CylinderSpec cylinder(double jitter = 0.0) {
  CylinderSpec s;
  s.height = 0.1;
  s.diameter = 0.1;
  s.spacing = 0.01;
  s.jitter = jitter;
  return s;
}

void expect_boundary_frames_valid(const PointCloud& c) {
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c.tag[i] == BoundaryTag::interior) {
      EXPECT_EQ(c.surfaces[i], 0) << i;
      EXPECT_EQ(c.normal[i].norm(), 0.0) << i;
      continue;
    }
    const Vector3 &n = c.normal[i], &a = c.tangent_a[i], &b = c.tangent_b[i];
    EXPECT_NEAR(n.norm(), 1.0, kRoundOff) << i;
    EXPECT_NEAR(a.dot(n), 0.0, kRoundOff) << i;
    EXPECT_NEAR(a.dot(b), 0.0, kRoundOff) << i;
    EXPECT_LT((a.cross(b) - n).norm(), kRoundOff) << i;
    const double s = c.secondary_normal[i].norm();
    EXPECT_TRUE(s == 0.0 || std::abs(s - 1.0) < kRoundOff) << i;
  }
}

TEST(CuboidGenerator, CountsFollowTheLatticeAndTags) {
  const PointCloud c = make_cuboid(box());
  // 10 x 6 x 4 steps: 11 x 7 x 5 nodes; a plate has 7 x 5; each of the 9 inner layers has 3 x 5
  // interior points and 35 - 15 on the walls.
  EXPECT_EQ(c.size(), 385u);
  const CloudQuality q = cloud_quality(c);
  EXPECT_EQ(q.count(BoundaryTag::bottom_plate), 35u);
  EXPECT_EQ(q.count(BoundaryTag::top_plate), 35u);
  EXPECT_EQ(q.count(BoundaryTag::side_wall), 9u * 20u);
  EXPECT_EQ(q.count(BoundaryTag::interior), 9u * 15u);
  EXPECT_EQ(q.count(BoundaryTag::membrane), 0u);
  for (double h : c.smoothing_length) EXPECT_DOUBLE_EQ(h, 2.5 * 0.01);
}

// A point lies on a face exactly (==) when its surface bit says so, and strictly inside otherwise, both
// for the regular lattice and when jittered (boundary points move only along their surfaces).
TEST(CuboidGenerator, PointsLieExactlyOnTheSurfacesTheyAreTaggedWith) {
  for (double jitter : {0.0, 0.3}) {
    const CuboidSpec s = box(jitter);
    const PointCloud c = make_cuboid(s);
    const double far[3] = {s.height, s.width_y, s.width_z};
    const std::uint8_t low[3] = {surface::bottom, surface::y_min, surface::z_min};
    const std::uint8_t high[3] = {surface::top, surface::y_max, surface::z_max};
    for (std::size_t i = 0; i < c.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const double x = c.position[i](k);
        EXPECT_EQ(x == 0.0, (c.surfaces[i] & low[k]) != 0) << i;
        EXPECT_EQ(x == far[k], (c.surfaces[i] & high[k]) != 0) << i;
        EXPECT_TRUE(x >= 0.0 && x <= far[k]) << i;
      }
  }
}

TEST(CuboidGenerator, NormalsAreUnitOutwardAndExactOnFaces) {
  const CuboidSpec s = box(0.2);
  const PointCloud c = make_cuboid(s);
  expect_boundary_frames_valid(c);
  const Vector3 centre(s.height / 2, s.width_y / 2, s.width_z / 2);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c.tag[i] == BoundaryTag::interior) continue;
    EXPECT_GT(c.normal[i].dot(c.position[i] - centre), 0.0) << i;
    if (c.tag[i] == BoundaryTag::bottom_plate) {
      EXPECT_EQ(c.normal[i], Vector3(-Vector3::UnitX()));
    }
    if (c.tag[i] == BoundaryTag::top_plate) {
      EXPECT_EQ(c.normal[i], Vector3(Vector3::UnitX()));
    }
    if (c.surfaces[i] == surface::y_max) {
      EXPECT_EQ(c.normal[i], Vector3(Vector3::UnitY()));
    }
    if (c.surfaces[i] == surface::z_min) {
      EXPECT_EQ(c.normal[i], Vector3(-Vector3::UnitZ()));
    }
  }
}

std::size_t find_point(const PointCloud& c, const Vector3& p) {
  for (std::size_t i = 0; i < c.size(); ++i)
    if ((c.position[i] - p).norm() < 1e-12) return i;
  ADD_FAILURE() << "no point at " << p.transpose();
  return 0;
}

// docs/cloud.md, "Edges and corners": the plate governs; the lateral normal is kept as secondary.
TEST(CuboidGenerator, PlateWinsAtEdgesAndCornersAndKeepsTheWallNormal) {
  const CuboidSpec s = box();
  const PointCloud c = make_cuboid(s);
  const double r = std::sqrt(0.5);
  const std::size_t corner = find_point(c, Vector3(0, 0, 0));
  EXPECT_EQ(c.tag[corner], BoundaryTag::bottom_plate);
  EXPECT_EQ(c.surfaces[corner], surface::bottom | surface::y_min | surface::z_min);
  EXPECT_EQ(c.normal[corner], Vector3(-Vector3::UnitX()));
  EXPECT_LT((c.secondary_normal[corner] - Vector3(0, -r, -r)).norm(), kRoundOff);

  const std::size_t plate_edge = find_point(c, Vector3(s.height, s.width_y, 0.02));
  EXPECT_EQ(c.tag[plate_edge], BoundaryTag::top_plate);
  EXPECT_EQ(c.surfaces[plate_edge], surface::top | surface::y_max);
  EXPECT_EQ(c.secondary_normal[plate_edge], Vector3(Vector3::UnitY()));

  // Where two walls meet there is no plate: the wall governs with the bisecting normal.
  const std::size_t wall_edge = find_point(c, Vector3(0.05, s.width_y, s.width_z));
  EXPECT_EQ(c.tag[wall_edge], BoundaryTag::side_wall);
  EXPECT_EQ(c.surfaces[wall_edge], surface::y_max | surface::z_max);
  EXPECT_LT((c.normal[wall_edge] - Vector3(0, r, r)).norm(), kRoundOff);
  EXPECT_EQ(c.secondary_normal[wall_edge].norm(), 0.0);

  const std::size_t face = find_point(c, Vector3(0.0, 0.03, 0.02));
  EXPECT_EQ(c.surfaces[face], surface::bottom);
  EXPECT_EQ(c.secondary_normal[face].norm(), 0.0);
}

TEST(CuboidGenerator, RegularLatticeHasUniformSpacing) {
  const CloudQuality q = cloud_quality(make_cuboid(box()));
  EXPECT_NEAR(q.min_distance, 0.01, 1e-15);
  EXPECT_NEAR(q.max_distance, 0.01, 1e-15);
}

// Two neighbours on a lattice line, each moved by at most jitter * spacing towards the other.
TEST(CuboidGenerator, JitterKeepsPointsAtLeastOneMinusTwiceJitterApart) {
  const double jitter = 0.3;
  const CloudQuality q = cloud_quality(make_cuboid(box(jitter)));
  EXPECT_GE(q.min_distance, (1 - 2 * jitter) * 0.01);
  EXPECT_LT(q.min_distance, 0.0095);  // the jitter did move points
}

TEST(CuboidGenerator, JitterIsReproducibleForASeedAndBounded) {
  const PointCloud a = make_cuboid(box(0.2)), b = make_cuboid(box(0.2)), regular = make_cuboid(box());
  CuboidSpec other = box(0.2);
  other.seed = 2;
  const PointCloud d = make_cuboid(other);
  EXPECT_EQ(a.position, b.position);
  EXPECT_NE(a.position, d.position);
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_LE((a.position[i] - regular.position[i]).cwiseAbs().maxCoeff(), 0.2 * 0.01 * (1 + 1e-12)) << i;
}

TEST(CuboidGenerator, RejectsInvalidSpecs) {
  CuboidSpec s = box();
  s.spacing = 0.0;
  EXPECT_THROW(make_cuboid(s), std::invalid_argument);
  s = box(0.5);
  EXPECT_THROW(make_cuboid(s), std::invalid_argument);
  s = box();
  s.width_z = -1;
  EXPECT_THROW(make_cuboid(s), std::invalid_argument);
}

std::size_t points_per_layer(int rings) {
  std::size_t n = 1;
  for (int k = 1; k <= rings; ++k) n += static_cast<std::size_t>(std::lround(2 * std::numbers::pi * k));
  return n;
}

TEST(CylinderGenerator, CountsFollowTheRingsAndTags) {
  const PointCloud c = make_cylinder(cylinder());
  // radius 0.05 / 0.01: 5 rings (6, 13, 19, 25, 31 points) + axis point = 95 per layer, 11 layers.
  EXPECT_EQ(points_per_layer(5), 95u);
  EXPECT_EQ(c.size(), 11u * 95u);
  const CloudQuality q = cloud_quality(c);
  EXPECT_EQ(q.count(BoundaryTag::bottom_plate), 95u);
  EXPECT_EQ(q.count(BoundaryTag::top_plate), 95u);
  EXPECT_EQ(q.count(BoundaryTag::membrane), 9u * 31u);
  EXPECT_EQ(q.count(BoundaryTag::interior), 9u * 64u);
  EXPECT_EQ(q.count(BoundaryTag::side_wall), 0u);
}

// cos^2 + sin^2 = 1 only to a few ulp: the membrane radius is exact to 4 ulp of R.
TEST(CylinderGenerator, PointsLieOnTheirSurfacesAndInsideOtherwise) {
  for (double jitter : {0.0, 0.3}) {
    const CylinderSpec s = cylinder(jitter);
    const PointCloud c = make_cylinder(s);
    const double radius = s.diameter / 2, tol = 4 * std::numeric_limits<double>::epsilon() * radius;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Vector3& p = c.position[i];
      const double r = std::hypot(p(1), p(2));
      const bool on_membrane = (c.surfaces[i] & surface::membrane) != 0;
      EXPECT_EQ(p(0) == 0.0, (c.surfaces[i] & surface::bottom) != 0) << i;
      EXPECT_EQ(p(0) == s.height, (c.surfaces[i] & surface::top) != 0) << i;
      EXPECT_TRUE(p(0) >= 0.0 && p(0) <= s.height) << i;
      if (on_membrane) {
        EXPECT_NEAR(r, radius, tol) << i;
      } else {
        EXPECT_LT(r, radius - 0.5 * 0.01) << i;  // at most ring nr - 1 plus 0.3 dr of jitter
      }
    }
  }
}

TEST(CylinderGenerator, MembraneNormalIsRadialAndPlatesWinAtTheRim) {
  const CylinderSpec s = cylinder(0.2);
  const PointCloud c = make_cylinder(s);
  expect_boundary_frames_valid(c);
  std::size_t rim = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vector3& p = c.position[i];
    const Vector3 radial = Vector3(0, p(1), p(2)).normalized();
    const bool on_membrane = (c.surfaces[i] & surface::membrane) != 0;
    if (c.tag[i] == BoundaryTag::membrane) {
      EXPECT_LT((c.normal[i] - radial).norm(), kRoundOff) << i;
      EXPECT_EQ(c.tangent_a[i], Vector3(Vector3::UnitX())) << i;
      EXPECT_EQ(c.secondary_normal[i].norm(), 0.0) << i;
    }
    if (on_membrane && (c.surfaces[i] & surface::plates)) {
      ++rim;
      EXPECT_EQ(c.tag[i], p(0) == 0.0 ? BoundaryTag::bottom_plate : BoundaryTag::top_plate) << i;
      EXPECT_EQ(c.normal[i], Vector3((p(0) == 0.0 ? -1.0 : 1.0) * Vector3::UnitX())) << i;
      EXPECT_LT((c.secondary_normal[i] - radial).norm(), kRoundOff) << i;
    }
    if (c.tag[i] != BoundaryTag::interior) {
      EXPECT_GT(c.normal[i].dot(p - Vector3(s.height / 2, 0, 0)), 0.0) << i;
    }
  }
  EXPECT_EQ(rim, 2u * 31u);
}

// Regular rings: the closest pair is on ring 2 (13 points, chord 4 dr sin(pi/13) = 0.957 dr). Jittered,
// the worst case is ring 1 (6 points): both points pulled in to radius (1 - j) dr and turned towards each
// other by j of the 60 degree step, 2 (1 - j) sin((1 - 2j) pi / 6) dr; rings, layers and the axis point
// keep larger margins (at least (1 - 2j) dr, resp. (1 - (1 + sqrt 2) j) dr).
TEST(CylinderGenerator, NoTwoPointsCloserThanAFractionOfTheSpacing) {
  const double dr = 0.01;
  EXPECT_NEAR(cloud_quality(make_cylinder(cylinder())).min_distance, 4 * dr * std::sin(std::numbers::pi / 13), 1e-15);
  const double j = 0.25;
  const CloudQuality q = cloud_quality(make_cylinder(cylinder(j)));
  EXPECT_GE(q.min_distance, 2 * (1 - j) * std::sin((1 - 2 * j) * std::numbers::pi / 6) * dr) << q.summary();
  EXPECT_GE(q.min_ratio(), 0.35) << q.summary();
}

// Spacing near the membrane comparable to the interior: the mean nearest-neighbour distance of membrane
// points within 10 % of that of interior points (rings keep the arc step within 5 % of dr).
TEST(CylinderGenerator, SpacingAtTheMembraneMatchesTheInterior) {
  CylinderSpec s = cylinder();
  s.spacing = 0.005;
  const PointCloud c = make_cylinder(s);
  const std::vector<double> d = nearest_neighbour_distances(c.position);
  double membrane = 0, interior = 0;
  std::size_t nm = 0, ni = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c.tag[i] == BoundaryTag::membrane) membrane += d[i], ++nm;
    if (c.tag[i] == BoundaryTag::interior) interior += d[i], ++ni;
  }
  EXPECT_NEAR(membrane / nm / (interior / ni), 1.0, 0.1);
}

TEST(CylinderGenerator, JitterIsReproducibleForASeed) {
  EXPECT_EQ(make_cylinder(cylinder(0.2)).position, make_cylinder(cylinder(0.2)).position);
  CylinderSpec other = cylinder(0.2);
  other.seed = 99;
  EXPECT_NE(make_cylinder(other).position, make_cylinder(cylinder(0.2)).position);
  EXPECT_NE(make_cylinder(cylinder(0.2)).position, make_cylinder(cylinder()).position);
}

TEST(CloudQuality, GridNearestNeighbourMatchesBruteForce) {
  const PointCloud c = make_cylinder(cylinder(0.3));
  const std::vector<double> d = nearest_neighbour_distances(c.position);
  for (std::size_t i = 0; i < c.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < c.size(); ++j)
      if (j != i) best = std::min(best, (c.position[i] - c.position[j]).norm());
    EXPECT_EQ(d[i], best) << i;
  }
}

TEST(CloudQuality, FindsNeighboursFarBeyondOneCell) {
  // Two clusters far apart: the nearest neighbour of the lone point is many cells away.
  std::vector<Vector3> p;
  for (int i = 0; i < 100; ++i) p.push_back(Vector3(0.001 * (i % 10), 0.001 * (i / 10), 0));
  p.push_back(Vector3(1.0, 1.0, 1.0));
  const std::vector<double> d = nearest_neighbour_distances(p);
  EXPECT_NEAR(d.back(), (Vector3(1, 1, 1) - Vector3(0.009, 0.009, 0)).norm(), 1e-15);
  EXPECT_NEAR(d.front(), 0.001, 1e-15);
}

}  // namespace
}  // namespace mfsoil::cloud
