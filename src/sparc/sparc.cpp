#include "sparc/sparc.hpp"

#include <fmt/format.h>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "scenario/centring.hpp"
#include "scenario/kinematics.hpp"
#include "scenario/material_fields.hpp"
#include "scenario/nonlinear_step.hpp"
#include "scenario/staggered_balance.hpp"
#include "scenario/step_jacobian.hpp"
#include "solve/row_fill.hpp"
#include "scenario/point_conditions.hpp"
#include "scenario/resources.hpp"

namespace mfsoil::sparc {
namespace {

using scenario::PointConditions;
using Balance = PointConditions::Balance;
using Matrix93 = Eigen::Matrix<double, 9, 3>;
using Matrix99 = Eigen::Matrix<double, 9, 9>;

using scenario::kComponent;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// dT^{n+1}(a, c) / dL(p, q) at one point, entry (3a + c, 3p + q): dt (dH/dD dD/dL + d(W T - T W)/dL).
Matrix99 stress_derivative(const Jacobian6& dh_dd, const Tensor& t, double dt, bool jaumann) {
  return dt * scenario::stress_rate_by_velocity_gradient(dh_dd, t, jaumann);
}

// e^{n+1} from e^n and tr L^{n+1}: the mass balance with div v^{n+1} = tr L^{n+1} (Sect. 6.1).
double next_void_ratio(double e, double trace, double dt) { return e + dt * (1.0 + e) * trace; }

// Which derivatives an evaluation keeps: none (a line-search trial), dT_j/dL_j of every point (enough
// for the Jacobian's action and the compact matrix, O(N)), or also dT_j/dv_k for every neighbour k
// (the assembled exact Jacobian, O(N x neighbours) 9 x 3 blocks).
enum class Derivatives { none, gradient, full };

// Everything one Newton iterate needs, at the points of Step::owned() (their states; the residual's
// rows of its equations).
struct Iterate {
  std::vector<Tensor> velocity_gradient;  // L_i = grad v at v
  std::vector<Tensor> stress;             // T_i^{n+1}(v)
  std::vector<Matrix93> stress_by_velocity;  // dT_j/dv_k for k in the stencil of j (CSR by offsets)
  std::vector<Matrix99> stress_by_gradient;  // dT_j/dL_j
  scenario::EdgeIterate edges;            // at the stress points, with settings.staggered
  Eigen::VectorXd residual;               // 3 rows per point, in the point's condition directions
};

class Step {
 public:
  // whole: every rank computes every row (the assembled exact Jacobian of a direct solve, checked and
  // factored whole); otherwise the rows it owns.
  Step(const Material& material, const SparcSettings& settings, const cloud::PointCloud& cloud,
       const scenario::Discretisation& ops, const scenario::BoundaryConditions& bc, double dt, bool whole)
      : material_(material), settings_(settings), cloud_(cloud), ops_(ops), bc_(bc), dt_(dt), n_(cloud.size()),
        states_(material, cloud) {
    conditions_.reserve(n_);
    for (std::size_t i = 0; i < n_; ++i) conditions_.push_back(scenario::point_conditions(cloud, i, bc));
    centring_ = scenario::Centring(cloud, conditions_);
    owned_ = scenario::owned_points(ops, 3, centring_.size(), whole);
    if (settings.staggered) {
      balance_.emplace(material, cloud, ops, conditions_, states_, owned_, dt, settings.jaumann,
                       scenario::VoidRatioRule{next_void_ratio, false});
      std::vector<std::size_t> states;
      std::set_union(owned_.states.begin(), owned_.states.end(), balance_->points_read().begin(),
                     balance_->points_read().end(), std::back_inserter(states));
      owned_.states = std::move(states);
    }
    offsets_.assign(n_ + 1, 0);
    for (std::size_t i = 0; i < n_; ++i) offsets_[i + 1] = offsets_[i] + ops.stencils[i].neighbours.size();
    stress_scale_ = scenario::stress_scale(cloud, bc);
    // Prescribed components are rows d . v = value, scaled like the diagonal of the equations
    // (rho h / dt + dt E / h, with E the material's stiffness under isotropic compression) so that
    // pivoting treats both alike. From the state only, not from v: the residual stays a fixed function.
    double diagonal = 0.0;
    const Tensor compression = -Tensor::Identity() / std::sqrt(3.0);
    for (std::size_t i = 0; i < n_; ++i) {
      const double e = states_.law_void_ratio(i, cloud.void_ratio[i]);
      const double stiffness = material.stress_rate_tangent(cloud.stress[i], compression, e, states_.at(i, dt)).norm();
      const double h = cloud.smoothing_length[i];
      diagonal += cloud.density[i] * h / dt + dt * stiffness / h;
    }
    kinematic_scale_ = n_ > 0 ? diagonal / static_cast<double>(n_) : 1.0;
  }

