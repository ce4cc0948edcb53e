#include "cloud/stress_points.hpp"

#include <algorithm>
#include <set>
#include <utility>

namespace mfsoil::cloud {

StressPoints make_stress_points(std::span<const Eigen::Vector3d> x, const NeighbourLists& neighbours, double factor,
                                std::size_t fewest) {
  const std::size_t n = x.size();
  // Each point's reach: factor times its mean distance to its six nearest.
  std::vector<double> reach(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    int counted = 0;
    for (const PointIndex j : neighbours.of(i)) {
      if (static_cast<std::size_t>(j) == i) continue;
      sum += (x[static_cast<std::size_t>(j)] - x[i]).norm();
      if (++counted == 6) break;
    }
    reach[i] = counted > 0 ? factor * sum / counted : 0.0;
  }
  std::set<std::pair<PointIndex, PointIndex>> edges;
  for (std::size_t i = 0; i < n; ++i)
    for (const PointIndex jp : neighbours.of(i)) {
      const auto j = static_cast<std::size_t>(jp);
      if (j == i || (x[j] - x[i]).norm() > std::max(reach[i], reach[j])) continue;
      edges.emplace(static_cast<PointIndex>(std::min(i, j)), static_cast<PointIndex>(std::max(i, j)));
    }
  // A point with fewer edges (a scattered cloud's point may have 8 or 9) is joined to its next nearest
  // neighbours until it has `fewest`.
  std::vector<std::size_t> count(n, 0);
  for (const auto& [i, j] : edges) {
    ++count[static_cast<std::size_t>(i)];
    ++count[static_cast<std::size_t>(j)];
  }
  for (std::size_t i = 0; i < n; ++i)
    for (const PointIndex jp : neighbours.of(i)) {
      if (count[i] >= fewest) break;
      const auto j = static_cast<std::size_t>(jp);
      if (j == i) continue;
      if (edges.emplace(static_cast<PointIndex>(std::min(i, j)), static_cast<PointIndex>(std::max(i, j))).second) {
        ++count[i];
        ++count[j];
      }
    }
  std::vector<std::array<PointIndex, 2>> ends;
  ends.reserve(edges.size());
  for (const auto& [i, j] : edges) ends.push_back({i, j});
  return stress_points_of(x, ends);
}

StressPoints stress_points_of(std::span<const Eigen::Vector3d> x, std::span<const std::array<PointIndex, 2>> ends) {
  StressPoints s;
  s.ends.assign(ends.begin(), ends.end());
  s.of_point.resize(x.size());
  for (std::size_t k = 0; k < s.ends.size(); ++k)
    for (const PointIndex end : s.ends[k]) s.of_point[static_cast<std::size_t>(end)].push_back(static_cast<PointIndex>(k));
  move_stress_points(x, s);
  return s;
}

void move_stress_points(std::span<const Eigen::Vector3d> x, StressPoints& s) {
  s.midpoint.resize(s.ends.size());
  for (std::size_t k = 0; k < s.ends.size(); ++k)
    s.midpoint[k] = 0.5 * (x[static_cast<std::size_t>(s.ends[k][0])] + x[static_cast<std::size_t>(s.ends[k][1])]);
}

Eigen::Matrix3d edge_velocity_gradient(const Eigen::Matrix3d& li, const Eigen::Matrix3d& lj, const Eigen::Vector3d& vi,
                                       const Eigen::Vector3d& vj, const Eigen::Vector3d& d, double first_share, double own) {
  const Eigen::Matrix3d mean = 0.5 * (li + lj);
  const Eigen::Vector3d along = (vj - vi - mean * d) / d.squaredNorm();
  const double trace_shift = (first_share - 0.5) * (li.trace() - lj.trace()) - (1.0 - own) * along.dot(d);
  return mean + along * d.transpose() + (trace_shift / 3.0) * Eigen::Matrix3d::Identity();
}

std::vector<wmls::Stencil> stress_point_stencils(wmls::StencilBuilder& builder, std::span<const Eigen::Vector3d> x,
                                                 const StressPoints& s, const std::vector<char>& at,
                                                 wmls::StencilBuilder* fallback, double condition_bound) {
  std::vector<wmls::Stencil> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!at[i]) continue;
    const std::vector<PointIndex>& sites = s.of_point[i];
    double farthest = 0.0;
    for (const PointIndex k : sites) farthest = std::max(farthest, (s.midpoint[static_cast<std::size_t>(k)] - x[i]).norm());
    const auto build = [&](wmls::StencilBuilder& b) {
      b.build(s.midpoint, x[i], static_cast<PointIndex>(i), sites, 1.2 * farthest, out[i]);
    };
    if (!fallback) {
      build(builder);
      continue;
    }
    bool poor = false;
    try {
      build(builder);
      poor = out[i].condition > condition_bound;
    } catch (const wmls::StencilError&) {
      poor = true;
    }
    if (poor) build(*fallback);
  }
  return out;
}

}  // namespace mfsoil::cloud
