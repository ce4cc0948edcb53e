#include "cloud/shape.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <tuple>

namespace mfsoil::cloud {

SampleShape SampleShape::cuboid(double height, double width_y, double width_z) {
  SampleShape s;
  s.kind = Kind::cuboid;
  s.height = height;
  s.width_y = width_y;
  s.width_z = width_z;
  return s;
}

SampleShape SampleShape::cylinder(double height, double diameter) {
  SampleShape s;
  s.kind = Kind::cylinder;
  s.height = height;
  s.radius = 0.5 * diameter;
  return s;
}

double SampleShape::volume() const {
  return kind == Kind::cuboid ? height * width_y * width_z : std::numbers::pi * radius * radius * height;
}

bool SampleShape::contains(const Vector3& x) const {
  if (x[0] < 0 || x[0] > height) return false;
  if (kind == Kind::cuboid) return x[1] >= 0 && x[1] <= width_y && x[2] >= 0 && x[2] <= width_z;
  return x[1] * x[1] + x[2] * x[2] <= radius * radius;
}

double SampleShape::distance_outside(const Vector3& x) const {
  const double ax = std::max({0.0, -x[0], x[0] - height});
  if (kind == Kind::cuboid) {
    const double ay = std::max({0.0, -x[1], x[1] - width_y});
    const double az = std::max({0.0, -x[2], x[2] - width_z});
    return std::sqrt(ax * ax + ay * ay + az * az);
  }
  const double ar = std::max(0.0, std::hypot(x[1], x[2]) - radius);
  return std::hypot(ax, ar);
}

std::uint8_t SampleShape::surfaces_near(const Vector3& x, double tolerance) const {
  namespace sf = surface;
  std::uint8_t bits = 0;
  if (std::abs(x[0]) <= tolerance) bits |= sf::bottom;
  if (std::abs(x[0] - height) <= tolerance) bits |= sf::top;
  if (kind == Kind::cuboid) {
    if (std::abs(x[1]) <= tolerance) bits |= sf::y_min;
    if (std::abs(x[1] - width_y) <= tolerance) bits |= sf::y_max;
    if (std::abs(x[2]) <= tolerance) bits |= sf::z_min;
    if (std::abs(x[2] - width_z) <= tolerance) bits |= sf::z_max;
  } else if (std::abs(std::hypot(x[1], x[2]) - radius) <= tolerance) {
    bits |= sf::membrane;
  }
  return bits;
}

Vector3 SampleShape::snap(const Vector3& x, std::uint8_t bits) const {
  namespace sf = surface;
  Vector3 p = x;
  if (bits & sf::bottom) p[0] = 0.0;
  if (bits & sf::top) p[0] = height;
  if (bits & sf::y_min) p[1] = 0.0;
  if (bits & sf::y_max) p[1] = width_y;
  if (bits & sf::z_min) p[2] = 0.0;
  if (bits & sf::z_max) p[2] = width_z;
  if (bits & sf::membrane) {
    const double r = std::hypot(p[1], p[2]);
    p[1] *= radius / r;
    p[2] *= radius / r;
  }
  return p;
}

// A plate governs wherever it is present; walls and the membrane then only give the secondary normal.
// Where two walls meet (a vertical cuboid edge) no exact normal exists and the normalised sum of both is
// used.
void set_boundary(PointCloud& cloud, std::size_t i, std::uint8_t bits, const Vector3& radial) {
  cloud.surfaces[i] = bits;
  Vector3 lateral = Vector3::Zero();
  if (bits & surface::y_min) lateral -= Vector3::UnitY();
  if (bits & surface::y_max) lateral += Vector3::UnitY();
  if (bits & surface::z_min) lateral -= Vector3::UnitZ();
  if (bits & surface::z_max) lateral += Vector3::UnitZ();
  if (bits & surface::membrane) lateral += radial;
  if (lateral.squaredNorm() > 0.0) lateral.normalize();

  Vector3 n = Vector3::Zero();
  cloud.secondary_normal[i] = Vector3::Zero();
  if (bits & surface::bottom) {
    cloud.tag[i] = BoundaryTag::bottom_plate;
    n = -Vector3::UnitX();
    cloud.secondary_normal[i] = lateral;
  } else if (bits & surface::top) {
    cloud.tag[i] = BoundaryTag::top_plate;
    n = Vector3::UnitX();
    cloud.secondary_normal[i] = lateral;
  } else if (bits & surface::walls) {
    cloud.tag[i] = BoundaryTag::side_wall;
    n = lateral;
  } else if (bits & surface::membrane) {
    cloud.tag[i] = BoundaryTag::membrane;
    n = lateral;
  } else {
    cloud.tag[i] = BoundaryTag::interior;
    cloud.normal[i] = cloud.tangent_a[i] = cloud.tangent_b[i] = Vector3::Zero();
    return;
  }
  cloud.normal[i] = n;
  std::tie(cloud.tangent_a[i], cloud.tangent_b[i]) = tangent_pair(n);
}

void set_boundary(PointCloud& cloud, std::size_t i, std::uint8_t bits) {
  Vector3 radial = Vector3::Zero();
  if (bits & surface::membrane) radial = Vector3(0.0, cloud.position[i][1], cloud.position[i][2]).normalized();
  set_boundary(cloud, i, bits, radial);
}

}  // namespace mfsoil::cloud