  double stress_scale() const { return stress_scale_; }
  double kinematic_scale() const { return kinematic_scale_; }
  const scenario::Centring& centring() const { return centring_; }
  const std::vector<PointConditions>& conditions() const { return conditions_; }
  // Newton's unknowns: the velocities (3 per point), then the centring reactions (scenario::Centring).
  Eigen::Index unknowns() const { return 3 * static_cast<Eigen::Index>(n_) + centring_.size(); }
  const scenario::MaterialStates& material_states() const { return states_; }
  const scenario::OwnedPoints& owned() const { return owned_; }
  const std::optional<scenario::StaggeredBalance>& balance() const { return balance_; }

  // dT_i/dv_k for neighbour kk of i, from dT_i/dL_i and i's gradient stencil.
  Matrix93 stress_by_neighbour(const Iterate& it, std::size_t i, int kk) const {
    const auto& rows = scenario::Discretisation::gradient_rows;
    const Matrix99& m = it.stress_by_gradient[i];
    const wmls::Stencil& s = ops_.stencils[i];
    Matrix93 g = Matrix93::Zero();
    for (int b = 0; b < 3; ++b)
      for (int q = 0; q < 3; ++q) g.col(b) += m.col(3 * b + q) * s.coefficients(rows[static_cast<std::size_t>(q)], kk);
    return g;
  }

  // Newton's start (scenario::step_start).
  Eigen::VectorXd initial_guess() const { return scenario::step_start(cloud_, conditions_, centring_, bc_, material_, dt_, 3, unknowns()); }

  // L, T^{n+1} and the residual at v, with the derivatives asked for, at the points of owned(). Throws
  // StepFailure at the first point whose state is not finite.
  void evaluate(const Eigen::VectorXd& v, Derivatives derivatives, Iterate& it) const {
    it.velocity_gradient.resize(n_);
    it.stress.resize(n_);
    if (derivatives != Derivatives::none) it.stress_by_gradient.resize(n_);
    if (derivatives == Derivatives::full) it.stress_by_velocity.resize(offsets_[n_]);
    const auto& rows = scenario::Discretisation::gradient_rows;
    for (const std::size_t j : owned_.states) {
      const wmls::Stencil& s = ops_.stencils[j];
      const Tensor l = scenario::velocity_gradient(
          s, [&](std::size_t k) -> Vector3 { return v.segment<3>(3 * static_cast<Eigen::Index>(k)); });
      const Tensor& t = cloud_.stress[j];
      Jacobian6 dh_dd;
      const Tensor rate =
          material_stress_rate(material_, t, l, states_.law_void_ratio(j, cloud_.void_ratio[j]), states_.at(j, dt_),
                               settings_.jaumann, &dh_dd);
      it.velocity_gradient[j] = l;
      it.stress[j] = t + dt_ * rate;
      if (!it.stress[j].allFinite() || !l.allFinite()) {
        throw scenario::StepFailure(static_cast<wmls::PointIndex>(j),
                                    fmt::format("SPARC: non-finite stress or velocity gradient at point {}", j));
      }
      if (derivatives == Derivatives::none) continue;
      const Matrix99 m = stress_derivative(dh_dd, t, dt_, settings_.jaumann);
      it.stress_by_gradient[j] = m;
      if (derivatives == Derivatives::gradient) continue;
      for (int kk = 0; kk < s.size(); ++kk) {
        Matrix93& g = it.stress_by_velocity[offsets_[j] + static_cast<std::size_t>(kk)];
        for (int b = 0; b < 3; ++b) {
          g.col(b).setZero();
          for (int q = 0; q < 3; ++q) g.col(b) += m.col(3 * b + q) * s.coefficients(rows[static_cast<std::size_t>(q)], kk);
        }
      }
    }
    if (balance_) balance_->evaluate(v, 3, it.velocity_gradient, derivatives != Derivatives::none, it.edges);
    residual(v, it);
  }

