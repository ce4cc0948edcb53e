// The nonlinear solve of one step, the same for every scheme: the scheme states its equations (a
// StepEquations: the residual, the Jacobian's action, the linear solve with it), solve::NewtonSolver
// (PETSc's SNES) iterates, and a solve that does not converge becomes the StepFailure on which the
// framework cuts the step, named by SNES's reason and the point of the largest residual.
#pragma once

#include <Eigen/Core>

#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "scenario/point_conditions.hpp"
#include "scenario/scheme.hpp"
#include "solve/newton_solver.hpp"

namespace mfsoil::scenario {

class StepEquations : public solve::NonlinearProblem {
 public:
  // Converged where the largest equation row (largest_equation_residual: `stride` unknowns per point,
  // then `border` rows of constraints) is at most target, in kPa.
  StepEquations(std::span<const PointConditions> conditions, int stride, int border, double target)
      : conditions_(conditions), stride_(stride), border_(border), target_(target) {}

  // The scheme's residual (residual_rows); the law's failures at the points it evaluates (a StepFailure,
  // a MaterialError: a UMAT's error or its PNEWDT < 1) are a refusal of the iterate (refusal()), so that
  // on several ranks, where each rank evaluates the law at its own points, every rank learns of one met
  // on one alone (solve_step_equations) and all cut the step alike.
  bool residual(const Eigen::VectorXd& x, Eigen::VectorXd& r) final;
  bool converged(const Eigen::VectorXd& r) final;
  int unknowns_per_point() const final { return stride_; }

  double target() const { return target_; }
  // Of the last iterate SNES tested.
  double worst() const { return worst_; }
  wmls::PointIndex worst_point() const { return worst_point_; }
  // The last state outside the law's domain (refuse), for the step's error.
  const std::string& refusal() const { return refusal_; }
  wmls::PointIndex refused_point() const { return refused_point_; }

 protected:
  // r = R(x) at the rows this rank owns (solve::NonlinearProblem::residual); throws where the law fails.
  virtual void residual_rows(const Eigen::VectorXd& x, Eigen::VectorXd& r) = 0;

 private:
  std::span<const PointConditions> conditions_;
  int stride_, border_;
  double target_;
  double worst_ = 0.0;
  wmls::PointIndex worst_point_ = -1, refused_point_ = -1;
  std::string refusal_;
};

// The states of the iterates SNES evaluates, each computed once: the last residual evaluation's (a
// trial of the line search, which SNES accepts as the next iterate) and the current iterate's, which
// the Jacobian and the end of the step use.
template <typename State>
class Iterates {
 public:
  // The state at x, computed by evaluate(x, state) (which may throw, leaving no trial): a
  // residual evaluation.
  template <typename Evaluate>
  const State& try_trial(const Eigen::VectorXd& x, Evaluate&& evaluate) {
    trial_x_.resize(0);
    evaluate(x, trial_);
    trial_x_ = x;
    return trial_;
  }
  // The current iterate's state, at x: the last trial's if it was at x, else computed anew.
  template <typename Evaluate>
  const State& at(const Eigen::VectorXd& x, Evaluate&& evaluate) {
    if (it_x_.size() == x.size() && it_x_ == x) return it_;
    if (trial_x_.size() == x.size() && trial_x_ == x) {
      std::swap(it_, trial_);
      std::swap(it_x_, trial_x_);
      return it_;
    }
    evaluate(x, it_);
    it_x_ = x;
    return it_;
  }
  const State& current() const { return it_; }

 private:
  State it_, trial_;
  Eigen::VectorXd it_x_, trial_x_;
};

// Solves the equations from x (overwritten by the converged iterate) and adds the iterations to report;
// throws StepFailure, its message starting with `method`, where SNES did not converge.
void solve_step_equations(solve::NewtonSolver& solver, StepEquations& equations, Eigen::VectorXd& x,
                          std::string_view method, StepReport& report);

}  // namespace mfsoil::scenario
