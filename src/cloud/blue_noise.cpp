#include "cloud/blue_noise.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace mfsoil::cloud {
namespace {

// Saturated random sequential addition of disks of diameter r fills a fraction 0.7476 of a line
// (Renyi), 0.547 of a plane and 0.384 of space, i.e. has 0.7476 / r points per length, 0.6965 / r^2 per
// area and 0.7336 / r^3 per volume; the lattice of spacing s has 1 / s^d. These radii match the two.
constexpr std::array<double, 4> kRadiusFactor{0.0, 0.70, 0.807, 0.879};
// Points of a piece keep this fraction of their radius from the piece's own boundary (the edges of a
// face, the surfaces of the interior): no point sits a hair off a surface without lying on it, so the
// tags of the cloud are unambiguous (a file written from it is tagged the same when read back).
constexpr double kClearance = 0.5;
constexpr int kDartRounds = 8;   // random darts per background cell before the systematic fill
constexpr int kFillPerAxis = 4;  // the fill tries the centres of 4^d sub-cells of every open cell

// Uniform in [0, 1) from the raw 64-bit output, whose sequence the standard fixes for mt19937_64.
class Random {
 public:
  explicit Random(std::uint64_t seed) : rng_(seed) {}
  double uniform() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  // A random permutation of 0..n-1 (Fisher-Yates on our own uniform numbers).
  std::vector<std::size_t> permutation(std::size_t n) {
    std::vector<std::size_t> p(n);
    for (std::size_t i = 0; i < n; ++i) p[i] = i;
    for (std::size_t i = n; i > 1; --i) {
      const auto j = std::min(i - 1, static_cast<std::size_t>(uniform() * static_cast<double>(i)));
      std::swap(p[i - 1], p[j]);
    }
    return p;
  }

 private:
  std::mt19937_64 rng_;
};

// Every point placed so far, bucketed into cubic cells at least as large as any radius, so a distance
// check scans 27 cells.
class PlacedPoints {
 public:
  PlacedPoints(const Vector3& lo, const Vector3& hi, double cell) : lo_(lo), cell_(cell) {
    for (int k = 0; k < 3; ++k) dims_[static_cast<std::size_t>(k)] = static_cast<long>(std::floor((hi[k] - lo[k]) / cell)) + 1;
    cells_.resize(static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]));
  }
  bool far_from_all(const Vector3& x, double r) const {
    const auto c = cell_of(x);
    for (long a = std::max(0L, c[0] - 1); a <= std::min(dims_[0] - 1, c[0] + 1); ++a)
      for (long b = std::max(0L, c[1] - 1); b <= std::min(dims_[1] - 1, c[1] + 1); ++b)
        for (long d = std::max(0L, c[2] - 1); d <= std::min(dims_[2] - 1, c[2] + 1); ++d)
          for (const std::size_t j : cells_[linear({a, b, d})])
            if ((points[j] - x).squaredNorm() < r * r) return false;
    return true;
  }
  void add(const Vector3& x, std::uint8_t bits) {
    cells_[linear(cell_of(x))].push_back(points.size());
    points.push_back(x);
    surfaces.push_back(bits);
  }
  std::vector<Vector3> points;
  std::vector<std::uint8_t> surfaces;

 private:
  std::array<long, 3> cell_of(const Vector3& x) const {
    std::array<long, 3> c{};
    for (int k = 0; k < 3; ++k)
      c[static_cast<std::size_t>(k)] = std::clamp(static_cast<long>(std::floor((x[k] - lo_[k]) / cell_)), 0L, dims_[static_cast<std::size_t>(k)] - 1);
    return c;
  }
  std::size_t linear(const std::array<long, 3>& c) const { return static_cast<std::size_t>((c[0] * dims_[1] + c[1]) * dims_[2] + c[2]); }
  Vector3 lo_;
  double cell_;
  std::array<long, 3> dims_{};
  std::vector<std::vector<std::size_t>> cells_;
};

