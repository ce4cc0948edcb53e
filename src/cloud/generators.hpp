// Initial point clouds of the two lab tests: the oedometer cuboid (Sect. 5.2.1, 6.2.1) and the triaxial
// cylinder (Sect. 5.2.2, 6.2.2), axis along e1 = x. Points lie on every surface, each tagged, with exact
// outward normals and tangent pairs; edges and corners follow the rule in docs/cloud.md (plate wins, the
// lateral normal kept as secondary_normal). Generators set geometry, boundary data and the smoothing
// length only: velocity, stress, void ratio and density are zero until the scenario sets them.
#pragma once

#include <cstdint>

#include "cloud/point_cloud.hpp"

namespace mfsoil::cloud {

struct CuboidSpec {
  double height = 0.1;   // extent along e1 (axial), m: bottom plate at x = 0, top plate at x = height
  double width_y = 0.1;  // extent along e2, m: side walls at y = 0 and y = width_y
  double width_z = 0.1;  // extent along e3, m: side walls at z = 0 and z = width_z
  // Target mean spacing, m. Each extent L is cut into n = max(1, round(L / spacing)) equal steps so that
  // points fall exactly on both opposite faces; the actual spacing along that axis is L / n.
  double spacing = 0.005;
  // Random displacement of each point, per component uniform in [-jitter, jitter] times the actual
  // spacing of that axis; 0 gives the regular lattice. Components normal to a surface the point lies on
  // are not displaced, so boundary points stay on their surfaces. Must lie in [0, 0.35]: two neighbours
  // then stay at least (1 - 2 jitter) spacing apart.
  double jitter = 0.0;
  std::uint64_t seed = 1;  // seed of the jitter: the same spec gives the same cloud on every platform
  // h = smoothing_ratio x the largest actual spacing. 2.5 puts about 65 lattice points inside the support
  // sphere, so a point on a corner (an eighth of the sphere inside the sample) still has more neighbours
  // than the 10 unknowns of a quadratic 3D basis.
  double smoothing_ratio = 2.5;
};

// Points of a regular (or jittered) lattice of (ny + 1)(nx + 1)(nz + 1) nodes, in x-major order
// (x slowest). Throws std::invalid_argument on a non-positive size or spacing or a jitter out of range.
PointCloud make_cuboid(const CuboidSpec& spec);

struct CylinderSpec {
  double height = 0.1;    // extent along e1 (axial), m: bottom plate at x = 0, top plate at x = height
  double diameter = 0.1;  // m; the membrane is the mantle r = diameter / 2 about the x axis
  // Target mean spacing, m. The height is cut into n_x = max(1, round(height / spacing)) layers, the
  // radius into n_r = max(1, round(radius / spacing)) rings of radial step dr = radius / n_r; ring k
  // (radius k dr) carries round(2 pi k) points (one point on the axis for k = 0), so the spacing along a
  // ring is dr within 5 %, as in the interior, and the outermost ring lies exactly on the membrane.
  // Odd rings are turned by half their angular step so that rings do not line up into spokes.
  double spacing = 0.005;
  // As for the cuboid, in cylindrical components: axial (times dx), radial (times dr) and angular (times
  // the ring's angular step); the axis point moves in y and z (times dr). Plate points keep x, membrane
  // points keep r = radius exactly, rim points move along the rim only. In [0, 0.35]; the closest pair
  // is then on the innermost ring, at least 2 (1 - jitter) sin((1 - 2 jitter) pi / 6) dr apart.
  double jitter = 0.0;
  std::uint64_t seed = 1;
  double smoothing_ratio = 2.5;  // h = smoothing_ratio x max(dx, dr), as for the cuboid
};

// (n_x + 1) layers of the same ring pattern, layer by layer from the bottom plate.
PointCloud make_cylinder(const CylinderSpec& spec);

}  // namespace mfsoil::cloud
