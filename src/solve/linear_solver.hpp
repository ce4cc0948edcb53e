// Sparse linear solves behind one small interface, so that the schemes do not depend on which solver
// runs (Eigen's today; PETSc's KSP with hypre when clouds outgrow one machine).
#pragma once

#include <Eigen/SparseCore>

#include <memory>
#include <string>
#include <string_view>

namespace mfsoil::solve {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

struct SolveReport {
  bool ok = false;
  int iterations = 0;         // 0 for a direct solver
  double relative_residual = 0.0;  // |A x - b| / |b| of the returned x
  std::string message;        // why it failed, for the caller's error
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
};

// "lu": Eigen's SparseLU with COLAMD ordering of A (direct and robust; its fill-in grows fast in 3D,
// so it suits small clouds). "bicgstab": BiCGSTAB on A, preconditioned by the sparse LU of the
// preconditioner matrix (of A when none is given); tolerance is its relative residual target.
// "bicgstab-ilut": the same with an incomplete LU (IncompleteLUT, drop tolerance 1e-4, fill factor 4)
// instead of the full LU of the preconditioner, for the largest clouds.
// Throws std::invalid_argument naming an unknown kind.
std::unique_ptr<LinearSolver> make_linear_solver(std::string_view kind, double tolerance = 1e-10,
                                                 int max_iterations = 500);

}  // namespace mfsoil::solve
