// How healthy a cloud is: nearest-neighbour spacing statistics and points per boundary tag, for the
// quality line of a run's log and for the generator tests. Uses its own uniform cell grid (linear in the
// number of points), independent of the neighbour-search module.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "cloud/point_cloud.hpp"

namespace mfsoil::cloud {

struct CloudQuality {
  std::size_t points = 0;
  double min_distance = 0.0;   // smallest nearest-neighbour distance, m
  double mean_distance = 0.0;  // mean nearest-neighbour distance, m
  double max_distance = 0.0;   // largest nearest-neighbour distance (the biggest hole), m
  std::array<std::size_t, kTagCount> per_tag{};  // indexed by BoundaryTag
  // min / mean and max / mean: 1 for a perfect lattice; a small min ratio means crowded points, a
  // large max ratio a hole.
  double min_ratio() const { return mean_distance > 0.0 ? min_distance / mean_distance : 0.0; }
  double max_ratio() const { return mean_distance > 0.0 ? max_distance / mean_distance : 0.0; }
  std::size_t count(BoundaryTag tag) const { return per_tag[static_cast<std::size_t>(tag)]; }
  std::string summary() const;  // one line: points, distances, ratios, counts per tag
};

// Distance of every point to its nearest other point, m (infinity for a single point).
std::vector<double> nearest_neighbour_distances(const std::vector<Vector3>& positions);

CloudQuality cloud_quality(const PointCloud& cloud);

}  // namespace mfsoil::cloud
