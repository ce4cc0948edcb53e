#include "fpm/fpm.hpp"

#include <Eigen/SVD>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "scenario/centring.hpp"
#include "scenario/kinematics.hpp"
#include "scenario/material_fields.hpp"
#include "scenario/point_conditions.hpp"
#include "scenario/resources.hpp"
#include "scenario/nonlinear_step.hpp"
#include "scenario/staggered_balance.hpp"
#include "scenario/step_jacobian.hpp"
#include "solve/row_fill.hpp"

namespace mfsoil::fpm {
namespace {

using scenario::PointConditions;
using Balance = PointConditions::Balance;
using Matrix99 = Eigen::Matrix<double, 9, 9>;
using Block = Eigen::Matrix4d;  // d(rows of point i: 3 vector components, 1 pressure)/d(v_k, eps_k)

constexpr const char* kVelocityGradient = "velocity_gradient";

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// e^{n+1} of (5.11) under the stretching d: the implicit form of e' = (1 + e) tr D.
double void_ratio_after(double e, double trace, double dt) {
  const double tr = dt * trace;
  return (tr + e) / (1.0 - tr);
}
double next_void_ratio(double e, const Tensor& d, double dt) { return void_ratio_after(e, d.trace(), dt); }

// The linearisation of the law at one point: the moduli of (5.13), (5.15), and for boundary points the
// stress rate's derivative at the reference stretching.
struct Linearisation {
  double mu = 0.0, c = 0.0;
  Tensor reference = Tensor::Zero();  // D^n, or the start-up stretching
  Jacobian6 tangent = Jacobian6::Zero();  // dH/dD at (T^n, reference, e^n)
  Matrix99 rate = Matrix99::Zero();         // d(W T - T W + H)/dL from it: boundary points only
};

// The stiffness of the tangent dH/dD seen by the isotropic model (5.3): mu_t = |dH/dD restricted to
// deviatoric stretchings| / 2 and C_t = |dH/dD : I / sqrt 3| (in the orthonormal Mandel basis of symmetric
// tensors, spectral norms), i.e. the largest shear and the compression stiffness of the law at the state.
std::pair<double, double> tangent_moduli(const Jacobian6& dh_dd) {
  const double r2 = std::sqrt(2.0);
  Eigen::Matrix<double, 6, 1> s;
  s << 1, 1, 1, r2, r2, r2;  // component vector -> Mandel coordinates
  const Jacobian6 mandel = s.asDiagonal() * dh_dd * s.cwiseInverse().asDiagonal();
  Eigen::Matrix<double, 6, 1> hydrostatic;
  hydrostatic << 1, 1, 1, 0, 0, 0;
  hydrostatic /= std::sqrt(3.0);
  const Jacobian6 deviatoric = Jacobian6::Identity() - hydrostatic * hydrostatic.transpose();
  const double mu_t = 0.5 * Eigen::JacobiSVD<Jacobian6>(mandel * deviatoric).singularValues()[0];
  return {mu_t, (mandel * hydrostatic).norm()};
}

class Step {
 public:
  // whole: every rank computes every row (A assembled for a direct solve, checked and factored whole,
  // and the defect corrections' residuals); otherwise the rows it owns (owned()).
  Step(const Material& material, const FpmSettings& settings, const cloud::PointCloud& cloud,
       const scenario::Discretisation& ops, const scenario::BoundaryConditions& bc, double dt, bool whole)
      : material_(material), settings_(settings), cloud_(cloud), ops_(ops), bc_(bc), dt_(dt), n_(cloud.size()),
        states_(material, cloud) {
    conditions_.reserve(n_);
    for (std::size_t i = 0; i < n_; ++i) conditions_.push_back(scenario::point_conditions(cloud, i, bc));
    centring_ = scenario::Centring(cloud, conditions_);
    owned_ = scenario::owned_points(ops, 4, centring_.size(), whole);
    all_ = scenario::owned_points(ops, 4, centring_.size(), true);
    if (settings.staggered) {
      // Every edge on every rank (the defect corrections take the whole residual), so every point's
      // gradient too.
      balance_.emplace(material, cloud, ops, conditions_, states_, all_, dt, settings.jaumann,
                       scenario::VoidRatioRule{void_ratio_after, true});
      owned_.states = all_.states;
    }
    const auto field = cloud.tensor_fields.find(kVelocityGradient);
    if (field != cloud.tensor_fields.end()) previous_gradient_ = &field->second;
    // Start-up: a checking deformation from the prescribed plate kinematics, D = diag(v_p / H, 0, 0)
    // with H the current height (oedometric; the sign says loading or unloading). Without a plate
    // velocity: isotropic compression at a strain of 1e-6 per step.
    double height = 0.0;
    for (std::size_t i = 0; i < n_; ++i) height = std::max(height, cloud.position[i][0]);
    startup_ = Tensor::Zero();
    if (bc.plate_velocity != 0.0 && height > 0.0) startup_(0, 0) = bc.plate_velocity / height;
    else startup_ = -Tensor::Identity() * (1e-6 / (3.0 * dt));
    // Prescribed components are rows d . v = value, scaled like the equations' diagonal
    // (rho h / dt + dt C_iso / h) so that pivoting treats both alike.
    linearisation_.resize(n_);
    double diagonal = 0.0;
    for (std::size_t i = 0; i < n_; ++i) {
      linearisation_[i] = linearise(i);
      if (conditions_[i].balance != Balance::momentum)
        linearisation_[i].rate =
            scenario::stress_rate_by_velocity_gradient(linearisation_[i].tangent, cloud.stress[i], settings.jaumann);
      diagonal += cloud.density[i] * cloud.smoothing_length[i] / dt + dt * isotropic_modulus(i) / cloud.smoothing_length[i];
    }
    kinematic_scale_ = n_ > 0 ? diagonal / static_cast<double>(n_) : 1.0;
  }

