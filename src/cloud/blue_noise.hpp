// Blue-noise (Poisson-disk) clouds of the two samples: points spread at random but never closer than a
// minimum distance, with no lattice structure at all. The boundary is sampled first, from the lowest
// dimension up: the cuboid's corners, then its edges (1D) and faces (2D), the cylinder's two rims (1D),
// plates and membrane (2D); then the interior (3D). Each point keeps the minimum distance of its own
// dimension to every point already placed. Boundary points lie exactly on their surfaces, tagged with
// their normals as the lattice generators tag them (cloud/shape.hpp, docs/cloud.md).
#pragma once

#include <cstdint>

#include "cloud/point_cloud.hpp"
#include "cloud/shape.hpp"

namespace mfsoil::cloud {

struct BlueNoiseSpec {
  // Target spacing, m: the cloud has about as many points per volume, per area of a surface and per
  // length of an edge as the lattice of this spacing (docs/cloud.md gives the measured ratios).
  double spacing = 0.005;
  std::uint64_t seed = 1;         // the same spec and seed give the same cloud on every platform
  double smoothing_ratio = 2.5;   // h = smoothing_ratio x spacing, as for the lattices
};

// The minimum distance between points sampled in a piece of dimension `dimension` (1: edges and rims,
// 2: surfaces, 3: the interior): radius_factor(dimension) x spacing. The factors are those at which a
// saturated Poisson-disk sampling has the lattice's density: 0.75, 0.84 and 0.90.
double blue_noise_radius(int dimension, double spacing);

// Throws std::invalid_argument on a non-positive size, spacing or smoothing ratio, or a spacing above
// half the smallest extent (radius for the cylinder).
PointCloud make_blue_noise(const SampleShape& shape, const BlueNoiseSpec& spec);

}  // namespace mfsoil::cloud
