// The Lagrangian point cloud of a soil sample: the state of every point, stored as a structure of
// arrays (one contiguous std::vector per field) so that a loop over points streams through memory and
// can be parallelised without change. docs/cloud.md describes the layout and the boundary rules.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tensor/tensor.hpp"

namespace mfsoil::cloud {

// Axis convention of the paper (Sect. 6.2.1): e1 = x is the axial (vertical) direction along which the
// top plate moves; the bottom plate lies at x = 0 and the top plate at x = height.
inline constexpr int kAxial = 0;

// The boundary condition that governs a point. Where surfaces meet, the plate wins (see `surfaces` and
// `secondary_normal` for the other surfaces a point lies on; docs/cloud.md, "Edges and corners").
enum class BoundaryTag : std::uint8_t {
  interior = 0,
  bottom_plate = 1,  // x = 0, fixed plate: v1 = 0 (Sect. 5.2, 6.2)
  top_plate = 2,     // x = height, moving plate: v1 = v_p
  side_wall = 3,     // rigid oedometer wall (cuboid): normal velocity 0
  membrane = 4,      // triaxial free surface (cylinder): traction -sigma_c n, (5.16), (6.2)
};
inline constexpr int kTagCount = 5;
std::string_view to_string(BoundaryTag tag);

// Every surface a point lies on, as bits: a corner of the cuboid has three, an edge two, a face one.
// The six cuboid faces are distinct bits because their conditions differ (v2 = 0 versus v3 = 0).
namespace surface {
inline constexpr std::uint8_t bottom = 1u << 0;   // x = 0
inline constexpr std::uint8_t top = 1u << 1;      // x = height
inline constexpr std::uint8_t y_min = 1u << 2;    // cuboid wall y = 0, normal -e2
inline constexpr std::uint8_t y_max = 1u << 3;    // cuboid wall y = width_y, normal +e2
inline constexpr std::uint8_t z_min = 1u << 4;    // cuboid wall z = 0, normal -e3
inline constexpr std::uint8_t z_max = 1u << 5;    // cuboid wall z = width_z, normal +e3
inline constexpr std::uint8_t membrane = 1u << 6; // cylinder mantle r = radius
inline constexpr std::uint8_t plates = bottom | top;
inline constexpr std::uint8_t walls = y_min | y_max | z_min | z_max;
}  // namespace surface

// An orthonormal tangent pair (a, b) of a unit normal n with a x b = n, as the free-surface conditions
// (5.16)-(5.18) need it: a is the coordinate axis least aligned with n, made orthogonal to n. On the
// membrane (n radial, n1 = 0) that is always a = e1, so (a, b) varies continuously around the sample;
// Eigen's unitOrthogonal() flips sign there, which is why this is not it.
std::pair<Vector3, Vector3> tangent_pair(const Vector3& n);

// What a staggered momentum balance keeps at its stress points, the midpoints of edges between close
// points (cloud/stress_points.hpp): per edge its two ends, its stress, void ratio and the law's state
// variables (named as the points' fields). Empty unless a scheme keeps its stresses there. Edges are
// sorted by their ends, the smaller index first; the cloud's select, permute and resize renumber them
// and drop the edges of points removed.
struct StressPointFields {
  std::vector<std::array<int, 2>> ends;
  std::vector<Tensor> stress;
  std::vector<double> void_ratio;
  std::map<std::string, std::vector<double>> scalar_fields;
  std::map<std::string, std::vector<Tensor>> tensor_fields;
  std::size_t size() const { return ends.size(); }
  // Keeps the edges `kept` (indices, ascending), dropping the others.
  void select(const std::vector<std::size_t>& kept);
};

struct PointCloud {
  // Kinematics and state (Sect. 5.1, 6.1), in m, m/s, kPa (tension positive), -, t/m^3, m.
  std::vector<Vector3> position;
  std::vector<Vector3> velocity;
  // Cauchy stress T as a full Eigen 3x3 per point, not six components: the material law, the spin terms
  // W T - T W and the WMLS divergence all take and return Tensor, so no conversion on every use; the 24
  // extra bytes per point are small against the stencils. Kept symmetric by whoever writes it.
  std::vector<Tensor> stress;
  std::vector<double> void_ratio;        // e
  std::vector<double> density;           // rho
  std::vector<double> smoothing_length;  // h: the WMLS support radius of the point (Sect. 4)

  // Boundary description. On interior points normal, tangents and secondary_normal are zero vectors.
  std::vector<BoundaryTag> tag;
  std::vector<std::uint8_t> surfaces;     // bits of namespace surface, all surfaces the point lies on
  std::vector<Vector3> normal;            // outward unit normal of the governing surface
  std::vector<Vector3> tangent_a;         // (a, b): orthonormal, a x b = normal
  std::vector<Vector3> tangent_b;
  std::vector<Vector3> secondary_normal;  // at a plate edge: outward normal of the wall/membrane, else 0

  // Extension point for the schemes: named per-point fields (e.g. FPM's correction pressure, SPARC's
  // previous stretching), resized and permuted with the cloud. Names are output names: [A-Za-z0-9_].
  std::map<std::string, std::vector<double>> scalar_fields;
  std::map<std::string, std::vector<Vector3>> vector_fields;
  std::map<std::string, std::vector<Tensor>> tensor_fields;

  StressPointFields stress_points;

  std::size_t size() const { return position.size(); }

  // Resizes every field, new points being zero (interior, no normal): a generator sets the geometry and
  // boundary, the scenario the initial state.
  void resize(std::size_t n);

  // Adds a named extra field (zero-filled to size()) and returns it; an existing field is returned as
  // it is. Throws std::invalid_argument on a name that is not [A-Za-z0-9_]+ or is a built-in field's.
  std::vector<double>& add_scalar_field(const std::string& name);
  std::vector<Vector3>& add_vector_field(const std::string& name);
  std::vector<Tensor>& add_tensor_field(const std::string& name);

  // Reorders every field so that new point i is old point order[i]; order must be a permutation of
  // 0..size()-1 (std::invalid_argument otherwise).
  void permute(const std::vector<std::size_t>& order);
  // Keeps the points `kept` (indices, each at most once), in that order, and drops the others
  // (std::invalid_argument on an index out of range or repeated).
  void select(const std::vector<std::size_t>& kept);

  // Throws std::logic_error naming the first field whose length differs from size() (of a stress point's
  // field: from stress_points.size()) or an edge whose end is not a point.
  void check_consistent() const;
};

// The names under which the built-in fields are written (VTU arrays) and may not be reused.
extern const std::vector<std::string> kBuiltinFieldNames;

// Memory order (docs/performance-notes.md: neighbour queries on cell-sorted points were 4.4x faster).
// morton_order returns the permutation that sorts points along the Z-order (Morton) curve of a uniform
// grid of cell_size (m; the mean spacing or the smoothing length), ties kept in their old order;
// sort_for_locality applies it to every field. Throws std::invalid_argument on cell_size <= 0 or a
// grid finer than 2^21 cells per axis (the 63-bit key).
std::vector<std::size_t> morton_order(const std::vector<Vector3>& positions, double cell_size);
void sort_for_locality(PointCloud& cloud, double cell_size);

}  // namespace mfsoil::cloud
