// Neighbour search for WMLS stencils: radius and k-nearest queries on a kd-tree (nanoflann), and the
// per-point smoothing length that gives every point enough neighbours for its basis.
//
// Positions are a span of Eigen::Vector3d, one per point, contiguous (a std::vector<Eigen::Vector3d>, or
// the columns of an Eigen::Matrix3Xd mapped as such). They are not copied: the span must stay valid
// while the search is used, and rebuild() must be called after the points move. Independent of
// PointCloud so that any set of points can be searched.
#pragma once

#include <Eigen/Core>

#include <array>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "wmls/stencil.hpp"

namespace mfsoil::cloud {

using wmls::PointIndex;

// Neighbour lists of all points in one array (compressed rows): the neighbours of point i are
// indices[offsets[i] .. offsets[i + 1]), nearest first, the point itself included.
struct NeighbourLists {
  std::vector<std::size_t> offsets{0};
  std::vector<PointIndex> indices;

  std::size_t size() const { return offsets.size() - 1; }
  std::span<const PointIndex> of(std::size_t i) const {
    return {indices.data() + offsets[i], offsets[i + 1] - offsets[i]};
  }
};

class NeighbourSearch {
 public:
  explicit NeighbourSearch(std::span<const Eigen::Vector3d> positions);
  ~NeighbourSearch();
  NeighbourSearch(NeighbourSearch&&) noexcept;
  NeighbourSearch& operator=(NeighbourSearch&&) noexcept;

  // Rebuild the tree for moved points (the same span), or for a new set of points. O(N log N); about
  // 0.15 s for 1e6 points in lattice order (docs/benchmarks.md, "WMLS stencils and neighbour search").
  void rebuild();
  void rebuild(std::span<const Eigen::Vector3d> positions);
  std::size_t size() const;

  // All points with |x_j - x| < radius, nearest first, into out (cleared first). Thread-safe.
  void radius(const Eigen::Vector3d& x, double radius, std::vector<PointIndex>& out) const;
  // The k nearest points (fewer if the cloud is smaller), nearest first, with their distances.
  void nearest(const Eigen::Vector3d& x, int k, std::vector<PointIndex>& out, std::vector<double>& distance) const;
  // Neighbours of every point within its own smoothing length h[i] (h.size() == size()).
  NeighbourLists radius_all(std::span<const double> h) const;
  // The same into out, reusing its storage: in a time loop the lists of the last step leave their
  // capacity to the next, so no reallocation and no page faults.
  void radius_all(std::span<const double> h, NeighbourLists& out) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

// Radius queries on a uniform grid of cells (a cell list): rebuilt in O(N) by a counting sort (about 10 ms
// for 1e6 points, 15 times less than the kd-tree), and radius_all about 3 times faster than the kd-tree's
// at 1e4-1e6 points, which makes it the choice when points move every step and the query radius is
// bounded (docs/benchmarks.md). Same position layout and lifetime rule as NeighbourSearch.
class CellList {
 public:
  // cell_size: edge of the cubic cells, > 0; queries are fastest for radius <= cell_size (27 cells) and
  // still correct, scanning more cells, for larger radii. The grid is coarsened if it would have more
  // than ~2 cells per point (a very spread-out cloud).
  CellList(std::span<const Eigen::Vector3d> positions, double cell_size);

  void rebuild();  // after the points moved (same span)
  void rebuild(std::span<const Eigen::Vector3d> positions);
  std::size_t size() const { return points_.size(); }
  double cell_size() const { return cell_; }

  // All points with |x_j - x| < radius, in no particular order, into out (cleared first).
  void radius(const Eigen::Vector3d& x, double radius, std::vector<PointIndex>& out) const;
  NeighbourLists radius_all(std::span<const double> h) const;  // as NeighbourSearch::radius_all, unordered
  void radius_all(std::span<const double> h, NeighbourLists& out) const;

 private:
  std::span<const Eigen::Vector3d> points_;
  double requested_cell_, cell_ = 0;
  Eigen::Vector3d lower_ = Eigen::Vector3d::Zero();
  std::array<long, 3> cells_{1, 1, 1};
  std::vector<std::size_t> start_;        // points of cell c: order_[start_[c] .. start_[c + 1])
  std::vector<PointIndex> order_;         // point indices sorted by cell
  std::vector<Eigen::Vector3d> sorted_;   // their positions, in the same order, for streaming scans
  long cell_of(double coordinate, int axis) const;
};

// Per-point smoothing length: h_i = max(h_min, margin * d_i) with d_i the distance from point i to its
// min_neighbours-th nearest point (itself counted), so that at least min_neighbours points lie strictly
// inside h_i and get a positive weight. min_neighbours: at least the basis size D, typically 2 D to 3 D
// for a well-conditioned stencil; margin > 1 keeps the last of them away from the zero of the weight at
// r = h (1.25 gives it a Gaussian weight of about exp(-3.8) relative).
std::vector<double> adapt_smoothing_length(const NeighbourSearch& search, std::span<const Eigen::Vector3d> positions,
                                           double h_min, int min_neighbours, double margin = 1.25);
// The same at the given points only, into their h (the others' h untouched): a rank's share of a cloud.
void adapt_smoothing_length_at(const NeighbourSearch& search, std::span<const Eigen::Vector3d> positions,
                               std::span<const std::size_t> points, double h_min, int min_neighbours, double margin,
                               std::vector<double>& h);

// The stencil of every point, with the documented growth of ill-conditioned and degenerate
// neighbourhoods: where a stencil fails (StencilError: too few or degenerate neighbours, e.g. a regular
// lattice face offering fewer distinct layers than the degree needs) or its condition number exceeds
// `condition_bound`, that point's h is multiplied by `growth` and its neighbours searched again, up to
// `max_growths` times. Then a stencil that still fails rethrows its error, and one still above the bound
// is kept as it is (the last, on the largest h). h is updated in place, so the caller sees the smoothing
// lengths actually used. Constraint rows are not added here (boundary stencils are rebuilt by the
// scheme that knows its conditions).
std::vector<wmls::Stencil> build_all_stencils(const NeighbourSearch& search, std::span<const Eigen::Vector3d> positions,
                                              std::vector<double>& h, wmls::StencilBuilder& builder,
                                              double growth = 1.25, int max_growths = 4,
                                              double condition_bound = std::numeric_limits<double>::infinity());
std::vector<wmls::Stencil> build_all_stencils(const CellList& search, std::span<const Eigen::Vector3d> positions,
                                              std::vector<double>& h, wmls::StencilBuilder& builder,
                                              double growth = 1.25, int max_growths = 4,
                                              double condition_bound = std::numeric_limits<double>::infinity());
// The same at the given points only, into their stencils and h (the others' untouched): a rank's share
// of a cloud. Each point's stencil and h are those build_all_stencils gives it.
void build_stencils_at(const NeighbourSearch& search, std::span<const Eigen::Vector3d> positions,
                       std::span<const std::size_t> points, std::vector<double>& h, wmls::StencilBuilder& builder,
                       double growth, int max_growths, double condition_bound, std::vector<wmls::Stencil>& stencils);

}  // namespace mfsoil::cloud