  // The Jacobian of the residual at the iterate (evaluated with full derivatives; with gradient ones
  // when compact). compact: the momentum rows
  // with the stress derivative frozen at the point, div(dT/dL : grad dv) ~ dT_i/dL_i : grad grad dv with
  // second-derivative stencils, so that a row couples only the point's own neighbours (the exact rows
  // reach the neighbours of the neighbours, about five times as many): the preconditioner of the
  // iterative solvers.
  // centred: with the centring's rows and columns (scenario::Centring); the matrix-free solvers work in
  // the velocities alone and project the free rigid motions out instead.
  // in_directions: the columns in the unknowns u = Q^T v of the iterative solvers (J Q, rotation()),
  // each block turned as it is assembled (a third of the assembly's time went to the product with Q).
  // Without the border, row by row (solve::RowFill: the matrix's memory and a chunk at most).
  solve::SparseMatrix jacobian(const Iterate& it, bool compact = false, bool centred = true, bool in_directions = false) const {
    const auto points = static_cast<Eigen::Index>(3 * n_);
    if (!centred || centring_.size() == 0) {
      solve::RowFill fill(points, points);
      jacobian_rows(it, compact, in_directions, [&](int r, int c, double v) { fill.add(r, c, v); });
      return fill.finish();
    }
    std::vector<Eigen::Triplet<double, int>> entries;
    // The compact rows touch the point's own neighbours, the exact ones about 8 times as many.
    entries.reserve(offsets_[n_] * 9 * (compact ? 1 : 8));
    jacobian_rows(it, compact, in_directions, [&](int r, int c, double v) { entries.emplace_back(r, c, v); });
    centring_.add_to_matrix(conditions_, kinematic_scale_, 3, entries);
    const auto size = points + centring_.size();
    solve::SparseMatrix jac(size, size);
    jac.setFromTriplets(entries.begin(), entries.end());
    return jac;
  }

 private:
  // The point rows of jacobian, in row order, as put(row, column, value).
  template <class Put>
  void jacobian_rows(const Iterate& it, bool compact, bool in_directions, Put&& put) const {
    scenario::BlockRow<Tensor> row(n_);  // d(vector residual at i)/dv_k, before projection on the directions
    for (const std::size_t i : owned_.equations) {
      const PointConditions& pc = conditions_[i];
      const wmls::Stencil& si = ops_.stencils[i];
      row.clear();
      auto at = [&](std::size_t k) -> Tensor& { return row.at(k); };
      if (pc.kinematic < 3) {
        if (pc.balance == Balance::momentum) {
          const double hi = cloud_.smoothing_length[i];
          at(i) += (hi * cloud_.density[i] / dt_) * Tensor::Identity();
          if (compact) {
            const wmls::Stencil& s2 = ops_.second_derivatives[i];
            const Matrix99& m = it.stress_by_gradient[i];
            for (int kk = 0; kk < s2.size(); ++kk) {
              Tensor& bk = at(static_cast<std::size_t>(s2.neighbours[static_cast<std::size_t>(kk)]));
              // -h_i sum_{c,q} dT_i(a, c)/dL(b, q) d^2/(dx_c dx_q) at k
              for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) {
                  double sum = 0.0;
                  for (int c = 0; c < 3; ++c)
                    for (int q = 0; q < 3; ++q) sum += m(3 * a + c, 3 * b + q) * s2.coefficients(kComponent[c][q], kk);
                  bk(a, b) -= hi * sum;
                }
            }
          }
          const bool staggered = !compact && balance_ && balance_->staggered(i);
          if (staggered) balance_->add_divergence_derivative(i, it.edges, hi, row);
          for (int jj = 0; !compact && !staggered && jj < si.size(); ++jj) {
            const auto j = static_cast<std::size_t>(si.neighbours[static_cast<std::size_t>(jj)]);
            const Vector3 sij = scenario::gradient_weights(si, jj);
            const wmls::Stencil& sj = ops_.stencils[j];
            for (int kk = 0; kk < sj.size(); ++kk) {
              const Matrix93& g = it.stress_by_velocity[offsets_[j] + static_cast<std::size_t>(kk)];
              Tensor& bk = at(static_cast<std::size_t>(sj.neighbours[static_cast<std::size_t>(kk)]));
              // -h_i sum_c s_i(c, j) dT_j(a, c)/dv_k(b)
              for (int a = 0; a < 3; ++a)
                bk.row(a) -= hi * (sij[0] * g.row(3 * a) + sij[1] * g.row(3 * a + 1) + sij[2] * g.row(3 * a + 2));
            }
          }
        } else {
          const Vector3& n = pc.normal;
          const Tensor shifted = cloud_.stress[i] + pc.pressure * Tensor::Identity();
          for (int kk = 0; kk < si.size(); ++kk) {
            const Matrix93 g = stress_by_neighbour(it, i, kk);
            Tensor& bk = at(static_cast<std::size_t>(si.neighbours[static_cast<std::size_t>(kk)]));
            for (int a = 0; a < 3; ++a) bk.row(a) += n[0] * g.row(3 * a) + n[1] * g.row(3 * a + 1) + n[2] * g.row(3 * a + 2);
            if (pc.balance == Balance::membrane) {
              // d n'_m / d v_k(b) = n_b (-s(m, k) + (s(., k) . n) n_m)
              const Vector3 sk = scenario::gradient_weights(si, kk);
              const Vector3 dn = -sk + sk.dot(n) * n;
              bk += dt_ * (shifted * dn) * n.transpose();
            }
          }
        }
      }
      const auto row0 = static_cast<int>(3 * i);
      for (int m = 0; m < 3; ++m) {
        const Vector3& d = pc.direction[static_cast<std::size_t>(m)];
        if (m < pc.kinematic) {
          Eigen::RowVector3d k = d.transpose();
          if (in_directions) k = k * scenario::rotation_block(pc);
          for (int c = 0; c < 3; ++c)
            if (k[c] != 0.0) put(row0 + m, row0 + c, kinematic_scale_ * k[c]);
          continue;
        }
        for (std::size_t b = 0; b < row.columns().size(); ++b) {
          const std::size_t k = row.columns()[b];
          Eigen::RowVector3d r = d.transpose() * row.block(b);
          if (in_directions) r = r * scenario::rotation_block(conditions_[k]);
          for (int c = 0; c < 3; ++c)
            if (r[c] != 0.0) put(row0 + m, static_cast<int>(3 * k) + c, r[c]);
        }
      }
    }
  }