  const std::vector<Linearisation>& linearisation() const { return linearisation_; }
  const scenario::Centring& centring() const { return centring_; }
  // The scale of the prescribed rows (and of the centring's border).
  double kinematic_scale() const { return kinematic_scale_; }
  // The unknowns: v and eps of every point (4 per point), then the centring reactions (scenario::Centring,
  // as SPARC's).
  Eigen::Index unknowns() const { return 4 * static_cast<Eigen::Index>(n_) + centring_.size(); }
  const std::vector<PointConditions>& conditions() const { return conditions_; }
  int border() const { return centring_.size(); }
  const scenario::MaterialStates& material_states() const { return states_; }
  // The rows this rank computes in the Newton steps and in A's assembly, and every row (the defect
  // corrections, which take norms of the whole residual).
  const scenario::OwnedPoints& owned() const { return owned_; }
  const scenario::OwnedPoints& all() const { return all_; }
  const std::optional<scenario::StaggeredBalance>& balance() const { return balance_; }

  // Q of the unknowns u = Q^T x, 1 for eps (scenario::condition_rotation).
  solve::SparseMatrix rotation() const { return scenario::condition_rotation(conditions_, 4); }

  // The sparse system A x = b in the unknowns (v_i, eps_i), four per point, at the rows of owned() (the
  // others empty); rows: per point its three velocity conditions (in the point_conditions directions)
  // and its pressure condition. in_directions: A Q, the columns in the unknowns u = Q^T x of the
  // iterative solves (rotation()), each block turned as it is assembled, and without the centring's
  // border (its blocks: Centring::border_blocks): the preconditioner's matrix, built without a product
  // or a block copy of a matrix of the step's size, row by row (solve::RowFill).
  void assemble(solve::SparseMatrix& a, Eigen::VectorXd& b, bool in_directions = false) const {
    const Eigen::Index size = unknowns();
    b = Eigen::VectorXd::Zero(size);
    if (in_directions) {
      solve::RowFill fill(4 * static_cast<Eigen::Index>(n_), 4 * static_cast<Eigen::Index>(n_));
      assemble_rows(b, true, [&](int r, int c, double v) { fill.add(r, c, v); });
      a = fill.finish();
      return;
    }
    std::vector<Eigen::Triplet<double, int>> entries;
    assemble_rows(b, false, [&](int r, int c, double v) { entries.emplace_back(r, c, v); });
    centring_.add_to_matrix(conditions_, kinematic_scale_, 4, entries);
    a.resize(size, size);
    a.setFromTriplets(entries.begin(), entries.end());
  }

 private:
  // The point rows of assemble, in row order, as put(row, column, value); b's entries.
  template <class Put>
  void assemble_rows(Eigen::VectorXd& b, bool in_directions, Put&& put) const {
    scenario::BlockRow<Block> row(n_);
    for (const std::size_t i : owned_.equations) {
      row.clear();
      auto at = [&](std::size_t k) -> Block& { return row.at(k); };
      const PointConditions& pc = conditions_[i];
      Vector3 rhs = Vector3::Zero();  // of the vector equation at i
      double rhs_pressure = 0.0;
      if (pc.kinematic < 3) {
        if (pc.balance == Balance::momentum) rhs = momentum(i, at);
        else rhs = traction(i, at);
      }
      if (neumann(i)) neumann_row(i, at);
      else rhs_pressure = pressure_row(i, at);
      const auto row0 = static_cast<int>(4 * i);
      // Row r's entries r . (dv_k, deps_k), in the unknowns of the solve.
      const auto emit = [&](int r, Eigen::RowVector4d e, std::size_t k) {
        if (in_directions) e.head<3>() = e.head<3>() * scenario::rotation_block(conditions_[k]);
        for (int c = 0; c < 4; ++c)
          if (e[c] != 0.0) put(r, static_cast<int>(4 * k) + c, e[c]);
      };
      for (int m = 0; m < 3; ++m) {
        const Vector3& d = pc.direction[static_cast<std::size_t>(m)];
        if (m < pc.kinematic) {
          Eigen::RowVector3d k = d.transpose();
          if (in_directions) k = k * scenario::rotation_block(pc);
          for (int c = 0; c < 3; ++c)
            if (k[c] != 0.0) put(row0 + m, row0 + c, kinematic_scale_ * k[c]);
          b[row0 + m] = kinematic_scale_ * pc.velocity[static_cast<std::size_t>(m)];
          continue;
        }
        for (std::size_t t = 0; t < row.columns().size(); ++t)
          emit(row0 + m, d.transpose() * row.block(t).topRows<3>(), row.columns()[t]);
        b[row0 + m] = d.dot(rhs);
      }
      for (std::size_t t = 0; t < row.columns().size(); ++t) emit(row0 + 3, row.block(t).row(3), row.columns()[t]);
      b[row0 + 3] = rhs_pressure;
    }
  }

 public:

  // The state at the end of the step under the velocity part of x, by (5.11), into out; and the residual
  // of the step's equations with that stress (the same rows as the system, 4 per point, 0 in the pressure
  // rows): interior h (rho (v - v^n)/dt - div T^{n+1} - rho g), plates and walls (T^{n+1} n) . d,
  // membrane ((T^{n+1} + p I) n - t_m + dt (T^n + p I) n') . d (scenario/step_jacobian.hpp), kinematic rows as
  // in the system.
  // Throws StepFailure at the first point whose state is not acceptable.
  struct State {
    std::vector<Tensor> gradient, stress;
    std::vector<double> void_ratio;
    scenario::EdgeIterate edges;  // with settings.staggered
  };
  // At the rows of `rows` (owned() or all()), the state at its points' states; the largest residual of
  // those rows.
  double residual(const Eigen::VectorXd& x, const scenario::OwnedPoints& rows, State& out, Eigen::VectorXd& r,
                  wmls::PointIndex* where) const {
    out.gradient.resize(n_);
    out.stress.resize(n_);
    out.void_ratio.resize(n_);
    for (const std::size_t i : rows.states) {
      const Tensor l = scenario::velocity_gradient(ops_.stencils[i], [&](std::size_t k) -> Vector3 {
        return x.segment<3>(4 * static_cast<Eigen::Index>(k));
      });
      const Tensor d = stretching(l);
      const double e = next_void_ratio(cloud_.void_ratio[i], d, dt_);
      if (!(dt_ * d.trace() < 1.0) || !(e > 0.0)) {
        throw scenario::StepFailure(static_cast<wmls::PointIndex>(i),
                                    fmt::format("FPM: the void ratio would fall to {:.3g} at point {} (step too long?)", e, i));
      }
      const Tensor& t = cloud_.stress[i];
      const Tensor rate =
          material_stress_rate(material_, t, l, states_.law_void_ratio(i, e), states_.at(i, dt_), settings_.jaumann);
      const Tensor next = t + dt_ * rate;  // (5.11)
      out.stress[i] = 0.5 * (next + next.transpose());
      if (!out.stress[i].allFinite() || !l.allFinite()) {
        throw scenario::StepFailure(static_cast<wmls::PointIndex>(i),
                                    fmt::format("FPM: non-finite stress or velocity gradient at point {}", i));
      }
      out.gradient[i] = l;
      out.void_ratio[i] = e;
    }
    if (balance_) balance_->evaluate(x, 4, out.gradient, false, out.edges);
    scenario::step_residual(cloud_, ops_, conditions_, out.stress, out.gradient, bc_.gravity, kinematic_scale_, dt_, 4, rows, x,
                            r, out.edges.divergence);
    centring_.add_to_residual(x, conditions_, kinematic_scale_, 4, r);
    return scenario::largest_equation_residual(conditions_, 4, centring_.size(), r, where);
  }

