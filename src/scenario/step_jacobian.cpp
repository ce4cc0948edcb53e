#include "scenario/step_jacobian.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "material/material.hpp"
#include "scenario/apparatus.hpp"
#include "scenario/kinematics.hpp"

namespace mfsoil::scenario {
namespace {

// The rows at every point from the stress T_j and velocity gradient L_j of every point and the velocity
// part of x. affine: the residual, with its constant terms (v^n, gravity, the cell pressure, the
// prescribed velocities); otherwise the same rows' linear part, the Jacobian's action for T = dT, L = dL.
void equation_rows(const cloud::PointCloud& cloud, const Discretisation& ops, std::span<const PointConditions> conditions,
                   std::span<const Tensor> stress, std::span<const Tensor> gradient, const Vector3& gravity, bool affine,
                   double kinematic_scale, double dt, int stride, const OwnedPoints& owned, const Eigen::VectorXd& x,
                   Eigen::VectorXd& r, std::span<const Vector3> staggered) {
  using Balance = PointConditions::Balance;
  const auto& rows = Discretisation::gradient_rows;
  r = Eigen::VectorXd::Zero(x.size());
  for (const std::size_t i : owned.equations) {
    const PointConditions& pc = conditions[i];
    const Vector3 vi = x.segment<3>(stride * static_cast<Eigen::Index>(i));
    Vector3 ri = Vector3::Zero();
    if (pc.balance == Balance::momentum) {
      const wmls::Stencil& s = ops.stencils[i];
      Vector3 div = Vector3::Zero();  // (div T)_a = sum_c d T_ac / d x_c
      if (!staggered.empty() && !std::isnan(staggered[i][0])) {
        div = staggered[i];
      } else {
        for (int jj = 0; jj < s.size(); ++jj) {
          const Tensor& tj = stress[static_cast<std::size_t>(s.neighbours[static_cast<std::size_t>(jj)])];
          for (int c = 0; c < 3; ++c) div += s.coefficients(rows[static_cast<std::size_t>(c)], jj) * tj.col(c);
        }
      }
      const double rho = cloud.density[i];
      ri = affine ? Vector3(cloud.smoothing_length[i] * (rho / dt * (vi - cloud.velocity[i]) - div - rho * gravity))  // (6.1), (5.2)
                  : Vector3(cloud.smoothing_length[i] * (rho / dt * vi - div));
    } else {
      const Vector3& n = pc.normal;
      ri = affine ? Vector3((stress[i] + pc.pressure * Tensor::Identity()) * n - pc.traction) : Vector3(stress[i] * n);
      if (pc.balance == Balance::membrane)
        ri += dt * (cloud.stress[i] + pc.pressure * Tensor::Identity()) * normal_rate(gradient[i], n);
    }
    for (std::size_t m = 0; m < 3; ++m) {
      const auto row = stride * static_cast<Eigen::Index>(i) + static_cast<Eigen::Index>(m);
      const double prescribed = affine ? pc.velocity[m] : 0.0;
      r[row] = static_cast<int>(m) < pc.kinematic ? kinematic_scale * (pc.direction[m].dot(vi) - prescribed)
                                                  : pc.direction[m].dot(ri);
    }
  }
}

}  // namespace

Eigen::VectorXd step_start(const cloud::PointCloud& cloud, std::span<const PointConditions> conditions,
                           const Centring& centring, const BoundaryConditions& bc, const Material& material, double dt,
                           int stride, Eigen::Index unknowns) {
  namespace sf = cloud::surface;
  const bool at_rest = std::all_of(cloud.velocity.begin(), cloud.velocity.end(), [](const Vector3& v) { return v.isZero(0.0); });
  double bottom = std::numeric_limits<double>::infinity(), top = -bottom;
  for (std::size_t i = 0; at_rest && i < cloud.size(); ++i) {
    if (cloud.surfaces[i] & sf::bottom) bottom = std::min(bottom, cloud.position[i][0]);
    if (cloud.surfaces[i] & sf::top) top = std::max(top, cloud.position[i][0]);
  }
  const bool homogeneous = at_rest && bc.plate_velocity != 0.0 && top > bottom;
  Tensor l = Tensor::Zero();
  if (homogeneous) {
    l(0, 0) = bc.plate_velocity / (top - bottom);
    try {
      l.bottomRightCorner<2, 2>() = homogeneous_velocity_gradient(material, cloud, bc, dt).bottomRightCorner<2, 2>();
    } catch (const StepFailure&) {
      // Only a start: the step itself says whether the law admits it.
    }
  }
  Eigen::VectorXd x = Eigen::VectorXd::Zero(unknowns);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vector3 v = homogeneous ? Vector3(l * (cloud.position[i] - bottom * Vector3::UnitX())) : cloud.velocity[i];
    x.segment<3>(stride * static_cast<Eigen::Index>(i)) = with_prescribed_velocity(v, conditions[i]);
  }
  centring.remove_modes(x, stride);
  return x;
}

Tensor rotation_block(const PointConditions& pc) {
  Tensor q;
  for (int m = 0; m < 3; ++m) q.col(m) = pc.direction[static_cast<std::size_t>(m)];
  return q;
}

