#include "cloud/cloud_quality.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace mfsoil::cloud {
namespace {

// Points bucketed by a uniform grid of cubic cells (a counting sort), about one point per cell.
class CellGrid {
 public:
  explicit CellGrid(const std::vector<Vector3>& positions) : positions_(positions) {
    lo_ = hi_ = positions.front();
    for (const Vector3& p : positions) {
      lo_ = lo_.cwiseMin(p);
      hi_ = hi_.cwiseMax(p);
    }
    // Flat or degenerate clouds: floor each extent at 1e-3 of the largest so the cell stays finite.
    const Vector3 extent = (hi_ - lo_).cwiseMax(1e-3 * (hi_ - lo_).maxCoeff()).cwiseMax(1e-300);
    cell_ = std::cbrt(extent.prod() / static_cast<double>(positions.size()));
    for (int k = 0; k < 3; ++k) dims_(k) = static_cast<long>(std::floor((hi_(k) - lo_(k)) / cell_)) + 1;
    const std::size_t cells = static_cast<std::size_t>(dims_.prod());
    start_.assign(cells + 1, 0);
    cell_of_.resize(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) {
      cell_of_[i] = linear(cell(positions[i]));
      ++start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    points_.resize(positions.size());
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < positions.size(); ++i) points_[fill[cell_of_[i]]++] = i;
  }

  // Searches shells of cells of growing Chebyshev radius s around the cell of point i; every point
  // outside shell s is farther than s * cell, so the search stops once the best distance is below that.
  double nearest_distance(std::size_t i) const {
    const Eigen::Matrix<long, 3, 1> c = cell(positions_[i]);
    double best2 = std::numeric_limits<double>::infinity();
    const long max_shell = dims_.maxCoeff();
    for (long s = 0; s <= max_shell; ++s) {
      for (long a = c(0) - s; a <= c(0) + s; ++a)
        for (long b = c(1) - s; b <= c(1) + s; ++b)
          for (long d = c(2) - s; d <= c(2) + s; ++d) {
            const bool on_shell = std::max({std::abs(a - c(0)), std::abs(b - c(1)), std::abs(d - c(2))}) == s;
            if (!on_shell || a < 0 || b < 0 || d < 0 || a >= dims_(0) || b >= dims_(1) || d >= dims_(2)) continue;
            const std::size_t l = linear({a, b, d});
            for (std::size_t q = start_[l]; q < start_[l + 1]; ++q) {
              const std::size_t j = points_[q];
              if (j != i) best2 = std::min(best2, (positions_[j] - positions_[i]).squaredNorm());
            }
          }
      if (best2 <= (s * cell_) * (s * cell_)) break;
    }
    return std::sqrt(best2);
  }

 private:
  Eigen::Matrix<long, 3, 1> cell(const Vector3& p) const {
    Eigen::Matrix<long, 3, 1> c;
    for (int k = 0; k < 3; ++k) c(k) = std::clamp(static_cast<long>(std::floor((p(k) - lo_(k)) / cell_)), 0L, dims_(k) - 1);
    return c;
  }
  std::size_t linear(const Eigen::Matrix<long, 3, 1>& c) const {
    return static_cast<std::size_t>((c(0) * dims_(1) + c(1)) * dims_(2) + c(2));
  }

  const std::vector<Vector3>& positions_;
  Vector3 lo_, hi_;
  double cell_ = 0.0;
  Eigen::Matrix<long, 3, 1> dims_;
  std::vector<std::size_t> start_, points_, cell_of_;
};

}  // namespace

std::vector<double> nearest_neighbour_distances(const std::vector<Vector3>& positions) {
  std::vector<double> distance(positions.size(), std::numeric_limits<double>::infinity());
  if (positions.size() < 2) return distance;
  const CellGrid grid(positions);
  for (std::size_t i = 0; i < positions.size(); ++i) distance[i] = grid.nearest_distance(i);
  return distance;
}

CloudQuality cloud_quality(const PointCloud& cloud) {
  CloudQuality q;
  q.points = cloud.size();
  for (BoundaryTag t : cloud.tag) ++q.per_tag[static_cast<std::size_t>(t)];
  if (q.points < 2) return q;
  const std::vector<double> d = nearest_neighbour_distances(cloud.position);
  q.min_distance = *std::min_element(d.begin(), d.end());
  q.max_distance = *std::max_element(d.begin(), d.end());
  double sum = 0.0;
  for (double x : d) sum += x;
  q.mean_distance = sum / static_cast<double>(d.size());
  return q;
}

std::string CloudQuality::summary() const {
  std::string s = fmt::format("points {} | nearest-neighbour distance min {:.4g} mean {:.4g} max {:.4g} m | ratio min {:.3f} max {:.3f} |",
                              points, min_distance, mean_distance, max_distance, min_ratio(), max_ratio());
  for (int t = 0; t < kTagCount; ++t) s += fmt::format(" {} {}", to_string(static_cast<BoundaryTag>(t)), per_tag[static_cast<std::size_t>(t)]);
  return s;
}

}  // namespace mfsoil::cloud
