// The SampleShape of a generator's spec, for the tests of the point volumes and the boundary surface.
#pragma once

#include "cloud/generators.hpp"
#include "cloud/point_volumes.hpp"

namespace mfsoil::cloud::test {

inline SampleShape shape_of(const CuboidSpec& s) {
  SampleShape shape;
  shape.kind = SampleShape::Kind::cuboid;
  shape.height = s.height;
  shape.width_y = s.width_y;
  shape.width_z = s.width_z;
  return shape;
}

inline SampleShape shape_of(const CylinderSpec& s) {
  SampleShape shape;
  shape.kind = SampleShape::Kind::cylinder;
  shape.height = s.height;
  shape.radius = s.diameter / 2;
  return shape;
}

}  // namespace mfsoil::cloud::test