  // dT_j/dL_j of (5.11) at a state: dt d(W T^n - T^n W + H(T^n, D, e^{n+1}))/dL with the law's tangent
  // at the state's D and e^{n+1}. Left out: the change of e^{n+1} with tr D, a term of order dt in H, so
  // that Newton with it is an inexact Newton (it converges linearly at a fast rate, within the line search).
  // At the points of owned().states.
  std::vector<scenario::StressByGradient> stress_by_gradient(const State& s) const {
    std::vector<scenario::StressByGradient> m(n_);
    for (const std::size_t i : owned_.states) {
      const Jacobian6 dh_dd =
          material_.stress_rate_tangent(cloud_.stress[i], stretching(s.gradient[i]),
                                        states_.law_void_ratio(i, s.void_ratio[i]), states_.at(i, dt_));
      m[i] = dt_ * scenario::stress_rate_by_velocity_gradient(dh_dd, cloud_.stress[i], settings_.jaumann);
    }
    return m;
  }

  // The stress points' dT/dL at a state's velocities x (its edges' tangents), as stress_by_gradient the
  // points'; empty without the staggered balance.
  scenario::EdgeIterate edge_tangents(const Eigen::VectorXd& x, const State& s) const {
    scenario::EdgeIterate edges;
    if (balance_) balance_->evaluate(x, 4, s.gradient, true, edges);
    return edges;
  }

  // y = J x at the rows of owned(), J from stress_by_gradient and edge_tangents (scenario/step_jacobian.hpp,
  // SPARC's).
  void apply_jacobian(std::span<const scenario::StressByGradient> m, const scenario::EdgeIterate& edges,
                      const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
    scenario::StaggeredChange staggered;
    if (balance_)
      staggered = [&](const Eigen::VectorXd& dx, std::span<const Tensor> dl) { return balance_->divergence_change(edges, dx, 4, dl); };
    scenario::apply_step_jacobian(cloud_, ops_, conditions_, m, kinematic_scale_, dt_, 4, owned_, x, y, staggered);
    centring_.add_to_residual(x, conditions_, kinematic_scale_, 4, y);
  }

  // The stress scale of the convergence test (scenario::stress_scale), the same as SPARC's.
  double stress_scale() const { return scenario::stress_scale(cloud_, bc_); }

  // The iterative solvers' start, eps = 0 (scenario::step_start).
  Eigen::VectorXd initial_guess() const { return scenario::step_start(cloud_, conditions_, centring_, bc_, material_, dt_, 4, unknowns()); }

 private:
  // Plates and walls carry the homogeneous Neumann condition of Sect. 5.2 for eps; the membrane and the
  // interior the pressure equation (5.10).
  bool neumann(std::size_t i) const {
    namespace s = cloud::surface;
    return (cloud_.surfaces[i] & (s::plates | s::walls)) != 0;
  }

  // C_iso = -tr H(T^n, -I, e^n) / 3, at least 1 kPa: the scale of the moduli floor and of the rows.
  double isotropic_modulus(std::size_t i) const {
    const double e = states_.law_void_ratio(i, cloud_.void_ratio[i]);
    const Tensor h = material_.stress_rate(cloud_.stress[i], -Tensor::Identity(), e, states_.at(i, dt_));
    return std::max(1.0, -h.trace() / 3.0);
  }

  // T^n + dt (W T^n - T^n W + H(T^n, D_check, e^{n+1}(D_check))): the fictitious stress of (5.13)-(5.15).
  Tensor checked_stress(std::size_t i, const Tensor& d_check, const Tensor& w) const {
    const Tensor& t = cloud_.stress[i];
    const double e = next_void_ratio(cloud_.void_ratio[i], d_check, dt_);
    return t + dt_ * material_stress_rate(material_, t, d_check + w, states_.law_void_ratio(i, e), states_.at(i, dt_),
                                          settings_.jaumann);
  }

