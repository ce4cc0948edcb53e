// A closed triangulated surface through the boundary points of a sample, built once on the initial
// cloud and then Lagrangian: the triangles keep their three points, so the surface follows the points
// as they move, and the volume it encloses (divergence theorem) is the sample's volume as the boundary
// points see it. Each face of the sample (the membrane and the two plates of the cylinder, the six faces
// of the cuboid) is triangulated by a 2D Delaunay triangulation (Qhull) in its own parameter plane;
// faces share their rim points, so the surface is watertight. docs/scenarios.md, "Measurements".
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "cloud/point_cloud.hpp"
#include "cloud/point_volumes.hpp"

namespace mfsoil::cloud {

struct SurfaceMesh {
  // Point indices of every triangle, counter-clockwise seen from outside (the normal (b - a) x (c - a)
  // points out of the sample).
  std::vector<std::array<std::size_t, 3>> triangles;
  std::vector<std::uint8_t> face;  // the surface bit (cloud::surface) of each triangle's face
};

// The Delaunay triangles of points in a plane (Qhull, options "d Qbb Qc Qz Q12 Qt"), as index triples
// into uv, in no particular orientation. Throws std::runtime_error if Qhull fails or leaves a point out.
std::vector<std::array<std::size_t, 3>> delaunay_triangles(std::span<const Eigen::Vector2d> uv);

// The boundary surface of the initial cloud of `shape`, from the points' `surfaces` bits: the cylinder's
// plates in (y, z) and its membrane (rims included) in the conformal annulus e^(x/R) (cos t, sin t),
// t = atan2(z, y), which has no seam; the cuboid's faces in their two in-plane coordinates. Throws
// std::runtime_error if a face has fewer than three points or the surface is not closed.
SurfaceMesh triangulate_boundary(const PointCloud& cloud, const SampleShape& shape);

// Throws std::runtime_error naming an edge that is not shared by exactly two triangles of opposite
// sense (a hole, a fold or a triangle turned the wrong way).
void check_closed(const SurfaceMesh& mesh);

// The volume enclosed, V = (1/6) sum over triangles of a . (b x c) (divergence theorem), at the given
// positions of the points.
double enclosed_volume(const SurfaceMesh& mesh, std::span<const Vector3> positions);

// Area of one triangle at the given positions.
double triangle_area(const std::array<std::size_t, 3>& t, std::span<const Vector3> positions);

}  // namespace mfsoil::cloud
