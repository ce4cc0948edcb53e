#include "cloud/point_volumes.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "cloud/neighbour_search.hpp"

namespace mfsoil::cloud {

namespace {

// Sample counts of every point, or the index of a point that got none (-1 when all got some).
long count_samples(const NeighbourSearch& search, const SampleShape& shape, double spacing, std::vector<long>& count) {
  const Vector3 lower = shape.kind == SampleShape::Kind::cuboid ? Vector3(0, 0, 0) : Vector3(0, -shape.radius, -shape.radius);
  const Vector3 extent = shape.kind == SampleShape::Kind::cuboid
                             ? Vector3(shape.height, shape.width_y, shape.width_z)
                             : Vector3(shape.height, 2 * shape.radius, 2 * shape.radius);
  std::array<long, 3> cells{};
  Vector3 step;
  for (int a = 0; a < 3; ++a) {
    cells[static_cast<std::size_t>(a)] = std::max(1L, std::lround(extent[a] / spacing));
    step[a] = extent[a] / double(cells[static_cast<std::size_t>(a)]);
  }
  std::fill(count.begin(), count.end(), 0L);
  std::vector<PointIndex> nearest;
  std::vector<double> distance;
  for (long i = 0; i < cells[0]; ++i)
    for (long j = 0; j < cells[1]; ++j)
      for (long k = 0; k < cells[2]; ++k) {
        const Vector3 x = lower + Vector3((double(i) + 0.5) * step[0], (double(j) + 0.5) * step[1], (double(k) + 0.5) * step[2]);
        if (!shape.contains(x)) continue;
        search.nearest(x, 1, nearest, distance);
        ++count[static_cast<std::size_t>(nearest[0])];
      }
  const auto empty = std::find(count.begin(), count.end(), 0L);
  return empty == count.end() ? -1 : static_cast<long>(empty - count.begin());
}

std::vector<double> scaled(const std::vector<long>& count, double volume) {
  long total = 0;
  for (const long c : count) total += c;
  std::vector<double> v(count.size());
  for (std::size_t i = 0; i < count.size(); ++i) v[i] = volume * double(count[i]) / double(total);
  return v;
}

}  // namespace

std::vector<double> point_volumes(std::span<const Vector3> positions, const SampleShape& shape, double sample_spacing) {
  if (positions.empty()) throw std::invalid_argument("point volumes: the cloud has no points");
  if (!(sample_spacing > 0)) throw std::invalid_argument("point volumes: the sample spacing must be > 0");
  const NeighbourSearch search(positions);
  std::vector<long> count(positions.size());
  if (const long p = count_samples(search, shape, sample_spacing, count); p >= 0)
    throw std::invalid_argument(fmt::format("point volumes: point {} owns no sample at a sample spacing of {:g} m", p,
                                            sample_spacing));
  return scaled(count, shape.volume());
}

std::vector<double> point_volumes(std::span<const Vector3> positions, const SampleShape& shape) {
  if (positions.empty()) throw std::invalid_argument("point volumes: the cloud has no points");
  const NeighbourSearch search(positions);
  std::vector<long> count(positions.size());
  double spacing = std::cbrt(shape.volume() / double(positions.size())) / 6.0;
  for (int refinement = 0;; ++refinement, spacing /= 2) {
    const long p = count_samples(search, shape, spacing, count);
    if (p < 0) return scaled(count, shape.volume());
    if (refinement == 2)
      throw std::invalid_argument(fmt::format(
          "point volumes: point {} at ({:.4g}, {:.4g}, {:.4g}) m owns no sample even at a sample spacing of {:g} m "
          "(a point outside the sample, or two points almost on top of each other)",
          p, positions[static_cast<std::size_t>(p)][0], positions[static_cast<std::size_t>(p)][1],
          positions[static_cast<std::size_t>(p)][2], spacing));
  }
}

}  // namespace mfsoil::cloud
