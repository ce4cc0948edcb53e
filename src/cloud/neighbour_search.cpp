#include "cloud/neighbour_search.hpp"

#include <fmt/format.h>
#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace mfsoil::cloud {

namespace {
// The neighbour lists of every point into out, reusing its storage. The index array is reserved from the
// counts of the first points: grown by doubling instead, copying and first-touching it was 45% of a
// radius_all at 1e6 points (docs/benchmarks.md).
template <class Query>
void fill_lists(std::span<const Eigen::Vector3d> points, std::span<const double> h, NeighbourLists& out,
                const Query& query) {
  if (h.size() != points.size()) throw std::invalid_argument("radius_all: one smoothing length per point is needed");
  out.offsets.clear();
  out.offsets.reserve(points.size() + 1);
  out.offsets.push_back(0);
  out.indices.clear();
  std::vector<PointIndex> one;
  constexpr std::size_t sample = 256;
  for (std::size_t i = 0; i < points.size(); ++i) {
    query(points[i], h[i], one);
    out.indices.insert(out.indices.end(), one.begin(), one.end());
    out.offsets.push_back(out.indices.size());
    if (i + 1 == sample) {  // 1.5 x the mean so far: the first points of a cloud are often its boundary
      const double estimate = 1.5 * static_cast<double>(out.indices.size()) / sample * static_cast<double>(points.size());
      out.indices.reserve(static_cast<std::size_t>(estimate));
    }
  }
}
}  // namespace

// nanoflann reads the points through this adaptor; it lives with the tree so the tree's reference to
// it survives moves of NeighbourSearch.
struct NeighbourSearch::Tree {
  struct Points {
    std::span<const Eigen::Vector3d> p;
    std::size_t kdtree_get_point_count() const { return p.size(); }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return p[i][static_cast<Eigen::Index>(d)]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const {
      return false;
    }
  };
  using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Points>, Points, 3,
                                                    std::uint32_t>;
  Points points;
  // Leaves of ~16 points: measured a little faster than nanoflann's default 10 for 30-60 neighbours.
  Index index{3, points, nanoflann::KDTreeSingleIndexAdaptorParams(16)};

  explicit Tree(std::span<const Eigen::Vector3d> p) : points{p} {}
};

NeighbourSearch::NeighbourSearch(std::span<const Eigen::Vector3d> positions) {
  if (positions.size() >= std::size_t{1} << 31) throw std::invalid_argument("NeighbourSearch: too many points");
  tree_ = std::make_unique<Tree>(positions);
}
NeighbourSearch::~NeighbourSearch() = default;
NeighbourSearch::NeighbourSearch(NeighbourSearch&&) noexcept = default;
NeighbourSearch& NeighbourSearch::operator=(NeighbourSearch&&) noexcept = default;

void NeighbourSearch::rebuild() { tree_->index.buildIndex(); }

void NeighbourSearch::rebuild(std::span<const Eigen::Vector3d> positions) {
  tree_->points.p = positions;
  tree_->index.buildIndex();
}

std::size_t NeighbourSearch::size() const { return tree_->points.p.size(); }

void NeighbourSearch::radius(const Eigen::Vector3d& x, double r, std::vector<PointIndex>& out) const {
  thread_local std::vector<std::pair<std::uint32_t, double>> found;
  found.clear();
  out.clear();
  if (size() == 0) return;
  tree_->index.radiusSearch(x.data(), r * r, found, nanoflann::SearchParams(32, 0.0F, true));  // squared
  out.reserve(found.size());
  for (const auto& f : found) out.push_back(static_cast<PointIndex>(f.first));
}

void NeighbourSearch::nearest(const Eigen::Vector3d& x, int k, std::vector<PointIndex>& out,
                              std::vector<double>& distance) const {
  if (k < 0) throw std::invalid_argument(fmt::format("nearest: k must be >= 0, got {}", k));
  const std::size_t n = std::min(static_cast<std::size_t>(k), size());
  thread_local std::vector<std::uint32_t> index;
  index.resize(n);
  distance.resize(n);
  out.resize(n);
  if (n == 0) return;
  const std::size_t found = tree_->index.knnSearch(x.data(), n, index.data(), distance.data());
  out.resize(found);
  distance.resize(found);
  for (std::size_t j = 0; j < found; ++j) {
    out[j] = static_cast<PointIndex>(index[j]);
    distance[j] = std::sqrt(distance[j]);
  }
}

