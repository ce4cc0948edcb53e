// Every linear solve of the schemes, through PETSc: one KSP (Krylov method and preconditioner, or a
// direct factorisation) per system, configured by a named preset, the scenario's [solver] options and
// the command line's PETSc options, in that order. Matrices keep the point's unknowns as a block;
// a matrix known only by its action is a MATSHELL with an assembled preconditioner's matrix beside it.
// Under mpirun every solver is shared by all ranks, each owning a contiguous range of whole blocks
// (solve::owned_rows), while the caller's matrices, vectors and operators stay whole on every rank
// (every rank calls every member alike); of a matrix and of an operator's result each rank reads only
// the rows it owns. PETSc's types stay inside src/solve/.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace mfsoil::solve {

// Compressed rows, as PETSc's AIJ: the schemes' matrices reach PETSc with one copy, PETSc's own (a
// matrix of the step's size is the largest object of a step).
using SparseMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

// y = A x, for a matrix known only by its action (SPARC's exact Jacobian, whose assembled form couples
// the neighbours of the neighbours). As the operator of a solve on several ranks, x is whole and only
// the rows of y this rank owns (owned_rows(x.size(), the system's block)) are read; as a
// preconditioner (set_operator(a, preconditioner, rows)), y is read whole.
using LinearOperator = std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd& y)>;

struct SolveReport {
  bool ok = false;
  int iterations = 0;              // of the Krylov method; 0 for a direct solve
  double relative_residual = 0.0;  // |b - A x| / |b| as the Krylov method measured it (0 for a direct solve)
  std::string reason;              // PETSc's converged reason, e.g. "CONVERGED_RTOL", "DIVERGED_ITS"
  std::string message;             // why it failed, naming the solver and the reason, for the caller's error
  double setup_seconds = 0.0;      // of the preconditioner (or factorisation), included in the solve's time
  // "auto" fell back from its iterative solve to "gmres-lu" in this solve: why the first one failed.
  std::string fallback;
};

// The scenario's [solver] table (docs/scenarios.md).
struct SolverSettings {
  // One of solver_presets(): "auto" a direct solve up to kDirectPoints points and "gamg" beyond (falling
  // back to "gmres-lu" where it does not converge);
  // "direct" a sparse LU (SuperLU; MUMPS, parallel, on several ranks) of the assembled matrix; "gamg" GMRES preconditioned by PETSc's
  // algebraic multigrid on the preconditioner's matrix, with the rigid-body motions as its near-null
  // space; "gmres-lu" GMRES preconditioned by the LU of the preconditioner's matrix, for distorted clouds
  // (docs/benchmarks.md says which converge where).
  std::string preset = "auto";
  // PETSc options applied after the preset's ("-ksp_type fgmres -pc_type gamg"); the command line's
  // options come after these.
  std::string options;
  // The tightest relative residual asked of an iterative solve: Newton's forcing term asks for less,
  // never for more (docs/sparc.md).
  double tolerance = 1e-8;
};
const std::vector<std::string>& solver_presets();

// "auto" solves directly up to this many points: the direct solve is the most robust, and on the tests'
// and examples' clouds (100-300 points) the fastest; beyond, its fill-in grows as N^2 in 3D and GAMG is
// 2.6 times faster at 576 points, 12 times at 1 140 (docs/benchmarks.md).
constexpr std::size_t kDirectPoints = 500;

// The kind of system, which fixes the block (unknowns per point) and the presets' preconditioners:
// velocity (SPARC: 3 per point, the rigid-body motions its near-null space), or velocity and pressure
// (FPM: 4 per point, fields 0-2 and 3 for a field split).
enum class System { velocity, velocity_pressure };
int unknowns_per_point(System system);

// Who the solve is for: the scheme's system (the presets and every option without a prefix apply), or
// the Krylov solves of FPM's Newton steps, preconditioned by the system's solver (options with the
// prefix "newton_", e.g. -newton_ksp_monitor; GMRES by default).
enum class Role { system, newton };

// A setting that cannot configure a solve: an unknown preset, an options text PETSc cannot read, a type
// or value it refuses. command_line: the option came from the command line (or PETSC_OPTIONS), not from
// the settings.
struct SettingsError : std::invalid_argument {
  SettingsError(const std::string& what, bool from_command_line)
      : std::invalid_argument(what), command_line(from_command_line) {}
  bool command_line;
};
// Throws SettingsError (with PETSc's reason) unless the settings and the command line's options set up
// a solve of a small system of the given kind, with "auto" resolved both ways. Monitors and views are
// not triggered, and the options it reads do not count as used.
void check_settings(System system, const SolverSettings& settings);

struct Field {
  std::string name;
  std::vector<int> indices;  // rows of the system, ascending
};

