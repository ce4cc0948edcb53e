#include "cloud/surface_mesh.hpp"

#include <fmt/format.h>

#include <libqhull_r/qhull_ra.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace mfsoil::cloud {

std::vector<std::array<std::size_t, 3>> delaunay_triangles(std::span<const Eigen::Vector2d> uv) {
  if (uv.size() < 3) throw std::runtime_error("Delaunay triangulation: fewer than three points");
  std::vector<coordT> points(2 * uv.size());
  for (std::size_t i = 0; i < uv.size(); ++i) {
    points[2 * i] = uv[i][0];
    points[2 * i + 1] = uv[i][1];
  }
  qhT state;
  qhT* qh = &state;
  // Qhull reports its errors on a stream; a temporary file keeps them for the message.
  std::FILE* errors = std::tmpfile();
  qh_zero(qh, errors);
  // The options of a plane Delaunay triangulation: 'd' lifts to the paraboloid, 'Qbb' scales the last
  // coordinate, 'Qz' adds a point at infinity for cocircular input (every lattice), 'Qt' splits the
  // polygons of cocircular points into triangles, 'Qc' keeps coplanar points, 'Q12' allows wide facets.
  char options[] = "qhull d Qbb Qc Qz Q12 Qt";
  const int code = qh_new_qhull(qh, 2, static_cast<int>(uv.size()), points.data(), False, options, nullptr, errors);
  std::vector<std::array<std::size_t, 3>> triangles;
  std::vector<bool> used(uv.size(), false);
  if (code == 0) {
    facetT* facet;
    FORALLfacets {
      if (facet->upperdelaunay) continue;
      std::vector<std::size_t> ids;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) ids.push_back(static_cast<std::size_t>(qh_pointid(qh, vertex->point)));
      // Only triangles of input points ('Qz' adds a point at infinity, numbered after them).
      if (ids.size() != 3 || ids[0] >= uv.size() || ids[1] >= uv.size() || ids[2] >= uv.size()) continue;
      const std::array<std::size_t, 3> t{ids[0], ids[1], ids[2]};
      for (const std::size_t i : t) used[i] = true;
      triangles.push_back(t);
    }
  }
  std::string message;
  if (code != 0 && errors) {
    std::rewind(errors);
    char line[512];
    if (std::fgets(line, sizeof line, errors)) message = line;
    while (!message.empty() && (message.back() == '\n' || message.back() == '\r')) message.pop_back();
  }
  qh_freeqhull(qh, !qh_ALL);
  int long_bytes = 0, total_bytes = 0;
  qh_memfreeshort(qh, &long_bytes, &total_bytes);
  if (errors) std::fclose(errors);
  if (code != 0) throw std::runtime_error(fmt::format("Delaunay triangulation (Qhull) failed: {}", message));
  for (std::size_t i = 0; i < uv.size(); ++i)
    if (!used[i])
      throw std::runtime_error(fmt::format("Delaunay triangulation: point ({:.6g}, {:.6g}) is in no triangle (a duplicate?)",
                                           uv[i][0], uv[i][1]));
  return triangles;
}

namespace {

namespace sf = surface;

// One face of the sample: its points, their parameter coordinates and the outward normal of a triangle
// at its centroid.
struct Face {
  std::uint8_t bit;
  std::vector<std::size_t> points;
  std::vector<Eigen::Vector2d> uv;
};

// Adds the Delaunay triangles of a face, turned so that they face outward (`outward` at the centroid),
// skipping those `skip` rejects.
template <class Outward, class Skip>
void add_face(const Face& f, std::span<const Vector3> x, Outward outward, Skip skip, SurfaceMesh& mesh) {
  if (f.points.size() < 3)
    throw std::runtime_error(fmt::format("boundary surface: the face with surface bit {} has only {} points", f.bit,
                                         f.points.size()));
  for (auto t : delaunay_triangles(f.uv)) {
    for (std::size_t& i : t) i = f.points[i];
    if (skip(t)) continue;
    const Vector3 n = (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]);
    if (n.dot(outward((x[t[0]] + x[t[1]] + x[t[2]]) / 3.0)) < 0) std::swap(t[1], t[2]);
    mesh.triangles.push_back(t);
    mesh.face.push_back(f.bit);
  }
}

