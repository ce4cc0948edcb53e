// The SampleShape of a generator's spec, for the tests of the point volumes and the boundary surface.
#pragma once

#include "cloud/generators.hpp"
#include "cloud/shape.hpp"

namespace mfsoil::cloud::test {

inline SampleShape shape_of(const CuboidSpec& s) { return SampleShape::cuboid(s.height, s.width_y, s.width_z); }
inline SampleShape shape_of(const CylinderSpec& s) { return SampleShape::cylinder(s.height, s.diameter); }

}  // namespace mfsoil::cloud::test
