// Restarted GMRES(m) on an operator known by its action, right-preconditioned (Saad, Iterative Methods
// for Sparse Linear Systems, Alg. 6.9/6.11 with Givens rotations). Right preconditioning keeps the
// residual GMRES minimises that of the original system, so the tolerance means |b - A x| <= tol |b|
// whatever the preconditioner. Used by the hypre-preconditioned solvers and by FPM's Newton-Krylov
// corrections (the Jacobian from the law's tangent, preconditioned by FPM's own linear operator).
#pragma once

#include <string_view>

#include "solve/linear_solver.hpp"

namespace mfsoil::solve {

struct GmresSettings {
  double tolerance = 1e-8;  // relative residual target
  int max_iterations = 500;
  int restart = 300;  // Krylov space before a restart
  // Flexible GMRES (Saad, Alg. 9.6): the preconditioned vectors are kept, so the preconditioner may
  // change from one iteration to the next (an inner iterative solve); costs n x restart more memory.
  bool flexible = false;
};

// Solves a(x) = b from the initial guess x; precondition(y, z) sets z = M^{-1} y. Stops at the
// tolerance, at max_iterations, or after a whole restart cycle without progress; never throws on
// non-convergence (the report says so, naming `name`).
SolveReport gmres(const LinearOperator& a, const LinearOperator& precondition, const Eigen::VectorXd& b,
                  Eigen::VectorXd& x, const GmresSettings& settings, std::string_view name = "GMRES");

}  // namespace mfsoil::solve