Eigen::SparseMatrix<double, Eigen::RowMajor, int> condition_rotation(std::span<const PointConditions> conditions,
                                                                     int stride) {
  std::vector<Eigen::Triplet<double, int>> entries;
  entries.reserve(static_cast<std::size_t>(stride + 6) * conditions.size());
  for (std::size_t i = 0; i < conditions.size(); ++i) {
    const int base = stride * static_cast<int>(i);
    const Tensor block = rotation_block(conditions[i]);
    for (int m = 0; m < 3; ++m)
      for (int c = 0; c < 3; ++c)
        if (block(c, m) != 0.0) entries.emplace_back(base + c, base + m, block(c, m));
    for (int extra = 3; extra < stride; ++extra) entries.emplace_back(base + extra, base + extra, 1.0);
  }
  const int size = stride * static_cast<int>(conditions.size());
  Eigen::SparseMatrix<double, Eigen::RowMajor, int> q(size, size);
  q.setFromTriplets(entries.begin(), entries.end());
  return q;
}

void step_residual(const cloud::PointCloud& cloud, const Discretisation& ops, std::span<const PointConditions> conditions,
                   std::span<const Tensor> stress, std::span<const Tensor> gradient, const Vector3& gravity,
                   double kinematic_scale, double dt, int stride, const OwnedPoints& owned, const Eigen::VectorXd& x,
                   Eigen::VectorXd& r, std::span<const Vector3> staggered) {
  equation_rows(cloud, ops, conditions, stress, gradient, gravity, true, kinematic_scale, dt, stride, owned, x, r, staggered);
}

double largest_equation_residual(std::span<const PointConditions> conditions, int stride, int border,
                                 const Eigen::VectorXd& r, wmls::PointIndex* where) {
  double worst = r.tail(border).lpNorm<Eigen::Infinity>();
  if (where) *where = -1;
  for (std::size_t i = 0; i < conditions.size(); ++i)
    for (int m = conditions[i].kinematic; m < 3; ++m) {
      const double ri = std::abs(r[stride * static_cast<Eigen::Index>(i) + m]);
      if (!(ri <= worst)) {
        worst = ri;
        if (where) *where = static_cast<wmls::PointIndex>(i);
      }
    }
  return worst;
}

void apply_step_jacobian(const cloud::PointCloud& cloud, const Discretisation& ops,
                         std::span<const PointConditions> conditions, std::span<const StressByGradient> stress_by_gradient,
                         double kinematic_scale, double dt, int stride, const OwnedPoints& owned,
                         const Eigen::VectorXd& x, Eigen::VectorXd& y, const StaggeredChange& staggered) {
  const std::size_t n = cloud.size();
  auto velocity = [&](std::size_t k) -> Vector3 { return x.segment<3>(stride * static_cast<Eigen::Index>(k)); };
  std::vector<Tensor> gradient_change(n), stress_change(n);
  for (const std::size_t j : owned.states) {
    const Tensor dl = velocity_gradient(ops.stencils[j], velocity);
    gradient_change[j] = dl;
    stress_change[j] = from_nine_components(stress_by_gradient[j] * nine_components(dl));
  }
  const std::vector<Vector3> divergence = staggered ? staggered(x, gradient_change) : std::vector<Vector3>{};
  equation_rows(cloud, ops, conditions, stress_change, gradient_change, Vector3::Zero(), false, kinematic_scale, dt, stride,
                owned, x, y, divergence);
}

solve::Rows equation_points(std::size_t points) {
  const auto n = static_cast<Eigen::Index>(points);
  solve::Rows union_of{n, 0};
  for (Eigen::Index blocks = n; blocks <= n + kBorderBlocks; ++blocks) {
    const solve::Rows r = solve::owned_rows(blocks, 1);
    union_of.begin = std::min(union_of.begin, r.begin);
    union_of.end = std::max(union_of.end, r.end);
  }
  return {std::min(union_of.begin, n), std::min(union_of.end, n)};
}

std::vector<std::size_t> states_read(const Discretisation& ops, std::span<const std::size_t> equations) {
  std::vector<char> state(ops.stencils.size(), 0);
  for (const std::size_t i : equations) {
    state[i] = 1;
    for (const wmls::PointIndex k : ops.stencils[i].neighbours) state[static_cast<std::size_t>(k)] = 1;
  }
  std::vector<std::size_t> states;
  for (std::size_t i = 0; i < state.size(); ++i)
    if (state[i] != 0) states.push_back(i);
  return states;
}

OwnedPoints owned_points(const Discretisation& ops, int stride, int border, bool whole) {
  const std::size_t n = ops.stencils.size();
  const auto point_rows = stride * static_cast<Eigen::Index>(n);
  if (border > kBorderBlocks * stride) throw std::logic_error("owned_points: a border beyond kBorderBlocks");
  OwnedPoints owned;
  // The points of rows [begin, end), which may lie in the border (the last rank's end; all of them
  // where the ranks are more than the points' blocks).
  const solve::Rows rows = solve::owned_rows(point_rows + border, stride);
  owned.own = {std::min(rows.begin, point_rows) / stride, (std::min(rows.end, point_rows) + stride - 1) / stride};
  const solve::Rows equations = whole ? solve::Rows{0, static_cast<Eigen::Index>(n)} : equation_points(n);
  for (Eigen::Index i = equations.begin; i < equations.end; ++i) owned.equations.push_back(static_cast<std::size_t>(i));
  owned.states = states_read(ops, owned.equations);
  return owned;
}

void told_to_every_rank(const std::function<void()>& work) {
  std::string what;
  long point = -1;
  try {
    work();
  } catch (const StepFailure& e) {
    what = e.what(), point = e.point();
  } catch (const MaterialError& e) {
    what = e.what(), point = e.point();
  }
  solve::first_told_of_ranks(what, point);
  if (!what.empty()) throw StepFailure(static_cast<wmls::PointIndex>(point), what);
}

}  // namespace mfsoil::scenario