// One piece of the sample to sample: an edge or rim (d = 1), a face, plate or the membrane (d = 2), the
// interior (d = 3), as the image of a parameter box under `map` (an isometry for the flat pieces and the
// membrane's unrolled mantle, so the parameter cells' sizes are those in space). `inside` rejects
// parameter points outside the piece or within the clearance of its boundary.
struct Piece {
  int dimension = 1;
  std::array<double, 3> lo{}, hi{};
  std::function<Vector3(const std::array<double, 3>&)> map;
  std::function<bool(const Vector3&)> inside;
  std::uint8_t bits = 0;
};

// Dart throwing on a background grid of cells of diameter r (each can hold one point of the piece):
// kDartRounds rounds in which every cell still open gets a uniformly random dart, in random order; then
// in every open cell the centres of kFillPerAxis^d sub-cells are tried. A point is kept if it lies in
// the piece and at least r from every point placed before. After the fill every sub-cell centre of the
// piece lies within r of a point, so no ball of radius r (1 + 1 / (2 kFillPerAxis)) inside the piece,
// away from its clearance band, is empty (the coverage test checks it).
void sample(const Piece& piece, double r, Random& random, PlacedPoints& placed) {
  const int d = piece.dimension;
  const double edge = r / std::sqrt(static_cast<double>(d));
  std::array<long, 3> n{1, 1, 1};
  std::array<double, 3> step{};
  std::size_t cells = 1;
  for (int k = 0; k < d; ++k) {
    const auto K = static_cast<std::size_t>(k);
    n[K] = std::max(1L, static_cast<long>(std::ceil((piece.hi[K] - piece.lo[K]) / edge)));
    step[K] = (piece.hi[K] - piece.lo[K]) / static_cast<double>(n[K]);
    cells *= static_cast<std::size_t>(n[K]);
  }
  std::vector<char> done(cells, 0);
  const auto parameter = [&](std::size_t c, const std::array<double, 3>& offset) {  // of a point in cell c
    std::array<double, 3> u{};
    std::size_t rest = c;
    for (int k = 0; k < d; ++k) {
      const auto K = static_cast<std::size_t>(k);
      const auto index = static_cast<long>(rest % static_cast<std::size_t>(n[K]));
      rest /= static_cast<std::size_t>(n[K]);
      u[K] = piece.lo[K] + (static_cast<double>(index) + offset[K]) * step[K];
    }
    return u;
  };
  const auto try_at = [&](std::size_t c, const std::array<double, 3>& offset) {
    const Vector3 x = piece.map(parameter(c, offset));
    if (!piece.inside(x) || !placed.far_from_all(x, r)) return false;
    placed.add(x, piece.bits);
    done[c] = 1;
    return true;
  };
  for (int round = 0; round < kDartRounds; ++round)
    for (const std::size_t c : random.permutation(cells)) {
      if (done[c]) continue;
      std::array<double, 3> offset{};
      for (int k = 0; k < d; ++k) offset[static_cast<std::size_t>(k)] = random.uniform();
      try_at(c, offset);
    }
  std::size_t sub = 1;
  for (int k = 0; k < d; ++k) sub *= kFillPerAxis;
  std::array<double, 3> centre{0.5, 0.5, 0.5};
  for (const std::size_t c : random.permutation(cells)) {
    // A point within r/2 of the cell's centre covers the whole cell (its half-diagonal is r/2).
    if (done[c] || !placed.far_from_all(piece.map(parameter(c, centre)), 0.5 * r)) continue;
    for (const std::size_t s : random.permutation(sub)) {
      if (done[c]) break;
      std::array<double, 3> offset{};
      std::size_t rest = s;
      for (int k = 0; k < d; ++k) {
        offset[static_cast<std::size_t>(k)] = (static_cast<double>(rest % kFillPerAxis) + 0.5) / kFillPerAxis;
        rest /= kFillPerAxis;
      }
      try_at(c, offset);
    }
  }
}

