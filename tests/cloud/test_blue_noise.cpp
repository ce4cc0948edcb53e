#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>

#include "cloud/blue_noise.hpp"
#include "cloud/cloud_quality.hpp"
#include "cloud/generators.hpp"
#include "cloud/neighbour_search.hpp"

namespace mfsoil::cloud {
namespace {

constexpr double kSpacing = 0.01;

SampleShape cube() { return SampleShape::cuboid(0.1, 0.06, 0.04); }
SampleShape cylinder() { return SampleShape::cylinder(0.1, 0.1); }

PointCloud blue(const SampleShape& shape, double spacing = kSpacing, std::uint64_t seed = 1) {
  BlueNoiseSpec spec;
  spec.spacing = spacing;
  spec.seed = seed;
  return make_blue_noise(shape, spec);
}

// The dimension of the piece a point was sampled in: 3 inside, 2 on one surface, 1 on an edge or rim,
// 0 at a cuboid corner.
int dimension(std::uint8_t bits) { return 3 - std::popcount(static_cast<unsigned>(bits)); }

// Every pair keeps the radius of the later-sampled (higher-dimensional) of its two points: brute force.
TEST(BlueNoise, EveryPairKeepsTheRadiusOfItsHigherDimensionalPoint) {
  for (const SampleShape& shape : {cube(), cylinder()}) {
    const PointCloud c = blue(shape);
    double closest = INFINITY;
    for (std::size_t i = 0; i < c.size(); ++i)
      for (std::size_t j = 0; j < i; ++j) {
        const int d = std::max(dimension(c.surfaces[i]), dimension(c.surfaces[j]));
        const double dist = (c.position[i] - c.position[j]).norm();
        closest = std::min(closest, dist);
        if (d > 0) {
          ASSERT_GE(dist, blue_noise_radius(d, kSpacing) * (1 - 1e-12)) << shape.name() << " " << i << " " << j;
        }
      }
    EXPECT_GE(closest, 0.70 * kSpacing * (1 - 1e-12)) << shape.name();
    EXPECT_EQ(cloud_quality(c).min_distance, closest);
  }
}

// Largest empty ball, probed on a grid of spacing/6 inside the sample: deep inside (at least the
// interior radius r3 from every surface) the fill guarantees r3 (1 + 1/8); near the surfaces the
// clearance band of the pieces (r/2) and the surfaces' own sampling leave at most r3 (1 + 1/8) + r3/2.
TEST(BlueNoise, NoEmptyBallLargerThanTheSamplingGuarantees) {
  const double r3 = blue_noise_radius(3, kSpacing);
  for (const SampleShape& shape : {cube(), cylinder()}) {
    const PointCloud c = blue(shape);
    const NeighbourSearch search(c.position);
    std::vector<PointIndex> idx;
    std::vector<double> dist;
    double deep = 0, near = 0;
    const double step = kSpacing / 6;
    const double ly = shape.kind == SampleShape::Kind::cuboid ? shape.width_y : 2 * shape.radius;
    const double lz = shape.kind == SampleShape::Kind::cuboid ? shape.width_z : 2 * shape.radius;
    const Vector3 lo = shape.kind == SampleShape::Kind::cuboid ? Vector3::Zero() : Vector3(0, -shape.radius, -shape.radius);
    for (double x = 0; x <= shape.height; x += step)
      for (double y = 0; y <= ly; y += step)
        for (double z = 0; z <= lz; z += step) {
          const Vector3 p = lo + Vector3(x, y, z);
          if (shape.distance_outside(p) > 0) continue;
          search.nearest(p, 1, idx, dist);
          const bool is_deep = shape.surfaces_near(p, r3) == 0;
          (is_deep ? deep : near) = std::max(is_deep ? deep : near, dist[0]);
        }
    EXPECT_LE(deep, r3 * (1 + 1.0 / 8)) << shape.name();
    EXPECT_LE(near, r3 * (1 + 1.0 / 8) + r3 / 2) << shape.name();
    std::printf("[ measured ] %s: largest empty ball %.3f r3 deep inside, %.3f r3 near the surfaces\n", shape.name(),
                deep / r3, near / r3);
  }
}

// Tagged points lie exactly on their surfaces with the boundary data of the lattice generators' rule
// (cloud/shape.hpp); untagged points keep half their radius from every surface.
TEST(BlueNoise, BoundaryPointsLieOnTheirSurfacesWithExactNormals) {
  for (const SampleShape& shape : {cube(), cylinder()}) {
    const PointCloud c = blue(shape);
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Vector3& x = c.position[i];
      ASSERT_LE(shape.distance_outside(x), 1e-16) << i;  // R (cos t, sin t) may lie an ulp outside R
      const std::uint8_t bits = c.surfaces[i];
      if (bits == 0) {
        EXPECT_EQ(shape.surfaces_near(x, 0.5 * blue_noise_radius(3, kSpacing) * (1 - 1e-9)), 0) << i;
        EXPECT_EQ(c.tag[i], BoundaryTag::interior);
        EXPECT_EQ(c.normal[i].norm(), 0.0);
        continue;
      }
      EXPECT_EQ(shape.surfaces_near(x, 1e-15), bits) << i;
      EXPECT_LE((shape.snap(x, bits) - x).norm(), 1e-16) << i;  // exactly on the flat surfaces, an ulp on the membrane
      PointCloud expected;
      expected.resize(1);
      expected.position[0] = x;
      set_boundary(expected, 0, bits);
      EXPECT_EQ(c.tag[i], expected.tag[0]);
      EXPECT_LT((c.normal[i] - expected.normal[0]).norm(), 1e-15) << i;
      EXPECT_LT((c.secondary_normal[i] - expected.secondary_normal[0]).norm(), 1e-15) << i;
      EXPECT_NEAR(c.normal[i].norm(), 1.0, 1e-15);
      EXPECT_LT((c.tangent_a[i].cross(c.tangent_b[i]) - c.normal[i]).norm(), 1e-14);
      if (bits & surface::plates) {
        EXPECT_EQ(std::abs(c.normal[i][0]), 1.0) << i;
      }
      if (c.tag[i] == BoundaryTag::membrane) {
        const Vector3 radial = Vector3(0, x[1], x[2]).normalized();
        EXPECT_LT((c.normal[i] - radial).norm(), 1e-15) << i;
      }
    }
    const CloudQuality q = cloud_quality(c);
    for (const BoundaryTag t : {BoundaryTag::interior, BoundaryTag::bottom_plate, BoundaryTag::top_plate})
      EXPECT_GT(q.count(t), 20u) << to_string(t);
    EXPECT_GT(q.count(shape.kind == SampleShape::Kind::cuboid ? BoundaryTag::side_wall : BoundaryTag::membrane), 50u);
  }
}

TEST(BlueNoise, EdgesAndRimsAreSampledWithBothSurfaces) {
  const PointCloud c = blue(cube());
  int corners = 0, edges = 0;
  for (const std::uint8_t bits : c.surfaces) {
    corners += dimension(bits) == 0;
    edges += dimension(bits) == 1 && bits != 0;
  }
  EXPECT_EQ(corners, 8);
  EXPECT_GT(edges, 12 * 3);
  const PointCloud y = blue(cylinder());
  int rim = 0;
  for (std::size_t i = 0; i < y.size(); ++i)
    if ((y.surfaces[i] & surface::membrane) && (y.surfaces[i] & surface::plates)) {
      ++rim;
      EXPECT_NE(y.tag[i], BoundaryTag::membrane);  // the plate wins at the rim
      EXPECT_LT((y.secondary_normal[i] - Vector3(0, y.position[i][1], y.position[i][2]).normalized()).norm(), 1e-15);
    }
  EXPECT_GT(rim, 2 * 25);  // 2 pi 0.05 m / 0.01 m = 31 per rim on the lattice
}

TEST(BlueNoise, TheSameSeedGivesTheSameCloudAndAnotherAnother) {
  const PointCloud a = blue(cylinder(), kSpacing, 7), b = blue(cylinder(), kSpacing, 7), c = blue(cylinder(), kSpacing, 8);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.surfaces, b.surfaces);
  EXPECT_NE(a.position, c.position);
}