Face face_of(const PointCloud& c, std::uint8_t bit, int u, int v) {
  Face f{bit, {}, {}};
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.surfaces[i] & bit) {
      f.points.push_back(i);
      f.uv.emplace_back(c.position[i][u], c.position[i][v]);
    }
  return f;
}

}  // namespace

SurfaceMesh triangulate_boundary(const PointCloud& c, const SampleShape& shape) {
  const std::span<const Vector3> x(c.position);
  SurfaceMesh mesh;
  const auto none = [](const std::array<std::size_t, 3>&) { return false; };
  const auto along = [](int axis, double sign) {
    return [=](const Vector3&) { return Vector3(sign * Vector3::Unit(axis)); };
  };
  add_face(face_of(c, sf::bottom, 1, 2), x, along(0, -1), none, mesh);
  add_face(face_of(c, sf::top, 1, 2), x, along(0, 1), none, mesh);
  if (shape.kind == SampleShape::Kind::cuboid) {
    add_face(face_of(c, sf::y_min, 0, 2), x, along(1, -1), none, mesh);
    add_face(face_of(c, sf::y_max, 0, 2), x, along(1, 1), none, mesh);
    add_face(face_of(c, sf::z_min, 0, 1), x, along(2, -1), none, mesh);
    add_face(face_of(c, sf::z_max, 0, 1), x, along(2, 1), none, mesh);
  } else {
    // The membrane, an open tube, mapped conformally onto the annulus rho = e^(x/R): no seam to stitch,
    // and angles kept, so the triangles are as well shaped as on the tube. The bottom rim becomes the
    // inner circle; the Delaunay triangles inside it (all three points on that rim) are the hole.
    Face f{sf::membrane, {}, {}};
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c.surfaces[i] & sf::membrane) {
        const double t = std::atan2(x[i][2], x[i][1]), rho = std::exp(x[i][0] / shape.radius);
        f.points.push_back(i);
        f.uv.emplace_back(rho * std::cos(t), rho * std::sin(t));
      }
    const auto in_hole = [&](const std::array<std::size_t, 3>& t) {
      return (c.surfaces[t[0]] & c.surfaces[t[1]] & c.surfaces[t[2]] & sf::bottom) != 0;
    };
    const auto radial = [](const Vector3& p) { return Vector3(0, p[1], p[2]); };
    add_face(f, x, radial, in_hole, mesh);
  }
  check_closed(mesh);
  return mesh;
}

void check_closed(const SurfaceMesh& mesh) {
  // Every directed edge once, and its reverse once.
  std::map<std::pair<std::size_t, std::size_t>, int> edges;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) ++edges[{t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]}];
  for (const auto& [edge, n] : edges) {
    const auto back = edges.find({edge.second, edge.first});
    if (n != 1 || back == edges.end() || back->second != 1)
      throw std::runtime_error(fmt::format("boundary surface: the edge between points {} and {} is not shared by exactly "
                                           "two triangles of opposite sense (a hole or a fold)",
                                           edge.first, edge.second));
  }
}

double enclosed_volume(const SurfaceMesh& mesh, std::span<const Vector3> x) {
  double six_v = 0;
  for (const auto& t : mesh.triangles) six_v += x[t[0]].dot(x[t[1]].cross(x[t[2]]));
  return six_v / 6.0;
}

double triangle_area(const std::array<std::size_t, 3>& t, std::span<const Vector3> x) {
  return 0.5 * (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]).norm();
}

}  // namespace mfsoil::cloud
