// The nonlinear solve of a step, through PETSc's SNES: Newton's method with a backtracking line search
// by default, any of SNES's methods by its options (-snes_type newtontr, -snes_linesearch_type l2,
// -snes_monitor, -snes_converged_reason, ...). The equations say what they are and how their linear
// solves go (NonlinearProblem); SNES iterates, searches along the step and decides when to stop. Its own
// linear solver is a pass-through to the problem's (a KSP "preonly" whose preconditioner is the
// problem's solve), so that the schemes' preconditioners, borders and fallbacks stay theirs. PETSc's
// types stay inside src/solve/.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>

#include "solve/linear_solver.hpp"

namespace mfsoil::solve {

// R(x) = 0, as a scheme poses it for one step. On several ranks x is whole on every rank, and of r = R(x)
// and y = J u each rank needs only the rows it owns, owned_rows(x.size(), unknowns_per_point()): the
// others may be anything (0), which lets each rank compute its share alone.
class NonlinearProblem {
 public:
  virtual ~NonlinearProblem() = default;
  // The unknowns of a point, the block of the rows' ownership.
  virtual int unknowns_per_point() const { return 1; }
  // r = R(x) (the rows this rank owns), computed by each rank alone (no collective call). False where x
  // lies outside the equations' domain (a state the law cannot take, a non-finite value) at those rows:
  // the solve stops there on every rank (SNES's function domain error). What it throws on one rank ends
  // the solve on every rank (NewtonSolver::solve throws it there as a std::runtime_error naming the rank;
  // on one rank the exception itself). The other members are called by every rank alike, and on several
  // ranks may throw only what every rank throws alike (petsc::kept_from_callback).
  virtual bool residual(const Eigen::VectorXd& x, Eigen::VectorXd& r) = 0;
  // Whether the residual r (of the current iterate) meets the problem's own criterion; SNES's norms
  // are not used for that.
  virtual bool converged(const Eigen::VectorXd& r) = 0;
  // The Jacobian at the iterate x, for the products and solves until the next call.
  virtual void linearise(const Eigen::VectorXd& x) = 0;
  // y = J u (the rows this rank owns).
  virtual void apply_jacobian(const Eigen::VectorXd& u, Eigen::VectorXd& y) = 0;
  // y ~ J^{-1} b (b is the current residual: SNES steps to x - lambda y), to the problem's own forcing
  // term; the report says how it went (a failed solve stops the nonlinear one).
  virtual SolveReport solve_linearised(const Eigen::VectorXd& b, Eigen::VectorXd& y) = 0;
};

struct NewtonReport {
  bool converged = false;
  int iterations = 0;   // nonlinear
  std::string reason;   // SNES's converged reason, e.g. "CONVERGED_FNORM_ABS", "DIVERGED_LINE_SEARCH"
  std::string message;  // the failed linear solve's message, for DIVERGED_LINEAR_SOLVE
};

// Newton's forcing term: the relative residual asked of each inexact linear solve of one nonlinear
// solve, by Eisenstat and Walker's second choice (SIAM J. Sci. Comput. 17(1), 1996, eq. 2.6):
// eta_k = gamma (|F_k| / |F_{k-1}|)^alpha, at most eta_max. Near the root the forcing tightens as fast
// as Newton converges, and a solve is not asked for more than the next iterate needs. (Their safeguard,
// at least gamma eta_{k-1}^alpha where that exceeds 0.1, never applies with eta_max = 0.1.)
// The first solve, and every solve where Newton has slowed down (the residual fell less than kSlow in
// the last iteration: a damped line search, the law's nonlinearity), asks for the tight forcing
// `enough`: measured on a jittered 1 045-point cloud with "auto", SPARC's Newton from a first solve to
// 0.1 (or 0.01) stalled at 1e-2 for ten iterations even with tight solves after it, where a tight first
// solve converges in 3 (and tells "auto" at once that the multigrid does not carry the cloud).
class Forcing {
 public:
  // Eisenstat and Walker's recommended gamma and alpha (docs/benchmarks.md: what it saves).
  static constexpr double kMax = 0.1, kGamma = 0.9, kAlpha = 2.0, kSlow = 0.5;

  // The forcing term of the linear solve at the next iterate, whose residual's norm is `norm` (the
  // first call: the nonlinear solve's start), at most kMax and never tighter than `enough` (the
  // relative residual that already meets Newton's target: asking for more would be wasted).
  double next(double norm, double enough);

 private:
  double previous_norm_ = 0.0;  // |F_{k-1}|; 0 before the first call
};

class NewtonSolver {
 public:
  // settings: the scenario's [solver] table, whose options may hold -snes_* options too.
  // max_iterations: the nonlinear iteration limit unless -snes_max_it; max_backtracks: the line
  // search's (-snes_linesearch_max_it).
  NewtonSolver(SolverSettings settings, int max_iterations, int max_backtracks);
  ~NewtonSolver();
  NewtonSolver(const NewtonSolver&) = delete;
  NewtonSolver& operator=(const NewtonSolver&) = delete;

  // Iterates from x (overwritten by the last iterate, converged or not). Never throws for equations
  // that do not converge: the report says so, with SNES's reason. Throws what the problem's members threw.
  NewtonReport solve(NonlinearProblem& problem, Eigen::VectorXd& x);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mfsoil::solve
