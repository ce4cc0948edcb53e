#include <gtest/gtest.h>

#include <fmt/format.h>

#include <string>

#include "cloud/generators.hpp"
#include "cloud/imported_cloud.hpp"

namespace mfsoil::cloud {
namespace {

std::vector<Vector3> lattice_points() {
  CylinderSpec s;
  s.spacing = 0.0167;
  return make_cylinder(s).position;
}

const SampleShape kShape = SampleShape::cylinder(0.1, 0.1);

std::string error_of(const std::vector<Vector3>& points, std::size_t* point = nullptr) {
  try {
    import_cloud(points, kShape);
  } catch (const PointError& e) {
    if (point) *point = e.point();
    return e.what();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// Points within a tenth of the spacing of a surface are put onto it and tagged; beyond, they stay inside.
TEST(ImportedCloud, PointsNearASurfaceAreSnappedOntoItAndTagged) {
  std::vector<Vector3> p = lattice_points();
  const ImportedCloud exact = import_cloud(p, kShape);
  const double s = exact.spacing;
  EXPECT_GE(s, 0.01595 - 1e-5);  // between the lattice's closest pairs (on ring 2) and its layer step
  EXPECT_LE(s, 0.0167 + 1e-5);
  const std::size_t top = p.size() - 1;  // the last point: on the top rim
  p[top] += Vector3(-0.09 * s, 0, 0) + 0.05 * s * Vector3(0, p[top][1], p[top][2]).normalized();
  p[0][0] += 0.09 * s;  // the bottom plate's axis point, lifted
  const ImportedCloud c = import_cloud(p, kShape);
  EXPECT_EQ(c.cloud.surfaces, exact.cloud.surfaces);
  EXPECT_LT((c.cloud.position[top] - exact.cloud.position[top]).norm(), 1e-15);
  EXPECT_EQ(c.cloud.position[0][0], 0.0);
  p[0][0] = 0.11 * s;  // beyond the tolerance: interior
  EXPECT_EQ(import_cloud(p, kShape).cloud.tag[0], BoundaryTag::interior);
}

TEST(ImportedCloud, APointOutsideTheShapeIsNamed) {
  std::vector<Vector3> p = lattice_points();
  p[40] = Vector3(0.05, 0.06, 0.0);
  std::size_t point = 0;
  const std::string e = error_of(p, &point);
  EXPECT_EQ(point, 40u);
  EXPECT_NE(e.find("point 40 (0.05, 0.06, 0) lies 0.01 m outside the cylinder"), std::string::npos) << e;
  p[40] = Vector3(-0.002, 0.0, 0.0);  // below the bottom plate, beyond a tenth of the spacing
  EXPECT_NE(error_of(p, &point).find("outside the cylinder"), std::string::npos);
}

TEST(ImportedCloud, DuplicatesAreNamedEvenWhenSnappingMakesThem) {
  std::vector<Vector3> p = lattice_points();
  p.push_back(p[100]);
  std::size_t point = 0;
  std::string e = error_of(p, &point);
  EXPECT_EQ(point, p.size() - 1);
  EXPECT_NE(e.find(fmt::format("point {} lies 0 m from point 100: a duplicate", p.size() - 1)), std::string::npos) << e;
  p.back() = p[0] + Vector3(0.05 * 0.0167, 0, 0);  // above the bottom plate's axis point: snapped onto it
  e = error_of(p, &point);
  EXPECT_NE(e.find("after snapping to the surface"), std::string::npos) << e;
}

TEST(ImportedCloud, ACloudWithoutPointsOnASurfaceIsTooSparse) {
  std::vector<Vector3> p;
  for (const Vector3& x : lattice_points())
    if (x[0] < 0.09) p.push_back(x);  // no top plate
  EXPECT_NE(error_of(p).find("only 0 points lie on the top plate"), std::string::npos) << error_of(p);
  EXPECT_NE(error_of({Vector3::Zero()}).find("1 points are not a cloud"), std::string::npos);
}

}  // namespace
}  // namespace mfsoil::cloud
