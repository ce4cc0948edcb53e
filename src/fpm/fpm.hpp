// FPM, the Finite Pointset Method (Sect. 5): the barodesy law linearised at every point by a shear
// modulus mu and a compression modulus C, the velocity and the correction pressure eps found together
// from one sparse linear system, then the stress and the void ratio updated with the full law.
//
// One step from t^n to t^{n+1} = t^n + dt (our reading, docs/fpm.md):
//   interior, (5.7):  rho (v - v^n)/dt + grad eps - div(2 eta D*) = div T^n + rho g,  eta = dt mu, D* = dev D
//   (5.10):           div v + div((dt_virt/rho) grad eps) - 3 eps / (C dt) = 0
//   plates, walls:    the prescribed velocity components, zero shear traction along the rest, and the
//                     homogeneous Neumann condition d eps/dn = 0 (Sect. 5.2.1)
//   membrane:         (T_lin + sigma_c I) n + dt (T^n + sigma_c I) n' = 0,  n' = -L^T n + (n.L n) n,
//                     T_lin = T^n + dt (dH/dD(D^n) : D + W T^n - T^n W): the traction condition (5.16)
//                     with the law linearised at the point's last stretching (a deviation from the
//                     Newton of (5.16)-(5.18), docs/fpm.md)
//   then (5.11):      e^{n+1} = (dt tr D + e^n) / (1 - dt tr D),
//                     T^{n+1} = T^n + dt (W T^n - T^n W + H(T^n, D, e^{n+1})),  rho^{n+1} = rho^n (1 - dt tr D)
// with D, W from grad v^{n+1} on the gradient stencils of configuration n. The moduli come from the
// checking deformations of (5.13) and (5.15) built from the stretching of the previous step, bounded
// below by the law's tangent. After the first solve, corrections with the same matrix (Anderson-mixed
// defect correction, and where it stalls Newton-Krylov preconditioned by it) make the equations hold
// with the law's stress of (5.11): the single solve of the paper is unstable in the quasi-static regime
// (measured, docs/fpm.md).
#pragma once

#include <memory>
#include <string>

#include "material/material.hpp"
#include "scenario/scheme.hpp"
#include "solve/linear_solver.hpp"
#include "solve/newton_solver.hpp"

