// Sparse linear solves behind one small interface, so that the schemes do not depend on which solver
// runs: Eigen's direct and incomplete factorisations, and restarted GMRES with hypre's algebraic
// multigrid (BoomerAMG) for the clouds that outgrow them.
#pragma once

#include <Eigen/SparseCore>

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace mfsoil::solve {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

// y = A x, for a matrix known only by its action (SPARC's exact Jacobian, whose assembled form couples
// the neighbours of the neighbours).
using LinearOperator = std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd& y)>;

struct SolveReport {
  bool ok = false;
  int iterations = 0;         // 0 for a direct solver
  int inner_iterations = 0;   // of an inner solve inside the preconditioner (PreconditionerOptions)
  double relative_residual = 0.0;  // |A x - b| / |b| of the returned x
  std::string message;        // why it failed, for the caller's error
  double setup_seconds = 0.0; // of the preconditioner, included in the solve's time (benchmarks)
};

class LinearSolver {
 public:
  virtual ~LinearSolver() = default;
  virtual std::string_view name() const = 0;
  // Solves A x = b; x is the initial guess for an iterative solver. preconditioner: a matrix close to A
  // but cheaper to factor (e.g. with a compact stencil), which an iterative solver factors instead of A;
  // a direct solver ignores it. Never throws on a singular or non-converging system: the report says
  // so, and the caller decides (e.g. a smaller time step).
  virtual SolveReport solve(const SparseMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                            const SparseMatrix* preconditioner = nullptr) = 0;

  // The relative residual target of an iterative solver from the next solve on (a Newton method's
  // forcing term: no more accuracy than the next iterate needs); a direct solver ignores it.
  virtual void set_tolerance(double /*relative_residual*/) {}

  // Whether solve_operator works: a Krylov solver needs A only through its action.
  virtual bool matrix_free() const { return false; }
  // Solves A x = b with A given by its action and preconditioned from the matrix `preconditioner`
  // (close to A, e.g. compact). reuse_preconditioner: it is the matrix of the previous call (the same
  // operator with a new right-hand side), so its setup is kept. The default reports that the solver
  // needs the matrix itself.
  virtual SolveReport solve_operator(const LinearOperator& a, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                                     const SparseMatrix& preconditioner, bool reuse_preconditioner = false);

  // The preconditioner alone, for a caller's own Krylov method (a fixed linear operator M^{-1} close to
  // matrix^{-1}): set it up from `matrix` (the report says whether that worked), then apply z = M^{-1} y
  // as often as needed. The default reports that the kind has none (the direct solver: use solve).
  virtual SolveReport setup_preconditioner(const SparseMatrix& matrix);
  virtual void apply_preconditioner(const Eigen::VectorXd& y, Eigen::VectorXd& z);

  // Vectors (columns, in the unknowns of the preconditioner's matrix) on which that matrix is nearly
  // singular: e.g. the rigid-body motions of a sample that only inertia resists, whose eigenvalues are
  // rho h^2 / (dt^2 E) ~ 1e-6 of the rest and which no V-cycle or incomplete factor reduces. An iterative
  // solver corrects them by a Galerkin coarse solve on their span (deflation), taken at the next setup;
  // a direct solver needs no help and ignores them.
  virtual void set_near_null_space(Eigen::MatrixXd /*modes*/) {}
};