 public:

  // y = J x with the exact Jacobian at the iterate (evaluated with at least gradient derivatives),
  // without assembling it: dL_j = G_j x and dT_j = dT_j/dL_j : dL_j at every point, then the rows
  // apply the divergence stencils to dT (6.1), or the normal and n' to it at the boundary. O(N x
  // neighbours) time and O(N) memory, where the assembled rows reach the neighbours' neighbours.
  // x and y: velocities only, or with the centring's reactions and rows after them (the bordered system).
  void apply_jacobian(const Iterate& it, const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
    scenario::StaggeredChange staggered;
    if (balance_)
      staggered = [&](const Eigen::VectorXd& dx, std::span<const Tensor> dl) {
        return balance_->divergence_change(it.edges, dx, 3, dl);
      };
    scenario::apply_step_jacobian(cloud_, ops_, conditions_, it.stress_by_gradient, kinematic_scale_, dt_, 3, owned_, x, y,
                                  staggered);
    if (x.size() == unknowns()) centring_.add_to_residual(x, conditions_, kinematic_scale_, 3, y);
  }

  // Q of the unknowns u = Q^T v (scenario::condition_rotation).
  solve::SparseMatrix rotation() const { return scenario::condition_rotation(conditions_, 3); }

  // The rigid-body motions in the unknowns u = Q^T v (scenario::rigid_body_modes).
  Eigen::MatrixXd rigid_body_modes() const { return scenario::rigid_body_modes(cloud_, conditions_); }

 private:
  void residual(const Eigen::VectorXd& v, Iterate& it) const {
    scenario::step_residual(cloud_, ops_, conditions_, it.stress, it.velocity_gradient, bc_.gravity, kinematic_scale_, dt_, 3,
                            owned_, v, it.residual, it.edges.divergence);
    centring_.add_to_residual(v, conditions_, kinematic_scale_, 3, it.residual);
  }

  const Material& material_;
  const SparcSettings& settings_;
  const cloud::PointCloud& cloud_;
  const scenario::Discretisation& ops_;
  const scenario::BoundaryConditions& bc_;
  double dt_;
  std::size_t n_;
  scenario::MaterialStates states_;  // the law's state variables of every point at the step's start
  std::vector<PointConditions> conditions_;
  scenario::Centring centring_;
  scenario::OwnedPoints owned_;
  std::optional<scenario::StaggeredBalance> balance_;
  std::vector<std::size_t> offsets_;
  double stress_scale_ = 1.0;
  double kinematic_scale_ = 1.0;
};

// SPARC's step as the shared nonlinear solve sees it (scenario::StepEquations): the unknowns are the
// velocities and the centring's reactions, the residual and Jacobian those of Step. A direct solve (small
// clouds) gets the assembled exact Jacobian; an iterative one the exact Jacobian as an operator and the
// compact matrix as the preconditioner's, in the unknowns of the condition directions (Step::rotation),
// with the rigid-body motions as its near-null space.
class Equations final : public scenario::StepEquations {
 public:
  // set_up: the iterative solve's preconditioner is set up on this step's compact matrix; otherwise the
  // solver's, of an earlier step, is kept (solve::PreconditionerReuse).
  Equations(const Step& step, double target, solve::LinearSolver& solver, solve::LinearSolver& centred,
            scenario::StepReport& report, bool set_up)
      : StepEquations(step.conditions(), 3, step.centring().size(), target), step_(step), solver_(solver),
        centred_(centred), report_(report), nv_(3 * static_cast<Eigen::Index>(step.conditions().size())),
        matrix_free_(!solver.direct(step.conditions().size())), set_up_(set_up) {
    if (matrix_free_) {
      q_ = step.rotation();
      if (set_up_) solver_.set_near_null_space(step.rigid_body_modes());
      centring_ = step.centring().in_directions(step.conditions(), 3);
    }
  }