void check_positive(double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value))
    throw std::invalid_argument(fmt::format("{} must be positive and finite, got {}", name, value));
}

std::vector<Piece> cuboid_pieces(const SampleShape& s, double spacing) {
  namespace sf = surface;
  const std::array<double, 3> size{s.height, s.width_y, s.width_z};
  const std::array<std::uint8_t, 3> low{sf::bottom, sf::y_min, sf::z_min}, high{sf::top, sf::y_max, sf::z_max};
  std::vector<Piece> pieces;
  // Pieces of dimension d: `free` axes run over the extent, the others sit at 0 or the far face.
  const auto add = [&](int d) {
    const double margin = kClearance * blue_noise_radius(d, spacing);
    for (int mask = 0; mask < 8; ++mask) {
      int free_axes = 0;
      for (int k = 0; k < 3; ++k) free_axes += (mask >> k) & 1;
      if (free_axes != d) continue;
      std::vector<int> fixed;
      for (int k = 0; k < 3; ++k)
        if (!((mask >> k) & 1)) fixed.push_back(k);
      for (int side = 0; side < (1 << fixed.size()); ++side) {
        Piece p;
        p.dimension = d;
        Vector3 base = Vector3::Zero();
        std::vector<int> axes;
        for (int k = 0; k < 3; ++k)
          if ((mask >> k) & 1) axes.push_back(k);
        for (std::size_t f = 0; f < fixed.size(); ++f) {
          const auto k = static_cast<std::size_t>(fixed[f]);
          const bool far = (side >> f) & 1;
          base[static_cast<Eigen::Index>(k)] = far ? size[k] : 0.0;
          p.bits |= far ? high[k] : low[k];
        }
        for (int j = 0; j < d; ++j) p.hi[static_cast<std::size_t>(j)] = size[static_cast<std::size_t>(axes[static_cast<std::size_t>(j)])];
        p.map = [base, axes](const std::array<double, 3>& u) {
          Vector3 x = base;
          for (std::size_t j = 0; j < axes.size(); ++j) x[axes[j]] = u[j];
          return x;
        };
        p.inside = [axes, size, margin](const Vector3& x) {
          for (const int k : axes)
            if (x[k] < margin || x[k] > size[static_cast<std::size_t>(k)] - margin) return false;
          return true;
        };
        pieces.push_back(std::move(p));
      }
    }
  };
  for (int d = 1; d <= 3; ++d) add(d);
  return pieces;
}

std::vector<Piece> cylinder_pieces(const SampleShape& s, double spacing) {
  namespace sf = surface;
  const double R = s.radius, H = s.height, turn = 2.0 * std::numbers::pi * R;
  std::vector<Piece> pieces;
  const auto on_circle = [R](double x, double arc) {
    const double t = arc / R;
    return Vector3(x, R * std::cos(t), R * std::sin(t));
  };
  for (const bool top : {false, true}) {  // the rims: the plates' edges, on the membrane
    Piece p;
    p.dimension = 1;
    p.hi[0] = turn;
    const double x = top ? H : 0.0;
    p.map = [on_circle, x](const std::array<double, 3>& u) { return on_circle(x, u[0]); };
    p.inside = [](const Vector3&) { return true; };
    p.bits = static_cast<std::uint8_t>((top ? sf::top : sf::bottom) | sf::membrane);
    pieces.push_back(std::move(p));
  }
  const double m2 = kClearance * blue_noise_radius(2, spacing), m3 = kClearance * blue_noise_radius(3, spacing);
  for (const bool top : {false, true}) {  // the plates
    Piece p;
    p.dimension = 2;
    p.lo = {-R, -R, 0.0};
    p.hi = {R, R, 0.0};
    const double x = top ? H : 0.0;
    p.map = [x](const std::array<double, 3>& u) { return Vector3(x, u[0], u[1]); };
    p.inside = [R, m2](const Vector3& y) { return std::hypot(y[1], y[2]) < R - m2; };
    p.bits = top ? sf::top : sf::bottom;
    pieces.push_back(std::move(p));
  }
  {  // the membrane, unrolled: (x, arc length)
    Piece p;
    p.dimension = 2;
    p.hi = {H, turn, 0.0};
    p.map = [on_circle](const std::array<double, 3>& u) { return on_circle(u[0], u[1]); };
    p.inside = [H, m2](const Vector3& y) { return y[0] >= m2 && y[0] <= H - m2; };
    p.bits = sf::membrane;
    pieces.push_back(std::move(p));
  }
  Piece inner;
  inner.dimension = 3;
  inner.lo = {0.0, -R, -R};
  inner.hi = {H, R, R};
  inner.map = [](const std::array<double, 3>& u) { return Vector3(u[0], u[1], u[2]); };
  inner.inside = [R, H, m3](const Vector3& y) {
    return y[0] >= m3 && y[0] <= H - m3 && std::hypot(y[1], y[2]) <= R - m3;
  };
  pieces.push_back(std::move(inner));
  return pieces;
}

}  // namespace

