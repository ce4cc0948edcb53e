#include "scenario/measurement.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>

namespace mfsoil::scenario {

cloud::SampleShape sample_shape(const Apparatus& a) {
  cloud::SampleShape s;
  s.kind = a.test == TestKind::oedometer ? cloud::SampleShape::Kind::cuboid : cloud::SampleShape::Kind::cylinder;
  s.height = a.height0;
  s.width_y = a.width_y;
  s.width_z = a.width_z;
  s.radius = a.radius0;
  return s;
}

void assign_solid_volumes(cloud::PointCloud& c, const Apparatus& a) {
  const std::vector<double> v = cloud::point_volumes(c.position, sample_shape(a));
  std::vector<double>& vs = c.add_scalar_field(kSolidVolume);
  for (std::size_t i = 0; i < c.size(); ++i) vs[i] = v[i] / (1.0 + c.void_ratio[i]);
}

const std::vector<double>& solid_volumes(const cloud::PointCloud& c) {
  const auto it = c.scalar_fields.find(kSolidVolume);
  if (it == c.scalar_fields.end()) throw std::logic_error("measure: the cloud has no solid_volume field");
  return it->second;
}

namespace {

// The top plate's triangles: their area at the current positions, in total and weighted by -T11.
struct PlateSums {
  double area = 0, force = 0;
};
PlateSums top_plate(const cloud::PointCloud& c, const cloud::SurfaceMesh& mesh) {
  PlateSums s;
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
    if (mesh.face[k] != cloud::surface::top) continue;
    const auto& t = mesh.triangles[k];
    const double a = cloud::triangle_area(t, c.position);
    s.area += a;
    s.force -= a * (c.stress[t[0]](0, 0) + c.stress[t[1]](0, 0) + c.stress[t[2]](0, 0)) / 3.0;
  }
  return s;
}

// M = int n1 x1 dA over the membrane's triangles: on a flat triangle x1 is linear, so its integral is the
// area vector's first component (b - a) x (c - a) / 2 times the centroid's x1, exactly.
double membrane_first_moment(const cloud::PointCloud& c, const cloud::SurfaceMesh& mesh) {
  double m = 0;
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
    if (mesh.face[k] != cloud::surface::membrane) continue;
    const Vector3& a = c.position[mesh.triangles[k][0]];
    const Vector3& b = c.position[mesh.triangles[k][1]];
    const Vector3& d = c.position[mesh.triangles[k][2]];
    m += 0.5 * (b - a).cross(d - a)[0] * (a[0] + b[0] + d[0]) / 3.0;
  }
  return m;
}

// int t1 x1 dA of the rubber membrane's own load t_m - p_m n over the membrane's triangles: each
// triangle's area vector, its points' mean p_m and t_m, and its centroid's x1.
double membrane_load_moment(const cloud::PointCloud& c, const cloud::SurfaceMesh& mesh, const MembraneLoad& load) {
  double m = 0;
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
    if (mesh.face[k] != cloud::surface::membrane) continue;
    const auto& t = mesh.triangles[k];
    const Vector3& a = c.position[t[0]];
    const Vector3& b = c.position[t[1]];
    const Vector3& d = c.position[t[2]];
    const Vector3 area = 0.5 * (b - a).cross(d - a);
    const double p = (load.pressure[t[0]] + load.pressure[t[1]] + load.pressure[t[2]]) / 3.0;
    const double tau = (load.traction[t[0]][0] + load.traction[t[1]][0] + load.traction[t[2]][0]) / 3.0;
    m += (tau * area.norm() - p * area[0]) * (a[0] + b[0] + d[0]) / 3.0;
  }
  return m;
}

}  // namespace

ReferenceSample ReferenceSample::of(const cloud::PointCloud& initial, const Apparatus& a) {
  ReferenceSample r;
  const std::vector<double>& vs = solid_volumes(initial);
  for (std::size_t i = 0; i < initial.size(); ++i) r.volume0 += vs[i] * (1.0 + initial.void_ratio[i]);
  const cloud::SampleShape shape = sample_shape(a);
  r.surface = cloud::triangulate_boundary(initial, shape);
  r.surface_volume0 = cloud::enclosed_volume(r.surface, initial.position);
  r.plate_area_scale = shape.volume() / shape.height / top_plate(initial, r.surface).area;
  return r;
}

void ReferenceSample::follow(const cloud::PointCloud& before, const cloud::PointCloud& current, const Apparatus& a) {
  const double volume = cloud::enclosed_volume(surface, before.position), area = top_plate(before, surface).area;
  triangulate_on(current, a, surface_volume0, plate_area_scale);
  surface_volume0 *= cloud::enclosed_volume(surface, current.position) / volume;
  plate_area_scale *= area / top_plate(current, surface).area;
}

void ReferenceSample::triangulate_on(const cloud::PointCloud& current, const Apparatus& a, double surface_volume,
                                     double plate_scale) {
  surface = cloud::triangulate_boundary(current, sample_shape(a));
  surface_volume0 = surface_volume;
  plate_area_scale = plate_scale;
}