namespace mfsoil::fpm {

struct FpmSettings {
  // Jaumann-Zaremba terms W T - T W in the stress update (5.11), the checks (5.13)-(5.15) and the
  // linearised boundary stress; false gives T' = H, as the paper compares the two methods (Sect. 6.3).
  bool jaumann = true;
  // beta, the weight of the smoothing term of (5.10): dt_virt = beta * 3 rho h^2 / (C dt) at each point
  // (h its smoothing length), so that at the scale h the Laplacian term div((dt_virt/rho) grad eps) is
  // beta times the compressibility term 3 eps / (C dt). beta = 0 gives eps = (C dt / 3) div v, the
  // constitutive pressure increment of (5.3). 100: the study of docs/fpm.md (below 0.3 the single
  // solve is unstable on the oedometer; below 100 the corrections stall on the shipped triaxial example).
  double dt_virt_factor = 100.0;
  // The interior momentum rows of the step's equations R(x) = 0 that the corrections and Newton solve:
  // the divergence of the stresses kept at the stress points (scenario::StaggeredBalance, as SPARC's
  // `balance`), or of the points' own (the paper's collocation). A, the first solve's and the
  // preconditioner's operator, stays the points' viscous rows of (5.9) either way.
  bool staggered = true;
  // Bound mu and C from below by the largest shear and the compression stiffness of the law's tangent
  // dH/dD at the state (docs/fpm.md): with the secant moduli of (5.13)/(5.15) alone the step is unstable
  // in the quasi-static regime (the tangent is up to 4x stiffer in shear across the loading direction).
  // false: the paper's moduli as printed, for the study.
  bool tangent_bound = true;
  // Lower bound of mu and C, as a fraction of the point's isotropic compression modulus
  // C_iso = -tr H(T^n, -I, e^n) / 3 (at least 1 kPa): keeps the system regular where a check gives
  // (nearly) zero, e.g. (5.15) at a dilating critical state.
  double moduli_floor = 1e-3;
  // Defect corrections after the first solve (A dx = -R(v) with the step's linear operator A; the collocated
  // balance's: with the staggered one they do not converge and Newton starts from the first solve,
  // Fpm::step) until every equation holds with the law's stress of (5.11) to tolerance x max(|T|/sqrt 3,
  // sigma_c, 1 kPa); a step that needs more fails. 0: the paper's single solve, unstable in the quasi-static
  // regime (docs/fpm.md). 1e-9, as SPARC's Newton: 2e-7 kPa at 200 kPa. Not 1e-8: past the peak between
  // rough plates the discrete problem is nearly singular and amplifies what the corrections leave (273
  // points, q at eps1 = 0.05: 501.46 kPa with 1e-8, 505.92 with 1e-9 and 1e-10, SPARC 506.69; docs/fpm.md).
  int max_corrections = 100;
  double tolerance = 1e-9;
  // Where the defect corrections stall (A, with isotropic moduli, misses the law's anisotropic tangent:
  // past the peak, beside rough plates), at most this many Newton steps from the best iterate: the
  // Jacobian of the step's equations applied from the law's tangent (as SPARC's), GMRES preconditioned
  // by A, SNES's backtracking line search, the nonlinear solve SPARC's step uses (docs/fpm.md). The iterative linear solvers go straight to these
  // steps. 30: on the shipped rough-plate case (273 points) 3-8 were needed. 0: the defect corrections
  // alone.
  int max_newton_iterations = 30;
  // The linear solves (the scenario's [solver] table). A direct one (a sparse LU) solves A itself, for the
  // first solve and every defect correction; an iterative one never does: its preconditioner of A (set up
  // once per step) preconditions the Newton-Krylov corrections, which start from v^n and go straight to
  // Newton (docs/fpm.md). "auto" takes the direct one on small clouds.
  solve::SolverSettings solver;
  // A direct solve with corrections (the collocated balance): the LU factors of A are kept from step to
  // step, and a step with kept factors starts straight with the corrections from v^n (A changes slowly, and
  // the corrections converge to the step's equations with the law's stress whatever A they use); a step
  // whose corrections needed more than refactor_after solves, or that failed, makes the next one assemble
  // and factor A afresh. 0: a fresh A every step. The result differs only within the corrections' tolerance;
  // a restart (which starts with fresh factors) therefore matches the uninterrupted run to that tolerance,
  // not bit for bit. 4: the shipped oedometer (8589 steps) then factors A in fewer than 100 steps, 6x faster
  // (docs/fpm.md).
  int refactor_after = 4;
};

// The step's first linear system A x = b (4 unknowns per point: v, eps; without the centring's border,
// scenario::Centring, which the step adds) and the rotation Q into the condition directions that the
// AMG solver works in (on A Q, for u = Q^T x). For the solver tests.
struct FpmSystem {
  solve::SparseMatrix matrix;
  Eigen::VectorXd rhs;
  solve::SparseMatrix rotation;
};
FpmSystem step_system(const Material& material, const FpmSettings& settings, const cloud::PointCloud& cloud,
                      const scenario::Discretisation& operators, const scenario::BoundaryConditions& bc, double dt);

class Fpm final : public scenario::Scheme {
 public:
  // The material must outlive the scheme.
  Fpm(const Material& material, FpmSettings settings = {});
  std::string_view name() const override { return "fpm"; }
  const FpmSettings& settings() const { return settings_; }
  std::string linear_solver(std::size_t points) const override { return solver_->describe(points); }
  double step_memory(double points) const override;

  // Keeps in the cloud (so that a checkpoint holds them): "velocity_gradient" (L^{n+1}, the next step's
  // checking deformations and boundary linearisation), and for inspection "shear_modulus",
  // "compression_modulus" (mu, C of the step, kPa) and "correction_pressure" (eps, kPa, the sum over
  // the first solve and the corrections).
  scenario::StepReport step(cloud::PointCloud& cloud, const scenario::Discretisation& operators,
                            const scenario::BoundaryConditions& bc, double dt) override;
  void points_changed() override {
    refactor_ = true;
    reuse_.discard();
  }

 private:
  const Material& material_;
  FpmSettings settings_;
  // The solver of A, which keeps its factors from step to step (refactor_after), and whether the next
  // step must factor afresh; the Krylov solver of the Newton steps, preconditioned by it.
  std::unique_ptr<solve::LinearSolver> solver_, newton_;  // A's solves; the Krylov solves of Newton's steps
  std::unique_ptr<solve::NewtonSolver> snes_;  // Newton's steps (scenario::solve_step_equations)
  bool refactor_ = true;
  solve::PreconditionerReuse reuse_;  // of A's preconditioner by the next steps' Newton-Krylov solves
};

}  // namespace mfsoil::fpm
