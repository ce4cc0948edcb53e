// The shape of a sample, axis e1 = x: the oedometer's cuboid [0, height] x [0, width_y] x [0, width_z]
// or the triaxial cylinder of the given radius about the x axis, 0 <= x <= height. It answers which
// surfaces a point lies on, puts a point exactly onto them, and sets a boundary point's tag, normals and
// tangents by the rule of docs/cloud.md ("Edges and corners"). Every cloud of a sample, lattice,
// blue-noise or read from a file, gets its boundary data here.
#pragma once

#include <cstdint>

#include "cloud/point_cloud.hpp"

namespace mfsoil::cloud {

struct SampleShape {
  enum class Kind { cuboid, cylinder };
  Kind kind = Kind::cuboid;
  double height = 0.1;   // along e1: bottom plate x = 0, top plate x = height
  double width_y = 0.1;  // cuboid
  double width_z = 0.1;  // cuboid
  double radius = 0.05;  // cylinder

  static SampleShape cuboid(double height, double width_y, double width_z);
  static SampleShape cylinder(double height, double diameter);
  const char* name() const { return kind == Kind::cuboid ? "cuboid" : "cylinder"; }

  double volume() const;
  bool contains(const Vector3& x) const;  // boundary included
  // How far x lies outside the shape, m (0 inside or on it): the Euclidean distance to the shape.
  double distance_outside(const Vector3& x) const;
  // The bits (cloud::surface) of every surface within `tolerance` of x (x inside or outside).
  std::uint8_t surfaces_near(const Vector3& x, double tolerance) const;
  // x moved exactly onto every surface in `bits`: plates and walls set their coordinate, the membrane
  // scales (y, z) to the radius. The point must not lie on the axis if bits has the membrane.
  Vector3 snap(const Vector3& x, std::uint8_t bits) const;
};

// Boundary data of point i from the surfaces it lies on (bits of cloud::surface): tag, normal, tangents
// and secondary normal, by the rule of docs/cloud.md. `radial` is the outward unit radial direction
// (0, cos t, sin t) of a point on the membrane, unused otherwise.
void set_boundary(PointCloud& cloud, std::size_t i, std::uint8_t bits, const Vector3& radial);

// The same with the radial direction taken from the point's position (a point on the membrane).
void set_boundary(PointCloud& cloud, std::size_t i, std::uint8_t bits);

}  // namespace mfsoil::cloud