  // mu by (5.13), C by (5.15) read consistently with (5.3)-(5.4) (docs/fpm.md), from the checking
  // deformations built on D^n; the start-up stretching where D^n (or its deviator) vanishes.
  Linearisation linearise(std::size_t i) const {
    Linearisation lin;
    Tensor l = Tensor::Zero();
    if (previous_gradient_) l = (*previous_gradient_)[i];
    Tensor d = stretching(l);
    const Tensor w = spin(l);
    const double scale = startup_.norm();
    if (!(d.norm() > 1e-8 * scale)) d = startup_;  // first step: D^n = 0, the checks would be 0/0
    lin.reference = d;
    const Tensor& t = cloud_.stress[i];
    // Shear: the pure shear part of D^n; an isotropic D^n has none, take the start-up's.
    Tensor d_mu = deviator(d);
    if (!(d_mu.norm() > 1e-6 * d.norm())) d_mu = deviator(startup_) * (d.norm() / scale);
    lin.mu = von_mises(checked_stress(i, d_mu, w) - t) / (dt_ * 2.0 * von_mises(d_mu));  // (5.13)
    // Compression: alpha = -|D^n|, a compression of the size of D^n (the paper leaves alpha to the test;
    // its example alpha = tr D^n vanishes where a dense sample turns from contraction to dilatancy and at
    // critical state, and (5.15) then divides the dilatancy of the shear part by almost zero).
    const double alpha = -d.norm();
    const Tensor d_c = deviator(d) + (alpha / 3.0) * Tensor::Identity();
    // (5.15) divides (1/3) tr by alpha dt, which is C/3 in the sense of (5.3)-(5.4)
    // (tr T' = C div v); the full trace keeps (5.3) exact for the checking deformation.
    lin.c = std::max(0.0, (checked_stress(i, d_c, w) - t).trace() / (alpha * dt_));
    lin.tangent = material_.stress_rate_tangent(t, d, states_.law_void_ratio(i, cloud_.void_ratio[i]), states_.at(i, dt_));
    if (settings_.tangent_bound) {
      // The secant moduli of (5.13)/(5.15) underestimate the law's stiffness against shear across the
      // loading direction by up to 4x; the explicit div T^n of (5.7) then amplifies any imbalance of the
      // stress by 1 - (stiffness / modulus) per step, which grows when that ratio exceeds 2 (docs/fpm.md).
      const auto [mu_t, c_t] = tangent_moduli(lin.tangent);
      lin.mu = std::max(lin.mu, mu_t);
      lin.c = std::max(lin.c, c_t);
    }
    const double floor = settings_.moduli_floor * isotropic_modulus(i);
    lin.mu = std::max(lin.mu, floor);
    lin.c = std::max(lin.c, floor);
    if (!std::isfinite(lin.mu) || !std::isfinite(lin.c)) {
      throw scenario::StepFailure(static_cast<wmls::PointIndex>(i),
                                  fmt::format("FPM: non-finite moduli (mu {}, C {}) at point {}", lin.mu, lin.c, i));
    }
    return lin;
  }

  // (5.7) at an interior point, multiplied by h_i (rows in kPa): the blocks of v and eps, and the
  // right-hand side h (rho v^n / dt + div T^n + rho g).
  template <class At>
  Vector3 momentum(std::size_t i, At& at) const {
    const wmls::Stencil& si = ops_.stencils[i];
    const double hi = cloud_.smoothing_length[i], rho = cloud_.density[i];
    Block& bi = at(i);
    bi.topLeftCorner<3, 3>() += (hi * rho / dt_) * Tensor::Identity();
    Vector3 div_t = Vector3::Zero();
    for (int jj = 0; jj < si.size(); ++jj) {
      const auto j = static_cast<std::size_t>(si.neighbours[static_cast<std::size_t>(jj)]);
      const Vector3 sij = scenario::gradient_weights(si, jj);
      div_t += cloud_.stress[j] * sij;
      const wmls::Stencil& sj = ops_.stencils[j];
      Block& bj = at(j);
      bj.block<3, 1>(0, 3) += hi * sij;  // grad eps
      // -div(2 eta D*): D*_j(a, c) = (L_ac + L_ca)/2 - d_ac tr L / 3, L_j(a, c) = sum_k s_jk(c) v_k(a).
      const double two_eta = 2.0 * dt_ * linearisation_[j].mu;
      for (int kk = 0; kk < sj.size(); ++kk) {
        const Vector3 sjk = scenario::gradient_weights(sj, kk);
        Block& bk = at(static_cast<std::size_t>(sj.neighbours[static_cast<std::size_t>(kk)]));
        bk.topLeftCorner<3, 3>() -= (hi * two_eta) * (0.5 * sij.dot(sjk) * Tensor::Identity() +
                                                      0.5 * sjk * sij.transpose() - (1.0 / 3.0) * sij * sjk.transpose());
      }
    }
    return hi * (rho / dt_ * cloud_.velocity[i] + div_t + rho * bc_.gravity);
  }

  // The traction at a plate, wall or membrane point with the linearised stress
  // T_lin = T^n + dt M : L, M = d(W T - T W + H)/dL at the reference stretching: exact for a stretching
  // proportional to it, since barodesy is homogeneous of degree one in D (H(D) = dH/dD(D) : D).
  // Rows (T_lin + p I) n - t_m + dt (T^n + p I) n'(L), p = sigma_c (+ the rubber membrane's p_m) and t_m
  // its tangential traction on the membrane, 0 on plates and walls (where only the shear components are
  // used: d is tangential).
  template <class At>
  Vector3 traction(std::size_t i, At& at) const {
    const PointConditions& pc = conditions_[i];
    const Vector3& n = pc.normal;
    const Tensor& t = cloud_.stress[i];
    const Tensor shifted = t + pc.pressure * Tensor::Identity();
    const Matrix99& m = linearisation_[i].rate;
    const wmls::Stencil& si = ops_.stencils[i];
    for (int kk = 0; kk < si.size(); ++kk) {
      const Vector3 sk = scenario::gradient_weights(si, kk);
      Block& bk = at(static_cast<std::size_t>(si.neighbours[static_cast<std::size_t>(kk)]));
      // d(T_lin n)(a)/dv_k(b) = dt sum_{c,q} n_c M(3a + c, 3b + q) s_k(q)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          double sum = 0.0;
          for (int c = 0; c < 3; ++c)
            for (int q = 0; q < 3; ++q) sum += n[c] * m(3 * a + c, 3 * b + q) * sk[q];
          bk(a, b) += dt_ * sum;
        }
      if (pc.balance == Balance::membrane) {
        // d n'_m / d v_k(b) = n_b (-s_k + (s_k . n) n)_m
        const Vector3 dn = -sk + sk.dot(n) * n;
        bk.topLeftCorner<3, 3>() += dt_ * (shifted * dn) * n.transpose();
      }
    }
    return -(shifted * n - pc.traction);
  }

  // d eps / dn = 0 (Sect. 5.2.1, 5.2.2), times h_i.
  template <class At>
  void neumann_row(std::size_t i, At& at) const {
    const wmls::Stencil& si = ops_.stencils[i];
    const Vector3& n = cloud_.normal[i];
    for (int jj = 0; jj < si.size(); ++jj)
      at(static_cast<std::size_t>(si.neighbours[static_cast<std::size_t>(jj)]))(3, 3) +=
          cloud_.smoothing_length[i] * n.dot(scenario::gradient_weights(si, jj));
  }