NeighbourLists NeighbourSearch::radius_all(std::span<const double> h) const {
  NeighbourLists lists;
  radius_all(h, lists);
  return lists;
}

void NeighbourSearch::radius_all(std::span<const double> h, NeighbourLists& out) const {
  fill_lists(tree_->points.p, h, out, [this](const Eigen::Vector3d& x, double r, std::vector<PointIndex>& found) {
    radius(x, r, found);
  });
}

CellList::CellList(std::span<const Eigen::Vector3d> positions, double cell_size) : requested_cell_(cell_size) {
  if (!(cell_size > 0.0) || !std::isfinite(cell_size)) {
    throw std::invalid_argument(fmt::format("CellList: cell size must be positive, got {:g}", cell_size));
  }
  if (positions.size() >= std::size_t{1} << 31) throw std::invalid_argument("CellList: too many points");
  rebuild(positions);
}

void CellList::rebuild(std::span<const Eigen::Vector3d> positions) {
  points_ = positions;
  rebuild();
}

long CellList::cell_of(double coordinate, int axis) const {
  const auto c = static_cast<long>(std::floor((coordinate - lower_[axis]) / cell_));
  return std::clamp(c, 0L, cells_[static_cast<std::size_t>(axis)] - 1);
}

void CellList::rebuild() {
  const std::size_t n = points_.size();
  order_.resize(n);
  sorted_.resize(n);
  if (n == 0) {
    start_.assign(2, 0);
    return;
  }
  Eigen::Vector3d lo = points_[0], hi = points_[0];
  for (const Eigen::Vector3d& x : points_) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  lower_ = lo;
  cell_ = requested_cell_;
  for (;;) {  // coarsen until the grid has at most ~2 cells per point
    double total = 1.0;
    for (int a = 0; a < 3; ++a) {
      cells_[static_cast<std::size_t>(a)] = static_cast<long>(std::floor((hi[a] - lo[a]) / cell_)) + 1;
      total *= static_cast<double>(cells_[static_cast<std::size_t>(a)]);
    }
    if (total <= 2.0 * static_cast<double>(n) + 27.0) break;
    cell_ *= 1.5;
  }
  const auto ncells = static_cast<std::size_t>(cells_[0] * cells_[1] * cells_[2]);
  start_.assign(ncells + 1, 0);
  std::vector<std::size_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) {  // counting sort by cell, x fastest
    const Eigen::Vector3d& x = points_[i];
    cell[i] = static_cast<std::size_t>(cell_of(x[0], 0) + cells_[0] * (cell_of(x[1], 1) + cells_[1] * cell_of(x[2], 2)));
    ++start_[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) start_[c + 1] += start_[c];
  std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t slot = fill[cell[i]]++;
    order_[slot] = static_cast<PointIndex>(i);
    sorted_[slot] = points_[i];
  }
}

void CellList::radius(const Eigen::Vector3d& x, double r, std::vector<PointIndex>& out) const {
  out.clear();
  if (points_.empty()) return;
  const double r2 = r * r;
  std::array<long, 3> from{}, to{};
  for (int a = 0; a < 3; ++a) {
    from[static_cast<std::size_t>(a)] = cell_of(x[a] - r, a);
    to[static_cast<std::size_t>(a)] = cell_of(x[a] + r, a);
  }
  for (long k = from[2]; k <= to[2]; ++k) {
    for (long j = from[1]; j <= to[1]; ++j) {
      // cells from[0]..to[0] of one row are contiguous in the sorted order: one scan
      const auto row = static_cast<std::size_t>(cells_[0] * (j + cells_[1] * k));
      const std::size_t begin = start_[row + static_cast<std::size_t>(from[0])];
      const std::size_t end = start_[row + static_cast<std::size_t>(to[0]) + 1];
      for (std::size_t s = begin; s < end; ++s) {
        if ((sorted_[s] - x).squaredNorm() < r2) out.push_back(order_[s]);
      }
    }
  }
}

NeighbourLists CellList::radius_all(std::span<const double> h) const {
  NeighbourLists lists;
  radius_all(h, lists);
  return lists;
}

void CellList::radius_all(std::span<const double> h, NeighbourLists& out) const {
  fill_lists(points_, h, out, [this](const Eigen::Vector3d& x, double r, std::vector<PointIndex>& found) {
    radius(x, r, found);
  });
}

namespace {
// 0, 1, ..., n - 1: the points of a whole cloud for the functions that work at given points.
std::vector<std::size_t> every_point(std::size_t n) {
  std::vector<std::size_t> all(n);
  std::iota(all.begin(), all.end(), std::size_t{0});
  return all;
}
}  // namespace

