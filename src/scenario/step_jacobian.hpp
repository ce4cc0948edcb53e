// The step's equations of both schemes, written once: their residual from the stress at the end of the
// step, and the action of their Jacobian on a velocity change (for the Krylov solvers of SPARC's
// matrix-free Newton and FPM's Newton corrections). The rows are those of scenario::point_conditions in
// each point's condition directions:
//   momentum (interior):  h_i (rho_i (v_i - v^n_i) / dt - sum_j s_ij . T_j - rho_i g)   (6.1), (5.2)
//   plates and walls:     ((T_i + sigma_c I) n) . d
//   membrane:             ((T_i + p I) n - t_m + dt (T^n_i + p I) n'(L_i)) . d,  n' = -L^T n + (n . L n) n,
//                         p = sigma_c (+ the rubber membrane's p_m), t_m its tangential traction (0 without)
//   prescribed:           kinematic_scale (v_i . d - v_prescribed)
// with T_j = T^{n+1}_j and L_j = grad v on j's gradient stencil; linearised, dL_j = grad dv and dT_j =
// M_j : dL_j, M_j = dT_j / dL_j (9 x 9, entry (3a + c, 3p + q)) at the iterate: dt d(W T - T W + H)/dL
// for an explicit stress update. O(N x neighbours) per product, O(N) memory: the neighbours-of-
// neighbours matrix is never formed.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <functional>
#include <span>
#include <vector>

#include "material/material.hpp"
#include "scenario/centring.hpp"
#include "scenario/point_conditions.hpp"
#include "scenario/scheme.hpp"
#include "solve/petsc.hpp"

