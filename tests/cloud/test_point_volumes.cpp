// The discrete Voronoi partition of a sample's volume among its points (cloud::point_volumes): exact on
// a lattice whose spacing the sample grid divides, adding up to the shape's volume on any cloud, and
// converging as the sample grid is refined.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "cloud/generators.hpp"
#include "sample_shapes.hpp"
#include "cloud/point_volumes.hpp"

namespace mfsoil::cloud {
namespace {

double sum(const std::vector<double>& v) {
  double s = 0;
  for (const double x : v) s += x;
  return s;
}

// On the regular lattice of the cuboid the Voronoi cell of a node is the box around it, halved at each
// face the node lies on: d^3 inside, d^3 / 2 on a face, / 4 on an edge, / 8 at a corner. With sample
// cells of d / 4 no sample is equidistant from two nodes and every cell is counted exactly.
TEST(PointVolumes, AreTheExactVoronoiCellsOnARegularLattice) {
  CuboidSpec spec;
  spec.height = 0.1;
  spec.width_y = 0.06;
  spec.width_z = 0.04;
  spec.spacing = 0.01;
  const PointCloud c = make_cuboid(spec);
  const std::vector<double> v = point_volumes(c.position, test::shape_of(spec), spec.spacing / 4);
  const double d = spec.spacing;
  const auto share = [&](double x, double length) {
    return std::abs(x) < 1e-12 || std::abs(x - length) < 1e-12 ? 0.5 : 1.0;
  };
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vector3& x = c.position[i];
    const double exact = d * d * d * share(x[0], spec.height) * share(x[1], spec.width_y) * share(x[2], spec.width_z);
    EXPECT_NEAR(v[i], exact, 1e-12 * exact) << i;
  }
}

// The cylinder's lattice repeats one cross-section on every layer: a layer's points share pi R^2 dx
// between them, the plate layers half of that.
TEST(PointVolumes, ShareTheCylinderLayerByLayerOnItsLattice) {
  CylinderSpec spec;
  spec.spacing = 0.0125;
  const PointCloud c = make_cylinder(spec);
  const double dx = spec.height / 8, radius = spec.diameter / 2;
  const std::vector<double> v = point_volumes(c.position, test::shape_of(spec), dx / 4);
  std::vector<double> layer(9, 0.0);
  for (std::size_t i = 0; i < c.size(); ++i) layer[static_cast<std::size_t>(std::lround(c.position[i][0] / dx))] += v[i];
  const double full = std::numbers::pi * radius * radius * dx;
  for (std::size_t k = 0; k < layer.size(); ++k)
    EXPECT_NEAR(layer[k], (k == 0 || k == 8 ? 0.5 : 1.0) * full, 1e-12 * full) << "layer " << k;
}

// Jittered lattices and a cloud that is no lattice at all (uniform random points in the cylinder): the
// volumes add up to the shape's volume exactly (the scaling), every point owns some, and halving the
// sample spacing changes a point's volume by a few per cent at most on average (the sampling error of
// a cell's boundary, about one sample layer in 6 to 12 per cell edge).
TEST(PointVolumes, AddUpToTheVolumeAndConvergeOnAnyCloud) {
  CuboidSpec box;
  box.spacing = 0.02;
  box.jitter = 0.35;
  CylinderSpec cyl;
  cyl.spacing = 0.02;
  cyl.jitter = 0.35;
  const SampleShape cylinder = test::shape_of(cyl);
  std::vector<Vector3> random;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  while (random.size() < 300) {
    const Vector3 x(0.05 * (1 + u(rng)), 0.05 * u(rng), 0.05 * u(rng));
    if (cylinder.contains(x)) random.push_back(x);
  }
  const struct {
    const char* name;
    std::vector<Vector3> points;
    SampleShape shape;
  } clouds[] = {{"jittered cuboid", make_cuboid(box).position, test::shape_of(box)},
                {"jittered cylinder", make_cylinder(cyl).position, cylinder},
                {"random points in the cylinder", random, cylinder}};
  for (const auto& cloud : clouds) {
    const std::vector<double> v = point_volumes(cloud.points, cloud.shape);
    EXPECT_NEAR(sum(v), cloud.shape.volume(), 1e-13 * cloud.shape.volume()) << cloud.name;
    const double spacing = std::cbrt(cloud.shape.volume() / double(cloud.points.size())) / 6.0;
    const std::vector<double> fine = point_volumes(cloud.points, cloud.shape, spacing / 2);
    double change = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      EXPECT_GT(v[i], 0.0) << cloud.name << " point " << i;
      change += std::abs(v[i] - fine[i]) / fine[i];
    }
    change /= double(v.size());
    std::printf("%s: %zu points, mean change of a volume when the sample spacing is halved %.4f\n", cloud.name,
                v.size(), change);
    EXPECT_LT(change, 0.05) << cloud.name;
  }
}

TEST(PointVolumes, APointOutsideTheShapeIsNamed) {
  SampleShape shape;  // the 0.1 m cube
  const std::vector<Vector3> x{{0.05, 0.05, 0.05}, {0.06, 0.05, 0.05}, {0.5, 0.5, 0.5}};
  try {
    point_volumes(x, shape);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("point 2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mfsoil::cloud
