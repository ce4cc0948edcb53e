#include "cloud/imported_cloud.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>

#include "cloud/cloud_quality.hpp"
#include "cloud/neighbour_search.hpp"

namespace mfsoil::cloud {

ImportedCloud import_cloud(const std::vector<Vector3>& points, const SampleShape& shape, double smoothing_ratio) {
  namespace sf = surface;
  if (points.size() < 2) throw std::invalid_argument(fmt::format("{} points are not a cloud", points.size()));
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite()) throw PointError(i, fmt::format("point {} is not finite", i));
  std::vector<double> nearest = nearest_neighbour_distances(points);
  std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2), nearest.end());
  ImportedCloud out;
  out.spacing = nearest[nearest.size() / 2];
  if (!(out.spacing > 0))
    throw std::invalid_argument("more than half of the points coincide with another point: duplicates");
  const double tolerance = kSnapTolerance * out.spacing;

  PointCloud& c = out.cloud;
  c.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vector3& x = points[i];
    if (const double d = shape.distance_outside(x); d > tolerance)
      throw PointError(i, fmt::format("point {} ({:.6g}, {:.6g}, {:.6g}) lies {:.3g} m outside the {} (tolerance {:.3g} m, "
                                      "{} of the spacing {:.3g} m)",
                                      i, x[0], x[1], x[2], d, shape.name(), tolerance, kSnapTolerance, out.spacing));
    std::uint8_t bits = shape.surfaces_near(x, tolerance);
    if ((bits & sf::membrane) && std::hypot(x[1], x[2]) == 0) bits &= static_cast<std::uint8_t>(~sf::membrane);
    c.position[i] = shape.snap(x, bits);
    c.smoothing_length[i] = smoothing_ratio * out.spacing;
    set_boundary(c, i, bits);
  }

  // Duplicates after snapping: two points near a surface may have been put onto the same spot.
  const NeighbourSearch search(c.position);
  std::vector<PointIndex> idx;
  std::vector<double> dist;
  for (std::size_t i = 0; i < c.size(); ++i) {
    search.nearest(c.position[i], 2, idx, dist);
    const std::size_t j = static_cast<std::size_t>(idx[0]) == i ? static_cast<std::size_t>(idx[1]) : static_cast<std::size_t>(idx[0]);
    const double d = (c.position[j] - c.position[i]).norm();
    if (d <= kDuplicateDistance * out.spacing)
      throw PointError(std::max(i, j), fmt::format("point {} lies {:.3g} m from point {}{}: a duplicate (closer than {} of the "
                                                   "spacing {:.3g} m)",
                                                   std::max(i, j), d, std::min(i, j),
                                                   (points[j] - points[i]).norm() > kDuplicateDistance * out.spacing ? " after snapping to the surface" : "",
                                                   kDuplicateDistance, out.spacing));
  }

  const bool cuboid = shape.kind == SampleShape::Kind::cuboid;
  const std::array<std::pair<std::uint8_t, const char*>, 6> cuboid_surfaces{
      {{sf::bottom, "bottom plate"}, {sf::top, "top plate"}, {sf::y_min, "wall y = 0"}, {sf::y_max, "wall y = width_y"},
       {sf::z_min, "wall z = 0"}, {sf::z_max, "wall z = width_z"}}};
  const std::array<std::pair<std::uint8_t, const char*>, 3> cylinder_surfaces{
      {{sf::bottom, "bottom plate"}, {sf::top, "top plate"}, {sf::membrane, "membrane"}}};
  const auto check = [&](std::uint8_t bit, const char* name) {
    const auto n = std::count_if(c.surfaces.begin(), c.surfaces.end(), [bit](std::uint8_t b) { return (b & bit) != 0; });
    if (n < kMinPointsPerSurface)
      throw std::invalid_argument(fmt::format("only {} points lie on the {} (within {:.3g} m): too sparse, the {} needs "
                                              "points on every surface",
                                              n, name, tolerance, shape.name()));
  };
  if (cuboid)
    for (const auto& [bit, name] : cuboid_surfaces) check(bit, name);
  else
    for (const auto& [bit, name] : cylinder_surfaces) check(bit, name);
  return out;
}

}  // namespace mfsoil::cloud
