#include "scenario/nonlinear_step.hpp"

#include <fmt/format.h>

#include "material/material.hpp"
#include "scenario/step_jacobian.hpp"
#include "solve/petsc.hpp"

namespace mfsoil::scenario {

bool StepEquations::converged(const Eigen::VectorXd& r) {
  worst_ = largest_equation_residual(conditions_, stride_, border_, r, &worst_point_);
  return worst_ <= target_;
}

bool StepEquations::residual(const Eigen::VectorXd& x, Eigen::VectorXd& r) {
  try {
    residual_rows(x, r);
    return true;
  } catch (const StepFailure& e) {
    refusal_ = e.what();
    refused_point_ = e.point();
  } catch (const MaterialError& e) {
    refusal_ = e.what();
    refused_point_ = e.point();
  }
  return false;
}

void solve_step_equations(solve::NewtonSolver& solver, StepEquations& equations, Eigen::VectorXd& x,
                          std::string_view method, StepReport& report) {
  const solve::NewtonReport newton = solver.solve(equations, x);
  report.iterations += newton.iterations;
  report.residual = equations.worst();
  if (newton.converged) return;
  const std::string where = fmt::format("largest residual {:.3g} kPa at point {}, target {:.3g} kPa", equations.worst(),
                                        equations.worst_point(), equations.target());
  const int iteration = newton.iterations + 1;
  if (newton.reason == "DIVERGED_MAX_IT")
    throw StepFailure(equations.worst_point(),
                      fmt::format("{}: Newton did not converge in {} iterations ({})", method, newton.iterations, where));
  if (newton.reason == "DIVERGED_LINEAR_SOLVE")
    throw StepFailure(-1, fmt::format("{}: Newton iteration {}: {}", method, iteration, newton.message));
  if (newton.reason == "DIVERGED_FUNCTION_DOMAIN") {
    // Met at the rows of one rank perhaps (each computes its own): told by the first that met it.
    std::string refusal = equations.refusal();
    long point = equations.refused_point();
    solve::first_told_of_ranks(refusal, point);
    throw StepFailure(static_cast<wmls::PointIndex>(point),
                      fmt::format("{}: Newton iteration {} reached a state the law cannot take: {}", method, iteration,
                                  refusal));
  }
  if (newton.reason == "DIVERGED_LINE_SEARCH")
    throw StepFailure(equations.worst_point(),
                      fmt::format("{}: line search failed in Newton iteration {}: no step along it reduces the "
                                  "residual ({})", method, iteration, where));
  throw StepFailure(equations.worst_point(),
                    fmt::format("{}: Newton stopped in iteration {}: {} ({})", method, iteration, newton.reason, where));
}

}  // namespace mfsoil::scenario