// Points per volume close to the lattice's at the same spacing: measured within 2.5 % (table in
// docs/cloud.md); asserted within 5 %, which a radius off by 2 % in 3D would break.
TEST(BlueNoise, PointCountsAreThoseOfTheLatticeOfTheSameSpacing) {
  for (const double s : {0.01, 0.005}) {
    CylinderSpec cs;
    cs.spacing = s;
    CuboidSpec qs;
    qs.spacing = s;
    const double cyl = double(blue(SampleShape::cylinder(0.1, 0.1), s).size()) / double(make_cylinder(cs).size());
    const double box = double(blue(SampleShape::cuboid(0.1, 0.1, 0.1), s).size()) / double(make_cuboid(qs).size());
    EXPECT_NEAR(cyl, 1.0, 0.05) << s;
    EXPECT_NEAR(box, 1.0, 0.05) << s;
    std::printf("[ measured ] spacing %g: blue-noise / lattice points: cylinder %.4f, cube %.4f\n", s, cyl, box);
  }
}

TEST(BlueNoise, RejectsBadSpecs) {
  BlueNoiseSpec spec;
  spec.spacing = 0;
  EXPECT_THROW(make_blue_noise(cube(), spec), std::invalid_argument);
  spec.spacing = 0.03;  // above half of width_z = 0.04
  EXPECT_THROW(make_blue_noise(cube(), spec), std::invalid_argument);
  spec.spacing = 0.01;
  spec.smoothing_ratio = -1;
  EXPECT_THROW(make_blue_noise(cube(), spec), std::invalid_argument);
}

}  // namespace
}  // namespace mfsoil::cloud
