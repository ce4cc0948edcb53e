// The boundary surface of a sample (cloud::triangulate_boundary): closed on regular and jittered clouds,
// enclosing exactly the polyhedron the boundary points span (the N-gon prism of a regular cylinder, the
// cuboid itself), converging to pi R^2 H at the polygon's second order, and following the points when
// they move (a barrel against its analytic volume).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>

#include "cloud/generators.hpp"
#include "sample_shapes.hpp"
#include "cloud/surface_mesh.hpp"

namespace mfsoil::cloud {
namespace {

CylinderSpec cylinder(double spacing, double jitter = 0.0) {
  CylinderSpec s;
  s.spacing = spacing;
  s.jitter = jitter;
  return s;
}

std::size_t boundary_points(const PointCloud& c) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < c.size(); ++i) n += c.surfaces[i] != 0;
  return n;
}

void expect_every_boundary_point_a_vertex(const PointCloud& c, const SurfaceMesh& mesh) {
  std::set<std::size_t> vertices;
  for (const auto& t : mesh.triangles) vertices.insert(t.begin(), t.end());
  EXPECT_EQ(vertices.size(), boundary_points(c));
  for (const std::size_t i : vertices) EXPECT_NE(c.surfaces[i], 0) << "interior point " << i << " in the surface";
}

// The regular cylinder's membrane points of every layer are the same N-gon (N = round(2 pi n_r)), so
// the surface is the N-gon prism: V = (N / 2) R^2 sin(2 pi / N) H exactly, and its error against the
// cylinder falls as (2 pi / N)^2 / 6: by (N' / N)^2 from one cloud to the next (13, 25, 50 points a ring).
TEST(SurfaceMesh, EnclosesThePrismOfTheRegularCylinderAndConvergesAtThePolygonsOrder) {
  double previous_error = 0, previous_n = 0;
  for (const double spacing : {0.025, 0.0125, 0.00625}) {
    const CylinderSpec spec = cylinder(spacing);
    const PointCloud c = make_cylinder(spec);
    const SurfaceMesh mesh = triangulate_boundary(c, test::shape_of(spec));
    expect_every_boundary_point_a_vertex(c, mesh);
    const double radius = spec.diameter / 2;
    const double n = std::round(2 * std::numbers::pi * std::round(radius / spacing));
    const double prism = n / 2 * radius * radius * std::sin(2 * std::numbers::pi / n) * spec.height;
    const double volume = enclosed_volume(mesh, c.position);
    EXPECT_NEAR(volume, prism, 1e-12 * prism) << spacing;
    const double error = 1 - volume / (std::numbers::pi * radius * radius * spec.height);
    std::printf("spacing %.5f: %zu triangles, N = %.0f, 1 - V / (pi R^2 H) = %.3e", spacing, mesh.triangles.size(), n, error);
    if (previous_error > 0) {
      const double expected = (n / previous_n) * (n / previous_n);
      std::printf(", ratio %.2f (N'^2 / N^2 = %.2f)", previous_error / error, expected);
      EXPECT_NEAR(previous_error / error, expected, 0.05 * expected);
    }
    std::printf("\n");
    previous_error = error;
    previous_n = n;
  }
}

// check_closed passes inside triangulate_boundary; the cuboid's planar faces enclose it exactly.
TEST(SurfaceMesh, IsClosedOnJitteredCloudsAndEnclosesTheCuboidExactly) {
  CuboidSpec box;
  box.height = 0.1;
  box.width_y = 0.06;
  box.width_z = 0.04;
  box.spacing = 0.01;
  box.jitter = 0.35;
  const PointCloud c = make_cuboid(box);
  const SampleShape shape = test::shape_of(box);
  const SurfaceMesh mesh = triangulate_boundary(c, shape);
  expect_every_boundary_point_a_vertex(c, mesh);
  EXPECT_NEAR(enclosed_volume(mesh, c.position), shape.volume(), 1e-14);
  const CylinderSpec spec = cylinder(0.01, 0.35);
  const PointCloud jittered = make_cylinder(spec);
  const SurfaceMesh tube = triangulate_boundary(jittered, test::shape_of(spec));
  expect_every_boundary_point_a_vertex(jittered, tube);
  const double v = enclosed_volume(tube, jittered.position) / test::shape_of(spec).volume();
  EXPECT_LT(v, 1.0);  // inscribed
  EXPECT_GT(v, 0.97);
}

TEST(SurfaceMesh, AHoleIsFound) {
  const CylinderSpec spec = cylinder(0.025);
  const PointCloud c = make_cylinder(spec);
  SurfaceMesh mesh = triangulate_boundary(c, test::shape_of(spec));
  mesh.triangles.pop_back();
  EXPECT_THROW(check_closed(mesh), std::runtime_error);
}

// The points moved as a barrel, r -> r (1 + a sin(pi x / H)) with x kept: V / V0 = 1 + 4 a / pi + a^2 / 2.
// Each layer's polygon is scaled, so the polygon's error cancels in V / V0 and what is left is the
// chord between layers, whose mean shortfall a R (pi dx / H)^2 / 12 (2 / pi) in r gives a relative
// volume error of about a (pi dx / H)^2 / (3 pi): 5.2e-4 at dx = H / 10, a = 0.05 (measured 5.45e-4).
TEST(SurfaceMesh, FollowsTheBoundaryPointsOfABarrel) {
  const CylinderSpec spec = cylinder(0.01);
  PointCloud c = make_cylinder(spec);
  const SurfaceMesh mesh = triangulate_boundary(c, test::shape_of(spec));
  const double v0 = enclosed_volume(mesh, c.position), a = 0.05, h = spec.height;
  for (Vector3& x : c.position) {
    const double stretch = 1 + a * std::sin(std::numbers::pi * x[0] / h);
    x[1] *= stretch;
    x[2] *= stretch;
  }
  const double ratio = enclosed_volume(mesh, c.position) / v0, exact = 1 + 4 * a / std::numbers::pi + a * a / 2;
  const double estimate = a * std::pow(std::numbers::pi * 0.1, 2) / (3 * std::numbers::pi);
  std::printf("barrel a = %.2f: V / V0 %.6f, exact %.6f, error %.2e (estimate %.2e)\n", a, ratio, exact,
              exact - ratio, estimate);
  EXPECT_GT(exact - ratio, 0.0);  // chords lie inside the convex profile
  EXPECT_LT(exact - ratio, 1.5 * estimate);
}

}  // namespace
}  // namespace mfsoil::cloud
