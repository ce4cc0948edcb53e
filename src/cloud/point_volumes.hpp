// The volume each point of a cloud stands for: a discrete Voronoi partition of the sample's shape. A
// fine grid of sample points over the shape is laid down, every sample inside the shape is given to its
// nearest cloud point, and a point's volume is its share of the samples, scaled so that the volumes add
// up to the shape's exact volume. It needs nothing of the cloud's structure (lattice, jittered, blue
// noise, read from a file): only the positions and the shape. docs/scenarios.md, "Measurements".
#pragma once

#include <span>
#include <vector>

#include "cloud/shape.hpp"
#include "tensor/tensor.hpp"

namespace mfsoil::cloud {

// Samples are the centres of the cells of a grid over the shape's bounding box, n_a = max(1,
// round(L_a / sample_spacing)) cells along each axis of extent L_a, so the grid fits the box exactly
// (the cuboid's samples alone then measure its volume exactly, and a lattice cloud whose spacing is a
// multiple of the cells' gets its exact Voronoi volumes). Every point must own at least one sample:
// throws std::invalid_argument naming a point that owns none (the grid is too coarse for the cloud).
std::vector<double> point_volumes(std::span<const Vector3> positions, const SampleShape& shape, double sample_spacing);

// The same with a sample spacing of (V / N)^(1/3) / 6 (about 216 samples per point), halved until every
// point owns a sample, at most twice.
std::vector<double> point_volumes(std::span<const Vector3> positions, const SampleShape& shape);

}  // namespace mfsoil::cloud
