// A cloud brought by the user (positions only, e.g. read from a file by io/point_file.hpp), made a
// sample's cloud: its boundary points found from the shape, put exactly onto their surfaces and tagged
// with their normals as the generators tag theirs (cloud/shape.hpp, docs/cloud.md "Clouds from a file").
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "cloud/point_cloud.hpp"
#include "cloud/shape.hpp"

namespace mfsoil::cloud {

// A point that cannot be part of the sample: outside the shape, a duplicate of another. point() is its
// index in the list given.
class PointError : public std::invalid_argument {
 public:
  PointError(std::size_t point, const std::string& what) : std::invalid_argument(what), point_(point) {}
  std::size_t point() const { return point_; }

 private:
  std::size_t point_;
};

// Tolerances relative to the spacing of the imported cloud (ImportedCloud::spacing).
inline constexpr double kSnapTolerance = 0.1;     // x the spacing: a point this close to a surface lies on it
inline constexpr double kDuplicateDistance = 0.01;  // x the spacing: two points this close are one point twice
inline constexpr int kMinPointsPerSurface = 3;    // fewer on a plate, wall or the membrane: too sparse

struct ImportedCloud {
  PointCloud cloud;
  double spacing = 0;  // the median nearest-neighbour distance, m
};

// Points within kSnapTolerance x spacing of a surface are moved exactly onto it (onto every surface
// within the tolerance: a rim or edge point onto both) and tagged; the rest are interior. h =
// smoothing_ratio x spacing (the scenario's operators adapt it anyway). Throws PointError for a point
// farther outside the shape than the tolerance, for two points within kDuplicateDistance x spacing of
// each other (after snapping), and std::invalid_argument for a cloud of fewer than two points or one with
// fewer than kMinPointsPerSurface points on a surface of the shape.
ImportedCloud import_cloud(const std::vector<Vector3>& points, const SampleShape& shape, double smoothing_ratio = 2.5);

}  // namespace mfsoil::cloud
