#include "cloud/generators.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "cloud/shape.hpp"

namespace mfsoil::cloud {
namespace {

constexpr double kMaxJitter = 0.35;

// Uniform in [-1, 1) from the raw 64-bit output, whose sequence the standard fixes for mt19937_64;
// std::uniform_real_distribution is implementation-defined and would break reproducibility.
class Jitter {
 public:
  Jitter(double amplitude, std::uint64_t seed) : amplitude_(amplitude), rng_(seed) {}
  // Always draws three numbers, so that a point's jitter does not depend on its boundary status.
  Vector3 draw() {
    Vector3 d;
    for (int k = 0; k < 3; ++k) d(k) = amplitude_ * (2.0 * static_cast<double>(rng_() >> 11) * 0x1.0p-53 - 1.0);
    return d;
  }

 private:
  double amplitude_;
  std::mt19937_64 rng_;
};

void check_positive(double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value)) throw std::invalid_argument(fmt::format("{} must be positive and finite, got {}", name, value));
}

void check_common(double spacing, double jitter, double smoothing_ratio) {
  check_positive(spacing, "spacing");
  check_positive(smoothing_ratio, "smoothing_ratio");
  if (!(jitter >= 0.0 && jitter <= kMaxJitter))
    throw std::invalid_argument(fmt::format("jitter must lie in [0, {}], got {}", kMaxJitter, jitter));
}

int steps(double length, double spacing) { return std::max(1, static_cast<int>(std::lround(length / spacing))); }

}  // namespace

PointCloud make_cuboid(const CuboidSpec& spec) {
  check_positive(spec.height, "height");
  check_positive(spec.width_y, "width_y");
  check_positive(spec.width_z, "width_z");
  check_common(spec.spacing, spec.jitter, spec.smoothing_ratio);
  const Vector3 size(spec.height, spec.width_y, spec.width_z);
  const Eigen::Vector3i n(steps(size(0), spec.spacing), steps(size(1), spec.spacing), steps(size(2), spec.spacing));
  const Vector3 step = size.cwiseQuotient(n.cast<double>());

  PointCloud cloud;
  cloud.resize(static_cast<std::size_t>(n(0) + 1) * static_cast<std::size_t>(n(1) + 1) * static_cast<std::size_t>(n(2) + 1));
  Jitter jitter(spec.jitter, spec.seed);
  const double h = spec.smoothing_ratio * step.maxCoeff();
  const std::uint8_t low[3] = {surface::bottom, surface::y_min, surface::z_min};
  const std::uint8_t high[3] = {surface::top, surface::y_max, surface::z_max};
  std::size_t i = 0;
  for (int ix = 0; ix <= n(0); ++ix)
    for (int iy = 0; iy <= n(1); ++iy)
      for (int iz = 0; iz <= n(2); ++iz, ++i) {
        const int index[3] = {ix, iy, iz};
        std::uint8_t bits = 0;
        Vector3 d = jitter.draw();
        for (int k = 0; k < 3; ++k) {
          if (index[k] == 0) bits |= low[k];
          if (index[k] == n(k)) bits |= high[k];
          if (index[k] == 0 || index[k] == n(k)) d(k) = 0.0;
        }
        // The far faces are set to the exact extent, not index * step, so points lie on them exactly.
        Vector3 x;
        for (int k = 0; k < 3; ++k) x(k) = index[k] == n(k) ? size(k) : index[k] * step(k);
        cloud.position[i] = x + d.cwiseProduct(step);
        cloud.smoothing_length[i] = h;
        set_boundary(cloud, i, bits, Vector3::Zero());
      }
  return cloud;
}

PointCloud make_cylinder(const CylinderSpec& spec) {
  check_positive(spec.height, "height");
  check_positive(spec.diameter, "diameter");
  check_common(spec.spacing, spec.jitter, spec.smoothing_ratio);
  const double radius = 0.5 * spec.diameter;
  const int nx = steps(spec.height, spec.spacing);
  const int nr = steps(radius, spec.spacing);
  const double dx = spec.height / nx;
  const double dr = radius / nr;
  std::vector<int> ring_size(static_cast<std::size_t>(nr) + 1);
  std::size_t per_layer = 0;
  for (int k = 0; k <= nr; ++k) {
    ring_size[static_cast<std::size_t>(k)] = k == 0 ? 1 : static_cast<int>(std::lround(2.0 * std::numbers::pi * k));
    per_layer += static_cast<std::size_t>(ring_size[static_cast<std::size_t>(k)]);
  }

  PointCloud cloud;
  cloud.resize(static_cast<std::size_t>(nx + 1) * per_layer);
  Jitter jitter(spec.jitter, spec.seed);
  const double h = spec.smoothing_ratio * std::max(dx, dr);
  std::size_t i = 0;
  for (int ix = 0; ix <= nx; ++ix) {
    const bool plate = ix == 0 || ix == nx;
    const double x0 = ix == nx ? spec.height : ix * dx;
    for (int k = 0; k <= nr; ++k) {
      const int m = ring_size[static_cast<std::size_t>(k)];
      const double angular_step = 2.0 * std::numbers::pi / m;
      for (int j = 0; j < m; ++j, ++i) {
        // d = (axial, radial, circumferential) jitter in units of the local spacing.
        const Vector3 d = jitter.draw();
        const double x = x0 + (plate ? 0.0 : d(0) * dx);
        Vector3 p;
        Vector3 radial = Vector3::Zero();
        std::uint8_t bits = ix == 0 ? surface::bottom : ix == nx ? surface::top : 0;
        if (k == 0) {
          // On the axis there is no radial direction: jitter in y and z.
          p = Vector3(x, d(1) * dr, d(2) * dr);
        } else {
          const double theta = (j + 0.5 * (k % 2)) * angular_step + d(2) * angular_step;
          radial = Vector3(0.0, std::cos(theta), std::sin(theta));
          const bool on_membrane = k == nr;
          if (on_membrane) bits |= surface::membrane;
          const double r = on_membrane ? radius : k * dr + d(1) * dr;
          p = Vector3(x, r * radial(1), r * radial(2));
        }
        cloud.position[i] = p;
        cloud.smoothing_length[i] = h;
        set_boundary(cloud, i, bits, radial);
      }
    }
  }
  return cloud;
}

}  // namespace mfsoil::cloud