// How BoomerAMG treats the unknowns: several per point, stored point by point (x y z [p] of point 0,
// then of point 1, ...). nodal = 0: the unknown-based approach (each field coarsened and interpolated
// on its own); > 0: hypre's nodal coarsening with that block norm (1 Frobenius, 4 row sum, ...).
struct PreconditionerOptions {
  int unknowns_per_point = 1;
  int nodal = 0;
  double strong_threshold = 0.5;  // hypre's advice for 3D (its default 0.25 is for 2D)
  // GMRES's Krylov space before a restart: 300, because with the compact preconditioner SPARC needs
  // 200-400 iterations and restarting every 60 stagnated (docs/benchmarks.md).
  int restart = 300;
  // hypre's numbers (HYPRE_BoomerAMGSetRelaxType, SetCoarsenType, SetInterpType); -1 keeps hypre's default.
  int relax_type = -1;
  int coarsen_type = -1;
  int interp_type = -1;
  int sweeps = -1;  // relaxation sweeps per level, down and up
  // A complex smoother on the finest smooth_levels levels (hypre's SetSmoothType: 5 ILU, 6 Schwarz;
  // -1 none). 5 on the finest level: BoomerAMG's point smoothers diverge on the WMLS rows (not
  // diagonally dominant), the ILU smoother does not; with it GMRES needs 249 / 435 iterations for SPARC's
  // step at 1 140 / 9 984 points, against 530 / >1 000 with the default smoother and 441 / 1 370 with
  // ILU(0) alone (docs/benchmarks.md). Schwarz (6) did not converge.
  int smooth_type = 5;
  int smooth_levels = 1;
  // hypre's ILU, as the preconditioner ("gmres-ilu") or smoother: 0 ILU(k), 1 ILUT; fill level k;
  // ILUT's drop threshold.
  int ilu_type = 0;
  int ilu_level = 1;
  // ILUT drops entries below ilu_drop (relative to the row) and keeps at most ilu_row_entries per row of
  // L and of U (hypre's SetDropThreshold and SetMaxNnzPerRow; 1000 is hypre's own default). FPM's rows
  // reach the neighbours' neighbours (about 800 entries), and uncapped hypre's ILUT fills in nearly as an
  // LU (setup 7.5 s at 1 140 points, 394 s at 9 984). Capped at 40 with drop 1e-2 it sets up in 0.63 s
  // and preconditions FPM's Newton-Krylov better (45 GMRES iterations instead of 90; SPARC's compact
  // matrix: 0.46 s instead of 6.0 s, 367 instead of 237 iterations), but on the jittered clouds of the
  // solver tests it diverges where the uncapped one converges: a choice per problem, so not the default.
  double ilu_drop = 1e-4;
  int ilu_row_entries = 1000;
  // inner_tolerance > 0: each application of the preconditioner is an inner GMRES on the preconditioner's
  // matrix to this relative residual (preconditioned by the V-cycle or ILU and the deflation), and the
  // outer GMRES is flexible. SPARC's compact matrix is an excellent preconditioner of its exact Jacobian
  // (solved exactly it leaves 4-5 GMRES iterations at 1e3 and 1e4 points), but one V-cycle of it is not:
  // the outer iterations then grow with the cloud (82, 138). Solved to 1e-6 (7 inner iterations with
  // the deflation) the outer iterations stay at 5-7 (docs/benchmarks.md). 0: one application, plain GMRES.
  // Inner iterations per application: 7-11 suffice where the V-cycle works; one that has not reached
  // 1e-2 after them fails the solve (the V-cycle does not work on the matrix).
  double inner_tolerance = 0.0;
  int inner_max_iterations = 50;
};

// "lu": Eigen's SparseLU with COLAMD ordering of A (direct and robust; its fill-in grows fast in 3D,
// so it suits small clouds). "bicgstab": BiCGSTAB on A, preconditioned by the sparse LU of the
// preconditioner matrix (of A when none is given); tolerance is its relative residual target.
// "bicgstab-ilut": the same with an incomplete LU (IncompleteLUT, drop tolerance 1e-4, fill factor 4)
// instead of the full LU of the preconditioner. "gmres-amg": restarted GMRES, right-preconditioned by
// one BoomerAMG V-cycle of the preconditioner matrix, or with PreconditionerOptions::inner_tolerance by
// an inner GMRES on that matrix (the outer one then flexible); matrix-free (solve_operator). "gmres-ilu": the same
// GMRES with hypre's ILU(0) of that matrix (reverse Cuthill-McKee order), "gmres-ilut": with its ILUT
// (drop tolerance ilu_drop, at most ilu_row_entries per row). Which of them converges on the schemes'
// systems: docs/benchmarks.md.
// Throws std::invalid_argument naming an unknown kind.
std::unique_ptr<LinearSolver> make_linear_solver(std::string_view kind, double tolerance = 1e-10,
                                                 int max_iterations = 500, PreconditionerOptions amg = {});

// The kinds make_linear_solver knows, for the checks of configuration files.
const std::vector<std::string>& linear_solver_kinds();

}  // namespace mfsoil::solve