  // Step::evaluate with the derivatives the solve needs.
  auto evaluate() const {
    return [this](const Eigen::VectorXd& v, Iterate& it) {
      step_.evaluate(v, matrix_free_ ? Derivatives::gradient : Derivatives::full, it);
    };
  }

  void residual_rows(const Eigen::VectorXd& v, Eigen::VectorXd& r) override {
    const auto start = std::chrono::steady_clock::now();
    try {
      r = iterates_.try_trial(v, evaluate()).residual;
    } catch (...) {
      report_.seconds["residual"] += seconds_since(start);
      throw;
    }
    report_.seconds["residual"] += seconds_since(start);
  }

  void linearise(const Eigen::VectorXd& v) override {
    const auto start = std::chrono::steady_clock::now();
    iterates_.at(v, evaluate());
    if (!matrix_free_) {
      jacobian_ = step_.jacobian(it_);
      solver_.set_matrix(jacobian_);
    } else if (linearisations_ == 0 && centring_.cols() == 0 && set_up_) {
      // The preconditioner is set up at most once per step, from the first iterate's compact matrix: the
      // Krylov method absorbs a preconditioner a Newton iterate old (the iterations did not change),
      // and the setup is a large part of the step; or kept from an earlier step (set_up_).
      solver_.set_operator(action(), step_.jacobian(it_, true, false, true));
    } else if (centring_.cols() == 0) {
      solver_.set_operator(action());
    } else if (linearisations_ == 0) {
      if (set_up_) solver_.set_matrix(step_.jacobian(it_, true, false, true));
      // The setup (and M^{-1} B of the border) counts as the linear solve's.
      report_.seconds["assembly"] += seconds_since(start);
      const auto setup_start = std::chrono::steady_clock::now();
      set_up_bordered();
      report_.seconds["linear solve"] += seconds_since(setup_start);
      ++linearisations_;
      return;
    }
    ++linearisations_;
    report_.seconds["assembly"] += seconds_since(start);
  }

  void apply_jacobian(const Eigen::VectorXd& u, Eigen::VectorXd& y) override {
    if (matrix_free_)
      step_.apply_jacobian(it_, u, y);
    else
      y = jacobian_ * u;
  }

  solve::SolveReport solve_linearised(const Eigen::VectorXd& b, Eigen::VectorXd& y) override {
    const auto start = std::chrono::steady_clock::now();
    solve::SolveReport solved;
    if (!matrix_free_) {
      solved = solver_.solve(b, y);
    } else {
      // Inexact Newton (solve::Forcing): the solves after the first as loose as Newton's convergence
      // allows, none tighter than a linear residual of 0.03 of the target, since the next iterate's
      // residual is then that of the linear model up to O(|dv|^2) (the last Newton step of a tight
      // solve otherwise spends most of the iterations: 1e-8 asked where 1e-4 sufficed). The 2-norm
      // bounds the largest row, which the target is stated for. 0.03, not 0.1: with a loose first solve
      // too, a tenth let the step's stresses land 2.3e-8 from the direct solve's on the jittered
      // 576-point cloud of SparcSolvers.AutoFallsBackToTheLuWhereGamgDoesNotCarryTheCentredSolve (0.03:
      // 8.4e-9, the former forcing 8.3e-9); with the tight first solve both are within that bound.
      const double forcing = forcing_.next(b.norm(), 0.03 * target() / b.norm());
      solved = centring_.cols() == 0 ? solve_velocities(b, y, forcing) : solve_centred(b, y, forcing);
    }
    report_.seconds["preconditioner setup"] += solved.setup_seconds;
    report_.seconds["linear solve"] += seconds_since(start);
    report_.linear_iterations += solved.iterations;
    return solved;
  }

  // The iterate at v: SNES's last, whose residual was the last evaluated (the line search's accepted trial).
  const Iterate& at(const Eigen::VectorXd& v) { return iterates_.at(v, evaluate()); }

 private:
  // J Q on the velocities' unknowns u = Q^T v.
  solve::LinearOperator action() {
    return [this](const Eigen::VectorXd& u, Eigen::VectorXd& out) {
      x_.noalias() = q_ * u;
      step_.apply_jacobian(it_, x_, out);
    };
  }

  solve::SolveReport solve_velocities(const Eigen::VectorXd& b, Eigen::VectorXd& y, double forcing) {
    Eigen::VectorXd u = Eigen::VectorXd::Zero(nv_);
    solver_.set_tolerance(forcing);
    const solve::SolveReport solved = solver_.solve(b, u);
    y.noalias() = q_ * u;
    return solved;
  }