double blue_noise_radius(int dimension, double spacing) {
  if (dimension < 1 || dimension > 3) throw std::invalid_argument(fmt::format("blue_noise_radius: dimension {} is not 1, 2 or 3", dimension));
  return kRadiusFactor[static_cast<std::size_t>(dimension)] * spacing;
}

PointCloud make_blue_noise(const SampleShape& shape, const BlueNoiseSpec& spec) {
  check_positive(shape.height, "height");
  check_positive(spec.spacing, "spacing");
  check_positive(spec.smoothing_ratio, "smoothing_ratio");
  const bool cuboid = shape.kind == SampleShape::Kind::cuboid;
  if (cuboid) {
    check_positive(shape.width_y, "width_y");
    check_positive(shape.width_z, "width_z");
  } else {
    check_positive(shape.radius, "radius");
  }
  const double smallest = cuboid ? std::min({shape.height, shape.width_y, shape.width_z}) : std::min(shape.height, shape.radius);
  if (spec.spacing > smallest / 2)
    throw std::invalid_argument(fmt::format("spacing {} exceeds half the smallest extent of the {} ({})", spec.spacing,
                                            shape.name(), smallest / 2));
  const Vector3 lo = cuboid ? Vector3::Zero() : Vector3(0.0, -shape.radius, -shape.radius);
  const Vector3 hi = cuboid ? Vector3(shape.height, shape.width_y, shape.width_z) : Vector3(shape.height, shape.radius, shape.radius);
  PlacedPoints placed(lo, hi, spec.spacing);  // spacing >= every radius
  Random random(spec.seed);
  if (cuboid)  // the eight corners, where three surfaces meet, as on the lattice
    for (int corner = 0; corner < 8; ++corner) {
      namespace sf = surface;
      const bool fx = corner & 1, fy = corner & 2, fz = corner & 4;
      placed.add(Vector3(fx ? shape.height : 0.0, fy ? shape.width_y : 0.0, fz ? shape.width_z : 0.0),
                 static_cast<std::uint8_t>((fx ? sf::top : sf::bottom) | (fy ? sf::y_max : sf::y_min) | (fz ? sf::z_max : sf::z_min)));
    }
  for (const Piece& p : cuboid ? cuboid_pieces(shape, spec.spacing) : cylinder_pieces(shape, spec.spacing))
    sample(p, blue_noise_radius(p.dimension, spec.spacing), random, placed);

  PointCloud cloud;
  cloud.resize(placed.points.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    cloud.position[i] = placed.points[i];
    cloud.smoothing_length[i] = spec.smoothing_ratio * spec.spacing;
    set_boundary(cloud, i, placed.surfaces[i]);
  }
  return cloud;
}

}  // namespace mfsoil::cloud