namespace mfsoil::scenario {

using StressByGradient = Eigen::Matrix<double, 9, 9>;

// The points whose rows this rank may own in any of a step's systems on a cloud of `points` points: the
// union of its rows' points in the systems of every stride (unknowns per point) with a border of up to
// kBorderBlocks blocks of constraint rows after the points' (scenario::Centring's at most 6 rows: two
// blocks of 3 or 4), whose blocks shift the split of the points by a few. Contiguous; every point on
// one rank. What a step reads of the operators on several ranks is the operators of these points and of
// their neighbours (OperatorBuilder::build), which the framework can so build before the scheme has
// told its border.
inline constexpr int kBorderBlocks = 2;
solve::Rows equation_points(std::size_t points);

// The points whose rows this rank computes in a step's residuals, actions and assembled matrices, and
// the points whose state (stress, velocity gradient and their derivatives) those rows read: on several
// ranks each rank computes its equation_points (the rows it owns, solve::owned_rows, among them) and no
// other. On one rank every point.
struct OwnedPoints {
  // The points of this rank's rows of the step's nonlinear system: the ranks' ranges one after another,
  // covering the cloud (solve::gather_on_all_ranks of per-point results).
  solve::Rows own;
  std::vector<std::size_t> equations;  // ascending: equation_points (or every point)
  std::vector<std::size_t> states;     // ascending: the equations' points and their stencils' neighbours
};
// For a step of `stride` unknowns per point and `border` rows after the points' (scenario::Centring). whole:
// every point on every rank (an assembled matrix checked or factored whole), `own` as above.
OwnedPoints owned_points(const Discretisation& ops, int stride, int border, bool whole = false);
// The points of `equations` and their stencils' neighbours, ascending.
std::vector<std::size_t> states_read(const Discretisation& ops, std::span<const std::size_t> equations);

// Per-point results computed at the points of `own` (each a `per_point` doubles in values; `own` the
// ranks' ranges one after another, covering all), sent to every rank: afterwards every rank holds all.
// Nothing on one rank.
template <typename T>
void gather_points(std::vector<T>& values, solve::Rows own) {
  static_assert(sizeof(T) % sizeof(double) == 0);
  constexpr int per_point = static_cast<int>(sizeof(T) / sizeof(double));
  solve::gather_on_all_ranks(std::span<double>(reinterpret_cast<double*>(values.data()), values.size() * per_point),
                             per_point, own);
}
// The points whose share of the work after a step (the law's update, the accumulated strain, the
// membrane's normals) this rank does, then sent to all (gather_points): the cloud's points split evenly,
// among this rank's equation_points, so that their operators are built. Every point on one rank.
inline solve::Rows own_share(std::size_t points) { return solve::owned_rows(static_cast<Eigen::Index>(points), 1); }

// Runs this rank's share of a step's per-point work (which calls nothing collective), and throws on every
// rank, as a StepFailure, the law's failure (a StepFailure, a MaterialError) that one rank met in it (the
// first rank's that did), so that all cut the step alike. Collective on several ranks.
void told_to_every_rank(const std::function<void()>& work);

// y = J x. stride: unknowns per point in x and y (3: v; 4: v and FPM's eps, which no row depends on and
// whose rows y gets 0 in). conditions[i] for every point of the cloud.
// The iteration's start: v^n with the prescribed components of v^{n+1} imposed and the free rigid motions
// removed (Centring::remove_modes), every other unknown (a pressure, the reactions) 0; `unknowns` in all.
// From rest (v^n = 0 everywhere: the first step of a run) the start is instead the velocity of a
// homogeneous sample, v = L (x - x_bottom e1) with L = homogeneous_velocity_gradient (scenario/
// apparatus.hpp): the axial velocity moving linearly from the bottom plate's to the top plate's and, in
// the triaxial test, the lateral expansion that keeps the lateral stress at the cell pressure. From
// v = 0 the plate's whole motion would be a jump across the first layer of points (Newton needed 5
// iterations for step 1 of the shipped triaxial example, 2 later); without the lateral expansion the
// membrane rows start out of balance (3 iterations: docs/benchmarks.md, "24 December 2026, evening").
// Where the law gives no such lateral stretching, the axial velocity alone.
Eigen::VectorXd step_start(const cloud::PointCloud& cloud, std::span<const PointConditions> conditions,
                           const Centring& centring, const BoundaryConditions& bc, const Material& material, double dt,
                           int stride, Eigen::Index unknowns);

// A point's velocity block of condition_rotation: its condition directions as the columns.
Tensor rotation_block(const PointConditions& pc);

// Q, block diagonal with each point's condition directions as the columns of its velocity block (and 1
// for every further unknown of the point): in the unknowns u = Q^T v a prescribed component's row is
// kinematic_scale u_m and an equation's diagonal entry is that of its own direction, so that the
// relaxation of AMG meets no zero diagonal (the rows are in the directions, the Cartesian unknowns not).
Eigen::SparseMatrix<double, Eigen::RowMajor, int> condition_rotation(std::span<const PointConditions> conditions,
                                                                     int stride);

// r = R(x) at the rows of owned.equations (0 elsewhere) for stress[j] = T^{n+1}_j and gradient[j] = L_j
// at the points of owned.states (the scheme's, from the velocity part of x). stride: unknowns per point
// (3: v; 4: v and FPM's eps, whose rows r gets 0 in); r has x's size, rows beyond the points' (a
// border) 0. staggered: where not empty, the divergence of the momentum rows that take it from the
// stress points (scenario::StaggeredBalance), NaN at the others.
void step_residual(const cloud::PointCloud& cloud, const Discretisation& ops, std::span<const PointConditions> conditions,
                   std::span<const Tensor> stress, std::span<const Tensor> gradient, const Vector3& gravity,
                   double kinematic_scale, double dt, int stride, const OwnedPoints& owned, const Eigen::VectorXd& x,
                   Eigen::VectorXd& r, std::span<const Vector3> staggered = {});

// The largest equation row of r in kPa (not the prescribed rows, satisfied exactly from the start, nor
// rows beyond the first three of a point), and its point; the `border` rows after the points' count as
// equations without a point (where = -1).
double largest_equation_residual(std::span<const PointConditions> conditions, int stride, int border,
                                 const Eigen::VectorXd& r, wmls::PointIndex* where = nullptr);

// The change of the staggered rows' divergence (as step_residual's `staggered`) for a change x of the
// unknowns whose points' velocity gradients change by the second argument (at owned.states).
using StaggeredChange = std::function<std::vector<Vector3>(const Eigen::VectorXd&, std::span<const Tensor>)>;

// y = J x at the rows of owned.equations (0 elsewhere), stress_by_gradient given at owned.states;
// staggered, where set, the change of the rows that take their divergence from the stress points.
void apply_step_jacobian(const cloud::PointCloud& cloud, const Discretisation& ops,
                         std::span<const PointConditions> conditions, std::span<const StressByGradient> stress_by_gradient,
                         double kinematic_scale, double dt, int stride, const OwnedPoints& owned,
                         const Eigen::VectorXd& x, Eigen::VectorXd& y, const StaggeredChange& staggered = {});

}  // namespace mfsoil::scenario