  // (5.10) times C_i dt / 3 (in kPa): (C_i dt/3) div v + (C_i dt/3) div((dt_virt/rho) grad eps) - eps = 0,
  // with dt_virt_j / rho_j = 3 beta h_j^2 / (C_j dt). Right-hand side 0.
  template <class At>
  double pressure_row(std::size_t i, At& at) const {
    const wmls::Stencil& si = ops_.stencils[i];
    const double ci = linearisation_[i].c;
    const double factor = ci * dt_ / 3.0;
    at(i)(3, 3) -= 1.0;
    for (int jj = 0; jj < si.size(); ++jj) {
      const auto j = static_cast<std::size_t>(si.neighbours[static_cast<std::size_t>(jj)]);
      const Vector3 sij = scenario::gradient_weights(si, jj);
      Block& bj = at(j);
      bj.block<1, 3>(3, 0) += factor * sij.transpose();  // div v
      if (settings_.dt_virt_factor == 0.0) continue;
      const double hj = cloud_.smoothing_length[j];
      const double w = settings_.dt_virt_factor * (ci / linearisation_[j].c) * hj * hj;
      const wmls::Stencil& sj = ops_.stencils[j];
      for (int kk = 0; kk < sj.size(); ++kk)
        at(static_cast<std::size_t>(sj.neighbours[static_cast<std::size_t>(kk)]))(3, 3) +=
            w * sij.dot(scenario::gradient_weights(sj, kk));
    }
    return 0.0;
  }

  const Material& material_;
  const FpmSettings& settings_;
  const cloud::PointCloud& cloud_;
  const scenario::Discretisation& ops_;
  const scenario::BoundaryConditions& bc_;
  double dt_;
  std::size_t n_;
  scenario::MaterialStates states_;  // the law's state variables of every point at the step's start
  std::vector<PointConditions> conditions_;
  scenario::Centring centring_;
  scenario::OwnedPoints owned_, all_;
  std::optional<scenario::StaggeredBalance> balance_;
  std::vector<Linearisation> linearisation_;
  const std::vector<Tensor>* previous_gradient_ = nullptr;
  Tensor startup_;
  double kinematic_scale_ = 1.0;
};

// The corrections after the first solve (docs/fpm.md): iterates x of the step's equations R(x) = 0
// with the law's stress of (5.11), each needing solves with the step's linear operator A. First the
// defect correction A dx = -R(x), Anderson-mixed; where that stalls (A, with isotropic moduli, misses
// the law's anisotropic tangent, e.g. past the peak and beside rough plates), Newton's method from the
// best iterate (Equations), with A as the preconditioner of its Krylov solves.
class Corrections {
 public:
  using Solve = std::function<void(const Eigen::VectorXd& rhs, Eigen::VectorXd& out)>;  // out = A^{-1} rhs

  Corrections(const Step& step, Solve solve, double target, Eigen::VectorXd x)
      : step_(step), solve_(std::move(solve)), target_(target), x_(std::move(x)) {
    const auto start = std::chrono::steady_clock::now();
    worst_ = step_.residual(x_, step_.all(), state_, r_, &worst_point_);
    residual_seconds_ += seconds_since(start);
  }

  bool converged() const { return worst_ <= target_; }
  const Eigen::VectorXd& x() const { return x_; }
  const Step::State& state() const { return state_; }
  double worst() const { return worst_; }
  wmls::PointIndex worst_point() const { return worst_point_; }
  // Wall time of the residual evaluations (the line searches' included), part of the step's solves.
  double residual_seconds() const { return residual_seconds_; }
  // Why the last phase stopped short of the target, for the step's error.
  const std::string& failure() const { return failure_; }

  // At most `max` defect corrections, Anderson-mixed over the last 6 (a small least-squares problem per
  // correction, which turns the linear convergence of the plain correction into that of a Krylov
  // method); where the mixed step does not reduce |R|, the plain correction is halved until it does (at
  // most 10 times). If no halving does, the full correction is taken once; a second time in a row stops.
  void defect_corrections(int max) {
    constexpr int kDepth = 6;
    std::vector<Eigen::VectorXd> xs, fs;  // history of iterates and their corrections
    bool nonmonotone = false;  // the last correction was taken without reducing |R|
    std::vector<double> norms{r_.norm()};
    for (int k = 0; k < max && !converged(); ++k) {
      // Stalled: |R| not halved over the last kDepth corrections (A far from the Jacobian, as for the
      // staggered balance's odd-even stiffness, which A's viscous rows do not have): Newton takes over.
      if (norms.size() > kDepth && norms.back() > 0.5 * norms[norms.size() - 1 - kDepth]) {
        failure_ = fmt::format("FPM: the corrections stalled after {} solves (largest residual {:.3g} kPa at point {})", k,
                               worst_, worst_point_);
        return;
      }
      Eigen::VectorXd f;
      solve_(-r_, f);
      const double norm0 = r_.norm();
      bool accepted = false;
      if (!xs.empty()) {
        const auto m = static_cast<Eigen::Index>(xs.size());
        Eigen::MatrixXd df(x_.size(), m), dxx(x_.size(), m);
        for (Eigen::Index j = 0; j < m; ++j) {
          df.col(j) = f - fs[static_cast<std::size_t>(j)];
          dxx.col(j) = x_ - xs[static_cast<std::size_t>(j)];
        }
        const Eigen::VectorXd gamma = df.colPivHouseholderQr().solve(f);
        accepted = gamma.allFinite() && try_candidate(x_ + f - (dxx + df) * gamma, norm0);
      }
      const Eigen::VectorXd x_old = x_;
      if (!accepted) {
        xs.clear();
        fs.clear();
        double alpha = 1.0;
        for (int halving = 0; !try_candidate(x_ + alpha * f, norm0); ++halving) {
          if (halving == 10) {
            if (nonmonotone || !try_candidate(x_ + f, std::numeric_limits<double>::infinity())) {
              failure_ = fmt::format("FPM: correction {} does not reduce the residual (largest {:.3g} kPa at point {})",
                                     k + 1, worst_, worst_point_);
              return;
            }
            nonmonotone = true;
            break;
          }
          alpha *= 0.5;
        }
        if (r_.norm() < norm0) nonmonotone = false;
      }
      xs.push_back(x_old);
      fs.push_back(f);
      norms.push_back(r_.norm());
      if (static_cast<int>(xs.size()) > kDepth) {
        xs.erase(xs.begin());
        fs.erase(fs.begin());
      }
    }
    if (!converged()) failure_ = fmt::format("FPM: the corrections did not converge in {} solves", max);
  }