// Whether a preconditioner set up in an earlier step still carries this step's solves, so that its
// matrix is neither assembled nor set up again: the preconditioner's matrix (SPARC's compact `P`, FPM's
// `A`) changes little from one step to the next, and the step's solution does not depend on it (the
// Krylov solves meet the same tolerances, only in more or fewer iterations). At 1e4 points the assembly
// of FPM's `A` and GAMG's set-up on it are about a third of FPM's step, SPARC's a sixth
// (docs/benchmarks.md, "24 December 2026, evening"). It is set up again once a step's linear iterations
// per Newton iteration exceed kGrowth times those of the step that set it up, and always after a failed
// step, a change of the points or of the system's size. A step of one Newton iteration sets no
// reference, the next step with more does: its one solve is not comparable (the first step from rest
// converges in one, in 78 GMRES iterations where later steps take 124 a Newton iteration at 1e4 points,
// with the same preconditioner's quality).
class PreconditionerReuse {
 public:
  static constexpr double kGrowth = 1.3;
  // Whether the step about to be taken, on a system of `rows` rows, sets the preconditioner up anew.
  // The step counts as failed until accepted() says otherwise.
  bool due(Eigen::Index rows);
  // An accepted step on `rows` rows: whether it set the preconditioner up, and its iterations.
  void accepted(Eigen::Index rows, bool set_up, int linear_iterations, int newton_iterations);
  // The points have changed: the next step sets up anew.
  void discard() { rows_ = -1; }

 private:
  Eigen::Index rows_ = -1;  // of the system the preconditioner was set up for; -1: none that can be kept
  double reference_ = 0.0;  // linear iterations per Newton iteration of the step that set it up; 0: none yet
  double last_ = 0.0;       // of the last accepted step
};

class LinearSolver {
 public:
  LinearSolver(System system, SolverSettings settings, Role role = Role::system);
  ~LinearSolver();
  LinearSolver(const LinearSolver&) = delete;
  LinearSolver& operator=(const LinearSolver&) = delete;

  // Whether the settings give a direct solve for a cloud of this many points (then the scheme hands
  // over the assembled matrix itself).
  bool direct(std::size_t points) const;
  // The Krylov method and preconditioner for a cloud of this many points, e.g. "fgmres + gamg",
  // "preonly + lu (mumps)": the progress line names it.
  std::string describe(std::size_t points) const;

  // A = a, assembled; it is also the preconditioner's matrix. The solver keeps its own copy, and the
  // factorisation or preconditioner of it until the next set_*: solves with the same operator reuse it.
  // A system may end with a few rows beyond the points' blocks (a border of constraints): the solver
  // completes the last block with unknowns of its own that the caller never sees.
  void set_matrix(const SparseMatrix& a);
  // A given by its action (a MATSHELL), preconditioned from the assembled matrix p (close to A).
  void set_operator(LinearOperator a, const SparseMatrix& p);
  // A new action, keeping the preconditioner's matrix and the preconditioner built from it (set up
  // once, reused while the operator changes).
  void set_operator(LinearOperator a);
  // A (of `rows` rows) by its action, preconditioned by `preconditioner` (z = M^{-1} y, e.g. another
  // solver's apply_preconditioner) instead of a preconditioner of the options: Role::newton only.
  void set_operator(LinearOperator a, LinearOperator preconditioner, Eigen::Index rows);
  // The near-null space of the next preconditioner's matrix (columns in its unknowns, e.g. the
  // rigid-body motions): GAMG builds its coarse space on it, BoomerAMG interpolates it. Empty: none.
  void set_near_null_space(Eigen::MatrixXd modes);
  // Named sets of unknowns for a field split (-pc_type fieldsplit; -fieldsplit_<name>_pc_type ...),
  // taken at the next preconditioner's matrix. Without them a velocity-pressure system splits into
  // "v" and "p", a velocity system into its block's unknowns.
  void set_fields(std::vector<Field> fields);
  // The relative residual of the next solves (Newton's forcing term); never below settings.tolerance.
  void set_tolerance(double relative_residual);
  // The iteration limit of the Krylov method, unless the options give -ksp_max_it.
  void set_max_iterations(int iterations);

  // Sets up the preconditioner (or factorisation) of the current operator now, if not yet done.
  SolveReport setup();
  // Solves A x = b; x is the initial guess. Never throws on a system that does not converge, nor on a
  // failed factorisation: the report says so, with PETSc's reason, and the caller decides. "auto" whose
  // iterative solve fails solves again with "gmres-lu" and keeps it from then on (SolveReport::fallback).
  SolveReport solve(const Eigen::VectorXd& b, Eigen::VectorXd& x);
  // z = M^{-1} y with the preconditioner of the current operator (set up if needed).
  void apply_preconditioner(const Eigen::VectorXd& y, Eigen::VectorXd& z);
  // "auto"'s fallback for a caller whose own Krylov solve (Role::newton) this solver's preconditioner did
  // not carry: from then on "gmres-lu", as solve() does by itself. False where there is none to take
  // (another preset, a direct solve, fallen back already).
  bool fall_back();

  // Rows of the current operator, 0 before the first set_*.
  Eigen::Index size() const;

 private:
  SolveReport solve_once(const Eigen::VectorXd& b, Eigen::VectorXd& x);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mfsoil::solve