Measurement measure(const cloud::PointCloud& c, const Apparatus& a, const ReferenceSample& ref, const Material& material,
                    const MembraneLoad* membrane_load) {
  namespace sf = cloud::surface;
  const std::vector<double>& vs = solid_volumes(c);
  Measurement m;
  double s2 = 0, s3 = 0, weighted_s1 = 0, weight_moment = 0;
  long n2 = 0, n3 = 0;
  Tensor mean_T = Tensor::Zero();
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.surfaces[i] & sf::top) m.height = std::max(m.height, c.position[i][0]);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Tensor& T = c.stress[i];
    const std::uint8_t s = c.surfaces[i];
    const double v = vs[i] * (1.0 + c.void_ratio[i]);  // the point's current volume
    m.volume += v;
    weighted_s1 -= v * T(0, 0);
    weight_moment += c.density[i] * v * c.position[i][0];
    mean_T += T;
    m.e += c.void_ratio[i];
    if (a.test == TestKind::oedometer) {
      if (s & (sf::y_min | sf::y_max)) {
        s2 -= T(1, 1);
        ++n2;
      }
      if (s & (sf::z_min | sf::z_max)) {
        s3 -= T(2, 2);
        ++n3;
      }
    } else if (c.tag[i] == cloud::BoundaryTag::membrane) {  // not the rims: their stress is the plates'
      const Vector3& x = c.position[i];
      const double r = std::hypot(x[1], x[2]);
      if (r > 0) {
        const Vector3 n(0, x[1] / r, x[2] / r);
        s3 -= n.dot(T * n);
        ++n3;
      }
    }
  }
  if (a.test == TestKind::triaxial) {
    s2 = s3;
    n2 = n3;
  }
  m.surface_volume = cloud::enclosed_volume(ref.surface, c.position);
  m.plate_force = ref.plate_area_scale * top_plate(c, ref.surface).force;
  m.sigma1 = m.volume > 0 ? m.plate_force * m.height / m.volume : 0.0;
  m.sigma1_mean = m.volume > 0 ? weighted_s1 / m.volume : 0.0;
  // -int t1 x1 dA over the membrane.
  double membrane = a.test == TestKind::triaxial ? a.sigma_c * membrane_first_moment(c, ref.surface) : 0.0;
  if (membrane_load) membrane -= membrane_load_moment(c, ref.surface, *membrane_load);
  m.sigma1_virial = m.volume > 0 ? (weighted_s1 - membrane - a.gravity * weight_moment) / m.volume : 0.0;
  m.sigma2 = n2 ? s2 / double(n2) : 0.0;
  m.sigma3 = n3 ? s3 / double(n3) : 0.0;
  m.q = m.sigma1 - m.sigma3;
  m.p = (m.sigma1 + m.sigma2 + m.sigma3) / 3.0;
  m.e /= double(c.size());
  mean_T /= double(c.size());
  m.e_c = material.critical_void_ratio(mean_T);
  m.eps1 = (a.height0 - m.height) / a.height0;
  m.eps1_log = -std::log(m.height / a.height0);
  m.eps_v = (ref.volume0 - m.volume) / ref.volume0;
  m.eps_v_geometry = (ref.surface_volume0 - m.surface_volume) / ref.surface_volume0;
  return m;
}

BarrelProfile barrel_profile(const cloud::PointCloud& c) {
  std::vector<std::size_t> membrane;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.surfaces[i] & cloud::surface::membrane) membrane.push_back(i);
  BarrelProfile b;
  if (membrane.size() < 2) return b;
  std::sort(membrane.begin(), membrane.end(),
            [&](std::size_t i, std::size_t j) { return c.position[i][0] < c.position[j][0]; });
  const auto x = [&](std::size_t k) { return c.position[membrane[k]][0]; };
  double widest = 0;
  for (std::size_t k = 1; k < membrane.size(); ++k) widest = std::max(widest, x(k) - x(k - 1));
  // Each layer's first and last point in the sorted order, [first, last].
  std::vector<std::pair<std::size_t, std::size_t>> span{{0, 0}};
  for (std::size_t k = 1; k < membrane.size(); ++k) {
    if (x(k) - x(k - 1) > 0.5 * widest) span.push_back({k, k});
    else span.back().second = k;
  }
  double spread = 0, narrowest = widest;
  for (std::size_t l = 0; l < span.size(); ++l) {
    spread = std::max(spread, x(span[l].second) - x(span[l].first));
    if (l > 0) narrowest = std::min(narrowest, x(span[l].first) - x(span[l - 1].second));
  }
  if (span.size() < 2 || narrowest <= spread) return b;
  for (const auto& [first, last] : span) {
    MembraneLayer layer;
    for (std::size_t k = first; k <= last; ++k) {
      const Vector3& p = c.position[membrane[k]];
      layer.x += p[0];
      layer.radius += std::hypot(p[1], p[2]);
    }
    layer.points = static_cast<int>(last - first + 1);
    layer.x /= layer.points;
    layer.radius /= layer.points;
    b.layers.push_back(layer);
  }
  const std::size_t n = b.layers.size();
  b.layer_distance = (b.layers.back().x - b.layers.front().x) / double(n - 1);
  if (n < 6) return b;
  // The quadratic in x1 about the inner layers' middle, scaled by the layer distance (a well-conditioned
  // 3-column least-squares problem).
  const auto inner = static_cast<Eigen::Index>(n - 2);
  const double middle = 0.5 * (b.layers[1].x + b.layers[n - 2].x);
  Eigen::MatrixXd a(inner, 3);
  Eigen::VectorXd r(inner);
  for (Eigen::Index k = 0; k < inner; ++k) {
    const MembraneLayer& l = b.layers[static_cast<std::size_t>(k + 1)];
    const double t = (l.x - middle) / b.layer_distance;
    a.row(k) << 1.0, t, t * t;
    r(k) = l.radius;
  }
  b.residual = (r - a * a.colPivHouseholderQr().solve(r)).cwiseAbs().maxCoeff();
  b.bulge = r.maxCoeff() - 0.5 * (b.layers.front().radius + b.layers.back().radius);
  if (b.bulge > kLeastBulge * b.layer_distance) b.zig_zag = b.residual / b.bulge;
  return b;
}

}  // namespace mfsoil::scenario