 private:
  // Takes the candidate if its residual norm is below `bound` (and its state acceptable).
  bool try_candidate(const Eigen::VectorXd& candidate, double bound) {
    wmls::PointIndex point = -1;
    double worst = 0.0;
    const auto start = std::chrono::steady_clock::now();
    try {
      worst = step_.residual(candidate, step_.all(), trial_state_, trial_r_, &point);
    } catch (const scenario::StepFailure&) {
      residual_seconds_ += seconds_since(start);
      return false;
    }
    residual_seconds_ += seconds_since(start);
    if (!(trial_r_.norm() < bound)) return false;
    x_ = candidate;
    std::swap(state_, trial_state_);
    std::swap(r_, trial_r_);
    worst_ = worst;
    worst_point_ = point;
    return true;
  }

  const Step& step_;
  Solve solve_;
  double target_;
  Eigen::VectorXd x_, r_, trial_r_;
  double residual_seconds_ = 0.0;
  Step::State state_, trial_state_;
  double worst_ = 0.0;
  wmls::PointIndex worst_point_ = -1;
  std::string failure_;
};

// FPM's step equations R(x) = 0 as the shared nonlinear solve sees them (scenario::StepEquations), for
// Newton's method after the defect corrections: the unknowns x (v, eps per point, then the centring's
// reactions), R from the law's stress of (5.11) (Step::residual), J from the law's tangent
// (Step::apply_jacobian, the action SPARC's Newton uses), its solves by GMRES to a relative residual of
// krylov's tolerance (1e-3: an inexact Newton step, the line search and the next step absorb the rest),
// right-preconditioned by A's solve (its LU, or its preconditioner).
class Equations final : public scenario::StepEquations {
 public:
  Equations(const Step& step, Corrections::Solve precondition, double target, solve::LinearSolver& krylov,
            scenario::StepReport& report)
      : StepEquations(step.conditions(), 4, step.border(), target),
        step_(step), precondition_(std::move(precondition)), krylov_(krylov), report_(report) {}

  void residual_rows(const Eigen::VectorXd& x, Eigen::VectorXd& r) override {
    const auto start = std::chrono::steady_clock::now();
    try {
      iterates_.try_trial(x, [&](const Eigen::VectorXd& y, Step::State& state) {
        step_.residual(y, step_.owned(), state, r, nullptr);
      });
    } catch (...) {
      report_.seconds["residual"] += seconds_since(start);
      throw;
    }
    report_.seconds["residual"] += seconds_since(start);
  }
  void linearise(const Eigen::VectorXd& x) override {
    m_ = step_.stress_by_gradient(at(x));
    edges_ = step_.edge_tangents(x, at(x));
  }
  void apply_jacobian(const Eigen::VectorXd& u, Eigen::VectorXd& y) override { step_.apply_jacobian(m_, edges_, u, y); }
  solve::SolveReport solve_linearised(const Eigen::VectorXd& b, Eigen::VectorXd& y) override {
    const solve::LinearOperator jacobian = [&](const Eigen::VectorXd& w, Eigen::VectorXd& out) {
      step_.apply_jacobian(m_, edges_, w, out);
    };
    const solve::LinearOperator precondition = [&](const Eigen::VectorXd& w, Eigen::VectorXd& z) { precondition_(w, z); };
    krylov_.set_operator(jacobian, precondition, b.size());
    y = Eigen::VectorXd::Zero(b.size());
    solve::SolveReport solved = krylov_.solve(b, y);
    report_.linear_iterations += solved.iterations;
    // An inexact Newton step: GMRES stopped by its iteration limit with the residual reduced still gives
    // a direction the line search can use (it decides whether R falls); a breakdown does not.
    if (!solved.ok && solved.reason == "DIVERGED_ITS" && solved.relative_residual < 1.0) solved.ok = true;
    return solved;
  }

  // The state at x: SNES's last iterate, whose residual was the last evaluated.
  const Step::State& at(const Eigen::VectorXd& x) {
    return iterates_.at(x, [&](const Eigen::VectorXd& y, Step::State& state) {
      Eigen::VectorXd r;
      step_.residual(y, step_.owned(), state, r, nullptr);
    });
  }

 private:
  const Step& step_;
  Corrections::Solve precondition_;
  solve::LinearSolver& krylov_;
  scenario::StepReport& report_;
  std::vector<scenario::StressByGradient> m_;
  scenario::EdgeIterate edges_;  // the stress points' tangents, with the staggered balance
  scenario::Iterates<Step::State> iterates_;
};

// The near-null space of A Q for the iterative solvers: the six rigid-body motions in the unknowns of
// the condition directions (scenario::rigid_body_modes), and a uniform correction pressure.
Eigen::MatrixXd near_null_space(const cloud::PointCloud& cloud, const scenario::BoundaryConditions& bc) {
  std::vector<PointConditions> conditions;
  conditions.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) conditions.push_back(scenario::point_conditions(cloud, i, bc));
  const Eigen::MatrixXd rigid = scenario::rigid_body_modes(cloud, conditions, 4);
  Eigen::MatrixXd modes = Eigen::MatrixXd::Zero(rigid.rows(), 7);
  modes.leftCols<6>() = rigid;
  for (Eigen::Index i = 3; i < modes.rows(); i += 4) modes(i, 6) = 1.0;
  return modes;
}

}  // namespace

FpmSystem step_system(const Material& material, const FpmSettings& settings, const cloud::PointCloud& cloud,
                      const scenario::Discretisation& operators, const scenario::BoundaryConditions& bc, double dt) {
  const Step step(material, settings, cloud, operators, bc, dt, true);
  FpmSystem system;
  solve::SparseMatrix bordered;
  Eigen::VectorXd rhs;
  step.assemble(bordered, rhs);
  const auto points = 4 * static_cast<Eigen::Index>(cloud.size());
  system.matrix = bordered.topLeftCorner(points, points);
  system.rhs = rhs.head(points);
  system.rotation = step.rotation();
  return system;
}