  // The centring (scenario::Centring) by projection: with B its orthonormal modes in u (the constraint's
  // rows and the reactions' columns) and P = I - B B^T, J Q u + B lambda = b, B^T u = 0 is solved as
  // (P J Q P + B B^T) u = P b, then lambda = B^T (b - J Q u): the operator's range is P's for the first
  // term and B's for the second, so B^T u = 0. Its preconditioner solves the compact matrix's centred
  // system [M B; B^T 0] for the first and is B B^T for the second: z = w - M^{-1} B S^{-1} B^T w,
  // w = M^{-1} P y, S = B^T M^{-1} B. M alone is near singular in the free rigid motions that the
  // operator no longer has (GMRES with M^{-1} broke down after 600 iterations at 2.7e-5 on 273 points).
  solve::SolveReport solve_centred(const Eigen::VectorXd& b, Eigen::VectorXd& y, double forcing) {
    const auto project = [&](Eigen::VectorXd& w) { w.noalias() -= centring_ * (centring_.transpose() * w); };
    const solve::LinearOperator jq = [&](const Eigen::VectorXd& u, Eigen::VectorXd& out) {
      projected_ = u;
      project(projected_);
      x_.noalias() = q_ * projected_;
      step_.apply_jacobian(it_, x_, out);
      out.noalias() -= centring_ * modes_of(out);
      out.noalias() += centring_ * (centring_.transpose() * u);
    };
    const solve::LinearOperator precondition = [&](const Eigen::VectorXd& w, Eigen::VectorXd& z) {
      Eigen::VectorXd pw = w;
      project(pw);
      solver_.apply_preconditioner(pw, z);
      Eigen::VectorXd unused;
      bordered_.complete(z, Eigen::VectorXd::Zero(centring_.cols()), unused);
      z.noalias() += centring_ * (centring_.transpose() * w);
    };
    Eigen::VectorXd rhs = b.head(nv_), u = Eigen::VectorXd::Zero(nv_);
    project(rhs);
    centred_.set_tolerance(forcing);
    centred_.set_max_iterations(3000);
    centred_.set_operator(jq, precondition, nv_);
    solve::SolveReport solved = centred_.solve(rhs, u);
    // "auto" takes the LU of the same compact matrix where its multigrid did not carry the solve (a
    // distorted cloud), as its own solves do (solve::LinearSolver::solve).
    if (!solved.ok && solver_.fall_back()) {
      set_up_bordered();
      const solve::SolveReport first = solved;
      u.setZero();
      solved = centred_.solve(rhs, u);
      solved.iterations += first.iterations;
      solved.setup_seconds += first.setup_seconds;
      solved.fallback = first.message;
    }
    project(u);
    y.resize(b.size());
    y.head(nv_).noalias() = q_ * u;
    Eigen::VectorXd ju(nv_);
    step_.apply_jacobian(it_, y.head(nv_), ju);
    const Eigen::VectorXd defect = b.head(nv_) - ju;
    y.tail(centring_.cols()) = modes_of(defect) / step_.kinematic_scale();
    return solved;
  }

  // B^T w for a result w of the Jacobian's action, of which this rank computed only the rows it owns of
  // the velocities' system (solve::owned_rows): the ranks' sums of their own rows, added up.
  Eigen::VectorXd modes_of(const Eigen::VectorXd& w) const {
    const solve::Rows mine = solve::owned_rows(nv_, 3);
    const Eigen::Index rows = mine.end - mine.begin;
    Eigen::VectorXd sum = centring_.middleRows(mine.begin, rows).transpose() * w.segment(mine.begin, rows);
    solve::sum_over_ranks(sum);
    return sum;
  }

  void set_up_bordered() {
    const solve::SolveReport set = solver_.setup();
    report_.seconds["preconditioner setup"] += set.setup_seconds;
    if (!set.ok) throw scenario::StepFailure(-1, "SPARC: " + set.message);
    bordered_ = scenario::BorderedPreconditioner(
        [this](const Eigen::VectorXd& w, Eigen::VectorXd& z) { solver_.apply_preconditioner(w, z); }, centring_,
        centring_.transpose());
  }

  const Step& step_;
  solve::LinearSolver& solver_;
  solve::LinearSolver& centred_;
  scenario::StepReport& report_;
  Eigen::Index nv_;
  bool matrix_free_, set_up_;
  int linearisations_ = 0;
  solve::Forcing forcing_;
  solve::SparseMatrix q_, jacobian_;
  Eigen::MatrixXd centring_;  // the free rigid motions in the unknowns u (columns), if matrix-free
  scenario::BorderedPreconditioner bordered_;
  scenario::Iterates<Iterate> iterates_;
  const Iterate& it_ = iterates_.current();  // the current iterate's, for the Jacobian
  Eigen::VectorXd x_, projected_;
};

}  // namespace

