#include "cloud/point_cloud.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace mfsoil::cloud {

const std::vector<std::string> kBuiltinFieldNames = {
    "position", "velocity", "stress", "void_ratio", "density", "smoothing_length", "tag",
    "surfaces", "normal", "tangent_a", "tangent_b", "secondary_normal"};

std::string_view to_string(BoundaryTag tag) {
  switch (tag) {
    case BoundaryTag::interior: return "interior";
    case BoundaryTag::bottom_plate: return "bottom_plate";
    case BoundaryTag::top_plate: return "top_plate";
    case BoundaryTag::side_wall: return "side_wall";
    case BoundaryTag::membrane: return "membrane";
  }
  return "unknown";
}

std::pair<Vector3, Vector3> tangent_pair(const Vector3& n) {
  int axis = 0;
  n.cwiseAbs().minCoeff(&axis);
  Vector3 a = Vector3::Unit(axis) - n(axis) * n;
  a.normalize();
  return {a, n.cross(a)};
}

namespace {

template <class Field>
void resize_all(std::map<std::string, Field>& fields, std::size_t n, const typename Field::value_type& zero) {
  for (auto& [name, f] : fields) f.resize(n, zero);
}

template <class T>
std::vector<T> permuted(const std::vector<T>& f, const std::vector<std::size_t>& order) {
  std::vector<T> out;
  out.reserve(order.size());
  for (std::size_t i : order) out.push_back(f[i]);
  return out;
}

void check_name(const std::string& name) {
  const bool valid = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
  if (!valid) throw std::invalid_argument(fmt::format("field name '{}' is not [A-Za-z0-9_]+", name));
  if (std::find(kBuiltinFieldNames.begin(), kBuiltinFieldNames.end(), name) != kBuiltinFieldNames.end())
    throw std::invalid_argument(fmt::format("field name '{}' is a built-in field of the cloud", name));
}

template <class Field>
Field& add_field(PointCloud& cloud, std::map<std::string, Field>& fields, const std::string& name,
                 const typename Field::value_type& zero) {
  if (auto it = fields.find(name); it != fields.end()) return it->second;
  check_name(name);
  const bool taken = cloud.scalar_fields.count(name) + cloud.vector_fields.count(name) + cloud.tensor_fields.count(name) > 0;
  if (taken) throw std::invalid_argument(fmt::format("field name '{}' is already used by another kind of field", name));
  return fields.emplace(name, Field(cloud.size(), zero)).first->second;
}

}  // namespace

void StressPointFields::select(const std::vector<std::size_t>& kept) {
  ends = permuted(ends, kept);
  stress = permuted(stress, kept);
  void_ratio = permuted(void_ratio, kept);
  for (auto& [name, f] : scalar_fields) f = permuted(f, kept);
  for (auto& [name, f] : tensor_fields) f = permuted(f, kept);
}

namespace {

// The stress points after the points were renumbered, new point i being old point order[i] (where[old]
// the new index, or -1 for a point removed): the edges of points kept, renumbered and sorted again.
void renumber_stress_points(StressPointFields& s, const std::vector<long>& where) {
  std::vector<std::pair<std::array<int, 2>, std::size_t>> renamed;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const long a = where[static_cast<std::size_t>(s.ends[k][0])], b = where[static_cast<std::size_t>(s.ends[k][1])];
    if (a < 0 || b < 0) continue;
    renamed.push_back({{static_cast<int>(std::min(a, b)), static_cast<int>(std::max(a, b))}, k});
  }
  std::sort(renamed.begin(), renamed.end());
  std::vector<std::size_t> kept;
  kept.reserve(renamed.size());
  for (const auto& r : renamed) kept.push_back(r.second);
  s.select(kept);
  for (std::size_t k = 0; k < renamed.size(); ++k) s.ends[k] = renamed[k].first;
}

}  // namespace

void PointCloud::resize(std::size_t n) {
  const std::size_t before = size();
  const Vector3 zero3 = Vector3::Zero();
  const Tensor zero33 = Tensor::Zero();
  position.resize(n, zero3);
  velocity.resize(n, zero3);
  stress.resize(n, zero33);
  void_ratio.resize(n, 0.0);
  density.resize(n, 0.0);
  smoothing_length.resize(n, 0.0);
  tag.resize(n, BoundaryTag::interior);
  surfaces.resize(n, 0);
  normal.resize(n, zero3);
  tangent_a.resize(n, zero3);
  tangent_b.resize(n, zero3);
  secondary_normal.resize(n, zero3);
  resize_all(scalar_fields, n, 0.0);
  resize_all(vector_fields, n, zero3);
  resize_all(tensor_fields, n, zero33);
  if (n < before && stress_points.size() > 0) {
    std::vector<long> where(before, -1);
    for (std::size_t i = 0; i < n; ++i) where[i] = static_cast<long>(i);
    renumber_stress_points(stress_points, where);
  }
}