Fpm::Fpm(const Material& material, FpmSettings settings)
    : material_(material), settings_(std::move(settings)),
      solver_(std::make_unique<solve::LinearSolver>(solve::System::velocity_pressure, settings_.solver)),
      newton_(std::make_unique<solve::LinearSolver>(solve::System::velocity_pressure, settings_.solver,
                                                    solve::Role::newton)),
      snes_(std::make_unique<solve::NewtonSolver>(settings_.solver, std::max(settings_.max_newton_iterations, 1), 10)) {
  if (!(settings_.dt_virt_factor >= 0.0)) throw std::invalid_argument("FPM: dt_virt_factor must be >= 0");
  if (!(settings_.moduli_floor > 0.0 && settings_.moduli_floor < 1.0))
    throw std::invalid_argument("FPM: moduli_floor must lie in (0, 1)");
  const std::string& preset = settings_.solver.preset;
  if (preset != "auto" && preset != "direct" && (settings_.max_corrections == 0 || settings_.max_newton_iterations == 0)) {
    throw std::invalid_argument(fmt::format("FPM: the solver preset '{}' works through the Newton-Krylov corrections: "
                                            "max_corrections and max_newton_iterations must be > 0", preset));
  }
  if (settings_.staggered && settings_.max_corrections > 0 && settings_.max_newton_iterations == 0) {
    throw std::invalid_argument("FPM: fpm.max_newton_iterations = 0 with the staggered balance, whose step is Newton's "
                                "(the defect corrections do not converge with it): give it > 0, or fpm.balance = "
                                "\"collocated\"");
  }
}

// Measured on examples/triaxial.toml at 1 045 and 2 655 points; GAMG's (its preconditioner kept by the
// second step) at 1 045 points and its growth to the first step of 104 244, checked at 2 655, 9 984 and
// 32 742 (docs/scenarios.md, "Resources").
double Fpm::step_memory(double points) const {
  constexpr scenario::StepMemoryBySolve kMemory{{329e3, 1.39}, {246e3, 1.40}, {85e3, 1.105}};
  return kMemory(points, linear_solver(scenario::point_count(points)));
}