StepSystem step_system(const Material& material, const SparcSettings& settings, const cloud::PointCloud& cloud,
                       const scenario::Discretisation& operators, const scenario::BoundaryConditions& bc, double dt,
                       const Eigen::VectorXd& velocity, bool exact_jacobian) {
  const auto step = std::make_shared<const Step>(material, settings, cloud, operators, bc, dt, true);
  const auto it = std::make_shared<Iterate>();
  Eigen::VectorXd unknowns = Eigen::VectorXd::Zero(step->unknowns());  // velocities, then reactions 0
  unknowns.head(std::min(unknowns.size(), velocity.size())) = velocity.head(std::min(unknowns.size(), velocity.size()));
  step->evaluate(unknowns, exact_jacobian ? Derivatives::full : Derivatives::gradient, *it);
  StepSystem system;
  if (exact_jacobian) system.jacobian = step->jacobian(*it, false, false);
  system.compact = step->jacobian(*it, true, false);
  system.rotation = step->rotation();
  system.residual = it->residual.head(3 * static_cast<Eigen::Index>(cloud.size()));
  system.action = [step, it](const Eigen::VectorXd& x, Eigen::VectorXd& y) { step->apply_jacobian(*it, x, y); };
  return system;
}

StepLinearisation step_amplification(const Material& material, const SparcSettings& settings,
                                   const cloud::PointCloud& cloud, const scenario::Discretisation& operators,
                                   const scenario::BoundaryConditions& bc, double dt, const Eigen::VectorXd& velocity,
                                   double perturbation) {
  const std::size_t n = cloud.size();
  const auto points = static_cast<Eigen::Index>(n);
  const Eigen::Index states = kStateEntries * points;
  if (settings.staggered)
    throw std::invalid_argument("step_amplification: of the collocated balance only (the state is the points')");
  const Step step(material, settings, cloud, operators, bc, dt, true);
  // The converged velocities with the reactions at 0: their share of the residual is scale * lambda,
  // which a perturbation of the state changes only through the kinematic scale, by 1e-7 kPa times that.
  Eigen::VectorXd x = Eigen::VectorXd::Zero(step.unknowns());
  x.head(3 * points) = velocity.head(3 * points);
  Iterate it;
  step.evaluate(x, Derivatives::full, it);
  const Eigen::MatrixXd jacobian(step.jacobian(it));
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(jacobian);

  // The end state's dependence on the velocities: sym T^{n+1}_j on v_k through dT_j/dL_j and j's
  // gradient stencil, e^{n+1}_j = e_j + dt (1 + e_j) tr L_j.
  Eigen::MatrixXd by_velocity = Eigen::MatrixXd::Zero(states, 3 * points);
  for (std::size_t j = 0; j < n; ++j) {
    const wmls::Stencil& s = operators.stencils[j];
    const auto r = kStateEntries * static_cast<Eigen::Index>(j);
    for (int kk = 0; kk < s.size(); ++kk) {
      const auto c = 3 * static_cast<Eigen::Index>(s.neighbours[static_cast<std::size_t>(kk)]);
      const Matrix93 g = step.stress_by_neighbour(it, j, kk);
      const Vector3 w = scenario::gradient_weights(s, kk);
      for (int b = 0; b < 3; ++b) {
        for (int k = 0; k < 6; ++k) {
          const auto [a, cc] = kSymIndex[static_cast<std::size_t>(k)];
          by_velocity(r + k, c + b) += 0.5 * (g(3 * a + cc, b) + g(3 * cc + a, b));
        }
        by_velocity(r + 6, c + b) += dt * (1.0 + cloud.void_ratio[j]) * w[b];
      }
    }
  }

  // Columns of the state: the residual's and the end state's change at the converged velocity.
  Eigen::MatrixXd residual_by_state(step.unknowns(), states), held(states, states);
  cloud::PointCloud moved = cloud;
  Iterate trial;
  const auto end_state = [&](const cloud::PointCloud& c, Eigen::VectorXd& r, Eigen::VectorXd& end) {
    const Step perturbed(material, settings, c, operators, bc, dt, true);
    perturbed.evaluate(x, Derivatives::none, trial);
    r = trial.residual;
    end.resize(states);
    for (std::size_t j = 0; j < n; ++j) {
      const auto at = kStateEntries * static_cast<Eigen::Index>(j);
      end.segment<6>(at) = to_components(0.5 * (trial.stress[j] + trial.stress[j].transpose()));
      end(at + 6) = c.void_ratio[j] + dt * (1.0 + c.void_ratio[j]) * trial.velocity_gradient[j].trace();
    }
  };
  const double stress_step = perturbation * step.stress_scale();
  Eigen::VectorXd r_plus, r_minus, end_plus, end_minus;
  for (std::size_t p = 0; p < n; ++p) {
    for (int k = 0; k < kStateEntries; ++k) {
      const double h = k < 6 ? stress_step : perturbation;
      const auto shift = [&](double by) {
        if (k < 6)
          moved.stress[p] = cloud.stress[p] + by * unit_component(k);
        else
          moved.void_ratio[p] = cloud.void_ratio[p] + by;
      };
      shift(h);
      end_state(moved, r_plus, end_plus);
      shift(-h);
      end_state(moved, r_minus, end_minus);
      shift(0.0);
      const Eigen::Index col = kStateEntries * static_cast<Eigen::Index>(p) + k;
      residual_by_state.col(col) = (r_plus - r_minus) / (2.0 * h);
      held.col(col) = (end_plus - end_minus) / (2.0 * h);
    }
  }
  const Eigen::MatrixXd velocity_by_state = -lu.solve(residual_by_state).topRows(3 * points);
  StepLinearisation out;
  out.amplification = held + by_velocity * velocity_by_state;
  const Eigen::VectorXd sigma = Eigen::BDCSVD<Eigen::MatrixXd>(jacobian).singularValues();
  out.jacobian_singular_ratio = sigma.minCoeff() / sigma.maxCoeff();
  return out;
}