std::vector<double> adapt_smoothing_length(const NeighbourSearch& search, std::span<const Eigen::Vector3d> positions,
                                           double h_min, int min_neighbours, double margin) {
  if (min_neighbours < 1) throw std::invalid_argument("adapt_smoothing_length: min_neighbours must be >= 1");
  if (!(margin > 1.0)) throw std::invalid_argument("adapt_smoothing_length: margin must be > 1");
  if (static_cast<std::size_t>(min_neighbours) > positions.size()) {
    throw std::invalid_argument(fmt::format("adapt_smoothing_length: {} neighbours asked of a cloud of {} points",
                                            min_neighbours, positions.size()));
  }
  std::vector<double> h(positions.size());
  adapt_smoothing_length_at(search, positions, every_point(positions.size()), h_min, min_neighbours, margin, h);
  return h;
}

void adapt_smoothing_length_at(const NeighbourSearch& search, std::span<const Eigen::Vector3d> positions,
                               std::span<const std::size_t> points, double h_min, int min_neighbours, double margin,
                               std::vector<double>& h) {
  std::vector<PointIndex> idx;
  std::vector<double> dist;
  for (const std::size_t i : points) {
    search.nearest(positions[i], min_neighbours, idx, dist);
    h[i] = std::max(h_min, margin * dist.back());
  }
}

namespace {
template <class Search>
void stencils_with_growth(const Search& search, std::span<const Eigen::Vector3d> positions,
                          std::span<const std::size_t> points, std::vector<double>& h, wmls::StencilBuilder& builder,
                          double growth, int max_growths, double condition_bound, std::vector<wmls::Stencil>& stencils) {
  if (h.size() != positions.size()) throw std::invalid_argument("build_all_stencils: one h per point is needed");
  if (!(growth > 1.0)) throw std::invalid_argument("build_all_stencils: growth must be > 1");
  stencils.resize(positions.size());
  std::vector<PointIndex> nb;
  wmls::Stencil trial;
  for (const std::size_t i : points) {
    bool built = false;
    double h_built = h[i];
    for (int attempt = 0;; ++attempt) {
      search.radius(positions[i], h[i], nb);
      try {
        builder.build(positions, positions[i], static_cast<PointIndex>(i), nb, h[i], trial);
        std::swap(stencils[i], trial);
        built = true;
        h_built = h[i];
        if (stencils[i].condition <= condition_bound || attempt >= max_growths) break;
      } catch (const wmls::StencilError&) {
        if (built) {  // a larger h failed where a smaller one worked: keep that one
          h[i] = h_built;
          break;
        }
        if (attempt >= max_growths) throw;
      }
      h[i] *= growth;
    }
  }
}

template <class Search>
std::vector<wmls::Stencil> stencils_everywhere(const Search& search, std::span<const Eigen::Vector3d> positions,
                                               std::vector<double>& h, wmls::StencilBuilder& builder, double growth,
                                               int max_growths, double condition_bound) {
  std::vector<wmls::Stencil> stencils;
  stencils_with_growth(search, positions, every_point(positions.size()), h, builder, growth, max_growths, condition_bound,
                       stencils);
  return stencils;
}

}  // namespace

std::vector<wmls::Stencil> build_all_stencils(const NeighbourSearch& search, std::span<const Eigen::Vector3d> positions,
                                              std::vector<double>& h, wmls::StencilBuilder& builder, double growth,
                                              int max_growths, double condition_bound) {
  return stencils_everywhere(search, positions, h, builder, growth, max_growths, condition_bound);
}
std::vector<wmls::Stencil> build_all_stencils(const CellList& search, std::span<const Eigen::Vector3d> positions,
                                              std::vector<double>& h, wmls::StencilBuilder& builder, double growth,
                                              int max_growths, double condition_bound) {
  return stencils_everywhere(search, positions, h, builder, growth, max_growths, condition_bound);
}
void build_stencils_at(const NeighbourSearch& search, std::span<const Eigen::Vector3d> positions,
                       std::span<const std::size_t> points, std::vector<double>& h, wmls::StencilBuilder& builder,
                       double growth, int max_growths, double condition_bound, std::vector<wmls::Stencil>& stencils) {
  stencils_with_growth(search, positions, points, h, builder, growth, max_growths, condition_bound, stencils);
}

}  // namespace mfsoil::cloud