std::vector<double>& PointCloud::add_scalar_field(const std::string& name) {
  return add_field(*this, scalar_fields, name, 0.0);
}
std::vector<Vector3>& PointCloud::add_vector_field(const std::string& name) {
  return add_field(*this, vector_fields, name, Vector3::Zero());
}
std::vector<Tensor>& PointCloud::add_tensor_field(const std::string& name) {
  return add_field(*this, tensor_fields, name, Tensor::Zero());
}

void PointCloud::permute(const std::vector<std::size_t>& order) {
  if (order.size() != size()) throw std::invalid_argument(fmt::format("permutation of {} entries for {} points", order.size(), size()));
  select(order);
}

void PointCloud::select(const std::vector<std::size_t>& order) {
  const std::size_t n = size();
  std::vector<char> seen(n, 0);
  for (std::size_t i : order) {
    if (i >= n || seen[i]) throw std::invalid_argument(fmt::format("point {} repeated or out of range", i));
    seen[i] = 1;
  }
  position = permuted(position, order);
  velocity = permuted(velocity, order);
  stress = permuted(stress, order);
  void_ratio = permuted(void_ratio, order);
  density = permuted(density, order);
  smoothing_length = permuted(smoothing_length, order);
  tag = permuted(tag, order);
  surfaces = permuted(surfaces, order);
  normal = permuted(normal, order);
  tangent_a = permuted(tangent_a, order);
  tangent_b = permuted(tangent_b, order);
  secondary_normal = permuted(secondary_normal, order);
  for (auto& [name, f] : scalar_fields) f = permuted(f, order);
  for (auto& [name, f] : vector_fields) f = permuted(f, order);
  for (auto& [name, f] : tensor_fields) f = permuted(f, order);
  if (stress_points.size() > 0) {
    std::vector<long> where(n, -1);
    for (std::size_t k = 0; k < order.size(); ++k) where[order[k]] = static_cast<long>(k);
    renumber_stress_points(stress_points, where);
  }
}

void PointCloud::check_consistent() const {
  const std::size_t n = size();
  auto check = [n](const std::string& name, std::size_t len) {
    if (len != n) throw std::logic_error(fmt::format("cloud field '{}' has {} entries for {} points", name, len, n));
  };
  check("velocity", velocity.size());
  check("stress", stress.size());
  check("void_ratio", void_ratio.size());
  check("density", density.size());
  check("smoothing_length", smoothing_length.size());
  check("tag", tag.size());
  check("surfaces", surfaces.size());
  check("normal", normal.size());
  check("tangent_a", tangent_a.size());
  check("tangent_b", tangent_b.size());
  check("secondary_normal", secondary_normal.size());
  for (const auto& [name, f] : scalar_fields) check(name, f.size());
  for (const auto& [name, f] : vector_fields) check(name, f.size());
  for (const auto& [name, f] : tensor_fields) check(name, f.size());
  const StressPointFields& s = stress_points;
  auto check_edges = [&s](const std::string& name, std::size_t len) {
    if (len != s.size())
      throw std::logic_error(fmt::format("stress-point field '{}' has {} entries for {} edges", name, len, s.size()));
  };
  check_edges("stress", s.stress.size());
  check_edges("void_ratio", s.void_ratio.size());
  for (const auto& [name, f] : s.scalar_fields) check_edges(name, f.size());
  for (const auto& [name, f] : s.tensor_fields) check_edges(name, f.size());
  for (std::size_t k = 0; k < s.size(); ++k)
    if (s.ends[k][0] < 0 || s.ends[k][0] >= s.ends[k][1] || static_cast<std::size_t>(s.ends[k][1]) >= n)
      throw std::logic_error(fmt::format("edge {} joins points {} and {} of {}", k, s.ends[k][0], s.ends[k][1], n));
}

}  // namespace mfsoil::cloud

namespace mfsoil::cloud {
namespace {

// Spreads the low 21 bits of v so that two zero bits follow each one (bit k moves to bit 3k).
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

std::vector<std::size_t> morton_order(const std::vector<Vector3>& positions, double cell_size) {
  if (!(cell_size > 0.0)) throw std::invalid_argument(fmt::format("cell_size must be positive, got {}", cell_size));
  std::vector<std::size_t> order(positions.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  if (positions.empty()) return order;
  Vector3 lo = positions.front(), hi = positions.front();
  for (const Vector3& p : positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  constexpr double kMaxCells = 0x1fffff;
  if (((hi - lo) / cell_size).maxCoeff() >= kMaxCells)
    throw std::invalid_argument(fmt::format("cell_size {} gives more than 2^21 cells per axis", cell_size));
  std::vector<std::uint64_t> key(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vector3 c = ((positions[i] - lo) / cell_size).array().floor();
    key[i] = spread_bits(static_cast<std::uint64_t>(c(0))) | spread_bits(static_cast<std::uint64_t>(c(1))) << 1 |
             spread_bits(static_cast<std::uint64_t>(c(2))) << 2;
  }
  std::stable_sort(order.begin(), order.end(), [&key](std::size_t a, std::size_t b) { return key[a] < key[b]; });
  return order;
}

void sort_for_locality(PointCloud& cloud, double cell_size) { cloud.permute(morton_order(cloud.position, cell_size)); }

}  // namespace mfsoil::cloud