Sparc::Sparc(const Material& material, SparcSettings settings)
    : material_(material), settings_(std::move(settings)),
      solver_(std::make_unique<solve::LinearSolver>(solve::System::velocity, settings_.solver)),
      centred_(std::make_unique<solve::LinearSolver>(solve::System::velocity, settings_.solver, solve::Role::newton)),
      newton_(std::make_unique<solve::NewtonSolver>(settings_.solver, settings_.max_iterations, settings_.max_halvings)) {
  if (!(settings_.tolerance > 0.0)) throw std::invalid_argument("SPARC: tolerance must be positive");
  if (settings_.max_iterations < 1) throw std::invalid_argument("SPARC: max_iterations must be at least 1");
  if (settings_.max_halvings < 0) throw std::invalid_argument("SPARC: max_halvings must be >= 0");
}

// Measured on examples/triaxial.toml at 1 045 and 2 655 points (docs/scenarios.md, "Resources").
double Sparc::step_memory(double points) const {
  constexpr scenario::StepMemoryBySolve kMemory{{285e3, 1.34}, {72e3, 1.35}, {33e3, 1.0}};
  return kMemory(points, linear_solver(scenario::point_count(points)));
}

scenario::StepReport Sparc::step(cloud::PointCloud& cloud, const scenario::Discretisation& operators,
                                 const scenario::BoundaryConditions& bc, double dt) {
  if (!(dt > 0.0)) throw std::invalid_argument("SPARC: the time step must be positive");
  if (operators.stencils.size() != cloud.size()) throw std::logic_error("SPARC: stencils do not match the cloud");
  scenario::StepReport report;
  const bool direct = solver_->direct(cloud.size());
  const Step step(material_, settings_, cloud, operators, bc, dt, direct);
  const bool set_up = !direct && reuse_.due(step.unknowns());
  Equations equations(step, settings_.tolerance * step.stress_scale(), *solver_, *centred_, report, set_up);
  Eigen::VectorXd v = step.initial_guess();
  scenario::solve_step_equations(*newton_, equations, v, "SPARC", report);
  // L and T^{n+1} of every point, each rank's own sent to all.
  const Iterate& it = equations.at(v);
  std::vector<Tensor> gradient = it.velocity_gradient, stress = it.stress;
  scenario::gather_points(gradient, step.owned().own);
  scenario::gather_points(stress, step.owned().own);

  // x is moved by the framework; the law's state variables, v, T, e and rho here, with div v^{n+1} = tr L^{n+1}
  // (Sect. 6.1). The stress points' state first: it may still refuse the step.
  std::optional<cloud::StressPointFields> edges;
  if (step.balance()) edges = step.balance()->advanced(it.edges);
  step.material_states().advance(cloud, gradient, dt, settings_.jaumann);
  auto& stretching_field = cloud.add_tensor_field("stretching");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double div_v = gradient[i].trace();
    cloud.velocity[i] = v.segment<3>(3 * static_cast<Eigen::Index>(i));
    cloud.stress[i] = 0.5 * (stress[i] + stress[i].transpose());
    cloud.void_ratio[i] = next_void_ratio(cloud.void_ratio[i], div_v, dt);
    cloud.density[i] -= dt * cloud.density[i] * div_v;
    stretching_field[i] = stretching(gradient[i]);
  }
  if (edges) step.balance()->accept(cloud, std::move(*edges));
  if (!direct) reuse_.accepted(step.unknowns(), set_up, report.linear_iterations, report.iterations);
  return report;
}

}  // namespace mfsoil::sparc
