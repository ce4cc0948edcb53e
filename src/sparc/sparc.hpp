// SPARC, the Soft PARticle Code (Sect. 6.1): the stress is integrated explicitly from the barodesy rate,
// the velocity implicitly from Cauchy's equation of motion, by Newton's method on the whole cloud.
//
// One step from t^n to t^{n+1} = t^n + dt (our reading, docs/sparc.md):
//   T_i^{n+1}(v) = T_i^n + dt (W_i T_i^n - T_i^n W_i + H(T_i^n, D_i, e_i^n)),  L_i = grad v at i (WMLS)
//   interior:  rho_i (v_i - v_i^n) / dt - div T^{n+1}(v) (x_i) - rho_i g = 0                     (6.1)
//   plates, walls: the prescribed velocity components (Sect. 6.2.1), zero shear traction along the rest
//   membrane:  T^{n+1} n + dt (T^n + sigma_c I) n' = -sigma_c n,  n' = -L^T n + (n.L n) n       (6.2 ff.)
// solved for v^{n+1} with the exact Jacobian (WMLS stencils and dH/dD), then e and rho updated with
// div v^{n+1} as printed. The membrane row is the dotted condition T' n + T n' = -sigma_c n' written
// over one step, with T^n n + sigma_c n (zero when the last step converged) kept so that rounding and
// the O(dt^2) drift of n cannot accumulate.
#pragma once

#include <memory>
#include <string>

#include "material/material.hpp"
#include "scenario/scheme.hpp"
#include "solve/linear_solver.hpp"
#include "solve/newton_solver.hpp"

namespace mfsoil::sparc {

struct SparcSettings {
  // Jaumann-Zaremba terms W T - T W in the stress update; false gives T' = H, as the paper compares the
  // two methods (Sect. 6.3).
  bool jaumann = true;
  // Newton stops when every equation's residual, in kPa (the momentum rows multiplied by the point's
  // smoothing length), is below tolerance times the stress scale max(|T|/sqrt 3, sigma_c, 1 kPa): 1e-9
  // is about 1e5 times the rounding level of the residual, far below any physical effect.
  double tolerance = 1e-9;
  int max_iterations = 25;
  // Backtracking line search (SNES's "bt": Armijo, 1e-4, with a cubic model; each backtrack shortens the
  // Newton step at least by half): at most this many backtracks; a step still not accepted ends the
  // step with StepFailure.
  int max_halvings = 10;
  // The interior momentum rows: the divergence of the stresses kept at the stress points, the midpoints
  // of the edges between close points (scenario::StaggeredBalance), or of the points' own stresses, each
  // from the point's central velocity gradient (the paper's collocation, blind to a velocity that
  // alternates point by point: docs/sparc.md, "The staggered balance").
  bool staggered = true;
  // The linear solves (the scenario's [solver] table): a direct one (a sparse LU) of the assembled exact
  // Jacobian, or an iterative one on the exact Jacobian as an operator (never assembled), preconditioned
  // from the compact matrix with the rigid-body motions as its near-null space, to Newton's forcing
  // term (never below solver.tolerance). "auto" takes the direct one on small clouds (docs/sparc.md).
  solve::SolverSettings solver;
};

// The step's nonlinear system at a velocity field v (3 entries per point, x y z): its residual, one row
// per point and condition direction (scenario::point_conditions), and the exact Jacobian that Newton
// uses, without the centring's border (scenario::Centring, which the step adds). Exposed for tests that
// check the Jacobian against finite differences and the solvers on it.
struct StepSystem {
  Eigen::VectorXd residual;
  solve::SparseMatrix jacobian;
  // The compact approximation (momentum rows with dT/dL frozen at the point, second-derivative
  // stencils), the preconditioner's matrix.
  solve::SparseMatrix compact;
  // Q: the condition directions of each point as columns of a 3 x 3 block; the iterative solvers work
  // in the unknowns u = Q^T v, on J Q and the compact matrix times Q.
  solve::SparseMatrix rotation;
  // y = J x without the assembled matrix (the matrix-free Newton); refers to the cloud, operators and
  // conditions passed to step_system, which must outlive it.
  solve::LinearOperator action;
};
// exact_jacobian = false leaves `jacobian` empty (the neighbours-of-neighbours matrix is large: the
// solver study at 1e5 points needs only the action and the compact matrix).
StepSystem step_system(const Material& material, const SparcSettings& settings, const cloud::PointCloud& cloud,
                       const scenario::Discretisation& operators, const scenario::BoundaryConditions& bc, double dt,
                       const Eigen::VectorXd& velocity, bool exact_jacobian = true);

// The linearisation of a converged step about the state at its start (docs/scenarios.md, "The spectrum
// of the step"): how a perturbation of the stress and the void ratio at the step's start carries into
// their values at its end, with the velocity re-solved from the step's own equations (the exact
// Jacobian with the centring's border, at the converged velocity). The state has kStateEntries entries
// per point, point after point: the six stress components (to_components of the symmetric part, which
// the step keeps) and e. The positions, the normals, the density and v^n are held: the framework's move
// of the points is not part of the step, and v^n enters through the inertia alone (1e-6 of the
// stiffness, quasi-static). The columns are central differences of the residual and of T^{n+1} at the
// converged velocity, with each stress component moved by perturbation times the stress scale and e by
// perturbation; the velocity's response then comes from one solve with the Jacobian, exactly as
// Newton's last step would find it.
// Of the collocated balance only (std::invalid_argument with settings.staggered): the state is the points'.
inline constexpr int kStateEntries = 7;
struct StepLinearisation {
  Eigen::MatrixXd amplification;  // d(state at the end) / d(state at the start)
  // The smallest singular value of the step's Jacobian (with the border) over its largest: how near the
  // velocity's response to a perturbation is to unbounded.
  double jacobian_singular_ratio = 0;
};
StepLinearisation step_amplification(const Material& material, const SparcSettings& settings,
                                   const cloud::PointCloud& cloud, const scenario::Discretisation& operators,
                                   const scenario::BoundaryConditions& bc, double dt, const Eigen::VectorXd& velocity,
                                   double perturbation = 1e-6);

class Sparc final : public scenario::Scheme {
 public:
  // The material must outlive the scheme.
  Sparc(const Material& material, SparcSettings settings = {});
  std::string_view name() const override { return "sparc"; }
  const SparcSettings& settings() const { return settings_; }
  const Material& material() const { return material_; }
  std::string linear_solver(std::size_t points) const override { return solver_->describe(points); }
  double step_memory(double points) const override;
  // A direct solve's step assembles, checks and factors the exact Jacobian whole on every rank; an
  // iterative one reads only its rows' operators.
  // The stress points' edges join points whose operators a rank's rows would not otherwise read.
  bool reads_every_operator(std::size_t points) const override { return settings_.staggered || solver_->direct(points); }

  scenario::StepReport step(cloud::PointCloud& cloud, const scenario::Discretisation& operators,
                            const scenario::BoundaryConditions& bc, double dt) override;
  void points_changed() override { reuse_.discard(); }

 private:
  const Material& material_;
  SparcSettings settings_;
  std::unique_ptr<solve::LinearSolver> solver_;
  // The Krylov solve of a centred matrix-free system, preconditioned through solver_ (Sparc::step).
  std::unique_ptr<solve::LinearSolver> centred_;
  std::unique_ptr<solve::NewtonSolver> newton_;
  solve::PreconditionerReuse reuse_;  // of the compact matrix's preconditioner by the next steps
};

}  // namespace mfsoil::sparc