scenario::StepReport Fpm::step(cloud::PointCloud& cloud, const scenario::Discretisation& operators,
                               const scenario::BoundaryConditions& bc, double dt) {
  using clock = std::chrono::steady_clock;
  if (!(dt > 0.0)) throw std::invalid_argument("FPM: the time step must be positive");
  if (operators.stencils.size() != cloud.size()) throw std::logic_error("FPM: stencils do not match the cloud");
  const std::size_t n = cloud.size();
  scenario::StepReport report;

  auto start = clock::now();
  const bool direct = solver_->direct(n);
  const Step step(material_, settings_, cloud, operators, bc, dt, direct);
  if (!direct && (settings_.max_corrections == 0 || settings_.max_newton_iterations == 0)) {
    throw scenario::StepFailure(-1, fmt::format("FPM: an iterative solve ({} points) works through the Newton-Krylov "
                                                "corrections: fpm.max_corrections and fpm.max_newton_iterations must "
                                                "be > 0, or solver.preset \"direct\"", n));
  }
  const Eigen::Index size = step.unknowns();
  // The defect corrections with A's LU factors, where they converge. A (isotropic moduli, the points'
  // divergence) lacks the staggered balance's stiffness between neighbours, and with that balance they
  // stop reducing the residual after the first solve (273 points, 100 steps: 7 solves a step, each with
  // ten halvings, before the stall ends them); Newton then starts from the first solve, with A factored
  // afresh: kept factors let a mode of the staggered rows grow that the fresh first solve removes
  // (blue-noise cloud, loose sand, 100 steps of 1e-3: the velocity 3.2e-5 of the largest off its
  // affine field at eps1 = 0.1 with kept factors, 1.5e-10 fresh; docs/fpm.md). The iterative solvers'
  // preconditioner of A is kept while it preconditions Newton's Krylov solves as well as when set up.
  const bool correcting = direct && settings_.max_corrections > 0 && !step.balance();
  bool fresh = true;  // assemble A and set up its solver
  if (correcting) fresh = settings_.refactor_after == 0 || refactor_ || solver_->size() != size;
  else if (!direct) fresh = reuse_.due(size);
  refactor_ = true;  // until this step has succeeded
  solve::SparseMatrix a;
  Eigen::VectorXd b;
  if (fresh) step.assemble(a, b, !direct);
  report.seconds["assembly"] = seconds_since(start);

  start = clock::now();
  Eigen::VectorXd x = step.initial_guess();
  // Direct: the factors of A are reused by every correction (the corrections are the same operator with
  // new right-hand sides) and, with refactor_after, by the next steps. Iterative, for clouds beyond the
  // direct solve: the preconditioner of A Q (Step::rotation: a positive diagonal in every row) serves as
  // the preconditioner of the Newton-Krylov corrections straight from v^n, with no solve of A itself (the
  // corrections reach the same fixed point whatever approximation of A they use).
  Corrections::Solve apply_inverse;
  newton_->set_tolerance(1e-3);
  newton_->set_max_iterations(direct ? 200 : 3000);
  solve::SparseMatrix q;
  // The centring's border (scenario::Centring) [A B; C 0]: the preconditioner of A alone for the
  // point rows, and the block-triangular inverse [M 0; C -S]^{-1} with S = C M^{-1} B for the border.
  const Eigen::Index nx = 4 * static_cast<Eigen::Index>(n), border = size - nx;
  scenario::BorderedPreconditioner bordered;
  if (!direct) {
    q = step.rotation();
    if (fresh) {
      solver_->set_near_null_space(near_null_space(cloud, bc));
      solver_->set_matrix(a);
      a = solve::SparseMatrix();  // the solver keeps its own copy
      const solve::SolveReport set = solver_->setup();
      report.seconds["preconditioner setup"] = set.setup_seconds;
      if (!set.ok) throw scenario::StepFailure(-1, "FPM: " + set.message);
    }
    const auto precondition = [&](const Eigen::VectorXd& rhs, Eigen::VectorXd& out) {
      Eigen::VectorXd u;
      solver_->apply_preconditioner(rhs, u);
      out.noalias() = q * u;
    };
    if (border > 0) {
      Eigen::MatrixXd reactions, constraint;
      step.centring().border_blocks(step.conditions(), step.kinematic_scale(), 4, reactions, constraint);
      bordered = scenario::BorderedPreconditioner(precondition, reactions, std::move(constraint));
      apply_inverse = [&, precondition](const Eigen::VectorXd& rhs, Eigen::VectorXd& out) {
        Eigen::VectorXd head, tail;
        precondition(rhs.head(nx), head);
        bordered.complete(head, rhs.tail(border), tail);
        out.resize(rhs.size());
        out << head, tail;
      };
    } else {
      apply_inverse = precondition;
    }
  } else {
    auto solve = [&](const Eigen::VectorXd& rhs, Eigen::VectorXd& out) {
      out = Eigen::VectorXd::Zero(rhs.size());
      return solver_->solve(rhs, out);
    };
    if (fresh) {
      solver_->set_matrix(a);
      a = solve::SparseMatrix();
      const solve::SolveReport set = solver_->setup();
      report.seconds["factorisation"] = set.setup_seconds;
      if (!set.ok) throw scenario::StepFailure(-1, "FPM: the velocity-pressure system: " + set.message);
      const solve::SolveReport solved = solve(b, x);
      if (!solved.ok) throw scenario::StepFailure(-1, "FPM: the velocity-pressure system: " + solved.message);
      report.iterations = 1;
    }
    apply_inverse = [&, solve](const Eigen::VectorXd& rhs, Eigen::VectorXd& out) {
      const solve::SolveReport corrected = solve(rhs, out);
      if (!corrected.ok) throw scenario::StepFailure(-1, "FPM: a correction solve: " + corrected.message);
      ++report.iterations;
    };
  }

  // The stress of (5.11) is the law's, not the linearised one that the solve balanced: the difference
  // is an imbalance that the explicit div T^n of the next step would carry, and in the quasi-static
  // regime the smooth plates' rigid modes (held only by rho/dt) turn it into a drift of the whole
  // sample. Corrections with the same linear operator (a defect correction: A dx = -R(v)) remove it
  // until the step's equations hold with the law's stress (docs/fpm.md); max_corrections = 0 is the
  // paper's single solve.
  const double target = settings_.tolerance * step.stress_scale();
  Corrections corrections(step, apply_inverse, target, std::move(x));
  report.seconds["linear solve"] = seconds_since(start);
  start = clock::now();
  if (correcting) corrections.defect_corrections(settings_.max_corrections);
  report.seconds["residual"] = corrections.residual_seconds();  // within "linear solve" and "corrections"
  x = corrections.x();
  report.residual = corrections.worst();
  const Step::State* state = &corrections.state();
  Equations equations(step, apply_inverse, target, *newton_, report);
  if (settings_.max_corrections > 0 && !corrections.converged()) {
    if (settings_.max_newton_iterations == 0) throw scenario::StepFailure(corrections.worst_point(), corrections.failure());
    scenario::StepReport newton;  // its iterations are Newton's; the direct solve counts solves with A
    // Newton from the better of the first solve's (or the corrections' best) iterate and the step's
    // start (SPARC's, from v^n): where they are far from the solution, Newton from there crawls. On the
    // 273-point cloud jittered by 0.35 (seed 3), when the staggered balance still ran the corrections,
    // they stalled at 2e3 kPa, and Newton from there took line-search steps of 0.003 for 30 iterations (its Jacobian's action within
    // 5e-5 of central differences, its solves converged: a kink of the law's rate on the way, not the
    // linear algebra); from the start, whose residual was 0.1 kPa, it converged and the run reached 0.1.
    if (direct) {  // iterative: x is the start itself
      Step::State start_state;
      Eigen::VectorXd at_start = step.initial_guess(), r;
      double start_worst = std::numeric_limits<double>::infinity();
      try {
        start_worst = step.residual(at_start, step.all(), start_state, r, nullptr);
      } catch (const scenario::StepFailure&) {
      } catch (const MaterialError&) {
      }
      if (start_worst < corrections.worst()) x = std::move(at_start);
    }
    try {
      scenario::solve_step_equations(*snes_, equations, x, "FPM", newton);
    } catch (const scenario::StepFailure& e) {
      if (corrections.failure().empty()) throw;
      throw scenario::StepFailure(e.point(), corrections.failure() + "; then " + e.what());
    }
    if (!direct) report.iterations = newton.iterations;
    report.residual = newton.residual;
    state = &equations.at(x);
  }
  report.seconds["corrections"] = seconds_since(start);
  refactor_ = report.iterations > settings_.refactor_after;

  start = clock::now();
  // The state of every point, each rank's own sent to all.
  std::vector<Tensor> gradient = state->gradient, stress = state->stress;
  std::vector<double> void_ratio = state->void_ratio;
  scenario::gather_points(gradient, step.owned().own);
  scenario::gather_points(stress, step.owned().own);
  scenario::gather_points(void_ratio, step.owned().own);
  // The stress points' state first: it may still refuse the step.
  std::optional<cloud::StressPointFields> edges;
  if (step.balance()) edges = step.balance()->advanced(state->edges);
  step.material_states().advance(cloud, gradient, dt, settings_.jaumann);
  auto& gradient_field = cloud.add_tensor_field(kVelocityGradient);
  auto& mu_field = cloud.add_scalar_field("shear_modulus");
  auto& c_field = cloud.add_scalar_field("compression_modulus");
  auto& eps_field = cloud.add_scalar_field("correction_pressure");
  for (std::size_t i = 0; i < n; ++i) {
    cloud.velocity[i] = x.segment<3>(4 * static_cast<Eigen::Index>(i));
    cloud.stress[i] = stress[i];
    // mass balance, consistent with e: rho (1 + e) constant, rho^{n+1} = rho^n (1 - dt tr D)
    cloud.density[i] *= (1.0 + cloud.void_ratio[i]) / (1.0 + void_ratio[i]);
    cloud.void_ratio[i] = void_ratio[i];
    gradient_field[i] = gradient[i];
    mu_field[i] = step.linearisation()[i].mu;
    c_field[i] = step.linearisation()[i].c;
    eps_field[i] = x[4 * static_cast<Eigen::Index>(i) + 3];
  }
  if (edges) step.balance()->accept(cloud, std::move(*edges));
  report.seconds["update"] = seconds_since(start);
  if (!direct) reuse_.accepted(size, fresh, report.linear_iterations, report.iterations);
  return report;
}

}  // namespace mfsoil::fpm
