// The nonlinear solve of the steps (solve::NewtonSolver, PETSc's SNES) on small equations whose solution
// is known: it stops on the problem's own criterion, Newton's quadratic convergence shows through the
// pass-through linear solve, SNES's methods are chosen by options, and each way of failing comes back
// as its reason (never as a "converged").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "solve/newton_solver.hpp"

namespace {

using namespace mfsoil;

// R_k(x) = x_k^3 + x_k - c_k (each row strictly monotone, one root), with the exact Jacobian diag(3 x^2 + 1)
// and its exact solve.
class Cubic final : public solve::NonlinearProblem {
 public:
  explicit Cubic(Eigen::VectorXd c, double target = 1e-12) : c_(std::move(c)), target_(target) {}

  bool residual(const Eigen::VectorXd& x, Eigen::VectorXd& r) override {
    ++residuals;
    if (refuse_beyond > 0.0 && x.cwiseAbs().maxCoeff() > refuse_beyond) {
      ++refused;
      return false;
    }
    r = x.array().cube() + x.array() - c_.array();
    return true;
  }
  bool converged(const Eigen::VectorXd& r) override {
    history.push_back(r.lpNorm<Eigen::Infinity>());
    return history.back() <= target_;
  }
  void linearise(const Eigen::VectorXd& x) override { diagonal_ = 3.0 * x.array().square() + 1.0; }
  void apply_jacobian(const Eigen::VectorXd& u, Eigen::VectorXd& y) override { y = diagonal_.cwiseProduct(u); }
  solve::SolveReport solve_linearised(const Eigen::VectorXd& b, Eigen::VectorXd& y) override {
    ++solves;
    solve::SolveReport report;
    if (fail_solve) {
      report.message = "the test's solver refused";
      return report;
    }
    y = b.cwiseQuotient(diagonal_);
    report.ok = true;
    return report;
  }

  std::vector<double> history;  // the largest row at each tested iterate
  int residuals = 0, solves = 0, refused = 0;
  double refuse_beyond = 0.0;  // > 0: x outside [-r, r] is outside the domain
  bool fail_solve = false;

 private:
  Eigen::VectorXd c_, diagonal_;
  double target_;
};

Eigen::VectorXd roots(const Eigen::VectorXd& c) {
  // x^3 + x = c by bisection on [-|c| - 1, |c| + 1], to rounding.
  Eigen::VectorXd x(c.size());
  for (Eigen::Index k = 0; k < c.size(); ++k) {
    double lo = -std::abs(c[k]) - 1.0, hi = std::abs(c[k]) + 1.0;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (mid * mid * mid + mid < c[k] ? lo : hi) = mid;
    }
    x[k] = 0.5 * (lo + hi);
  }
  return x;
}

const Eigen::VectorXd kC = (Eigen::VectorXd(4) << 0.5, -2.0, 10.0, 30.0).finished();

TEST(NewtonSolver, ConvergesOnTheProblemsCriterionQuadratically) {
  Cubic cubic(kC);
  solve::NewtonSolver newton(solve::SolverSettings{}, 50, 10);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const solve::NewtonReport report = newton.solve(cubic, x);
  ASSERT_TRUE(report.converged) << report.reason;
  EXPECT_EQ(report.reason, "CONVERGED_FNORM_ABS");
  EXPECT_LE(cubic.history.back(), 1e-12);
  EXPECT_GT(cubic.history.end()[-2], 1e-12);  // it stopped at the first iterate below the target
  EXPECT_LT((x - roots(kC)).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_EQ(report.iterations + 1, static_cast<int>(cubic.history.size()));
  EXPECT_EQ(cubic.solves, report.iterations);  // one linear solve a Newton iteration
  // Quadratic at the end: the last reduction is far beyond linear (|r_k+1| <= C |r_k|^2 with C ~ 1).
  const auto n = cubic.history.size();
  ASSERT_GE(n, 3u);
  EXPECT_LT(cubic.history[n - 1], 10.0 * cubic.history[n - 2] * cubic.history[n - 2]);
  std::printf("%d Newton iterations, last residuals %.2e %.2e %.2e\n", report.iterations, cubic.history[n - 3],
              cubic.history[n - 2], cubic.history[n - 1]);
}

TEST(NewtonSolver, StartsConvergedWithoutAnIteration) {
  Cubic cubic(kC);
  solve::NewtonSolver newton(solve::SolverSettings{}, 50, 10);
  Eigen::VectorXd x = roots(kC);
  const solve::NewtonReport report = newton.solve(cubic, x);
  EXPECT_TRUE(report.converged);
  EXPECT_EQ(report.iterations, 0);
  EXPECT_EQ(cubic.solves, 0);
}

TEST(NewtonSolver, TheMethodIsChosenByTheOptions) {
  // SNES's trust region instead of the line search, from the scenario's options text.
  solve::SolverSettings s;
  s.options = "-snes_type newtontr";
  Cubic cubic(kC);
  solve::NewtonSolver newton(s, 50, 10);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const solve::NewtonReport report = newton.solve(cubic, x);
  ASSERT_TRUE(report.converged) << report.reason;
  EXPECT_LT((x - roots(kC)).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(NewtonSolver, TheIterationLimitIsAFailureNotAConvergence) {
  Cubic cubic(kC);
  solve::NewtonSolver newton(solve::SolverSettings{}, 2, 10);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const solve::NewtonReport report = newton.solve(cubic, x);
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.reason, "DIVERGED_MAX_IT");
  EXPECT_EQ(report.iterations, 2);
}

TEST(NewtonSolver, AFailedLinearSolveStopsWithItsMessage) {
  Cubic cubic(kC);
  cubic.fail_solve = true;
  solve::NewtonSolver newton(solve::SolverSettings{}, 50, 10);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const solve::NewtonReport report = newton.solve(cubic, x);
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.reason, "DIVERGED_LINEAR_SOLVE");
  EXPECT_EQ(report.message, "the test's solver refused");
}

// A scheme retries a failed step with a smaller one through the same solver: the failure of the first
// solve must not stay with it (PETSc keeps a preconditioner's failed reason until it is reset).
TEST(NewtonSolver, ASolveAfterAFailedLinearSolveStartsAfresh) {
  Cubic cubic(kC);
  cubic.fail_solve = true;
  solve::NewtonSolver newton(solve::SolverSettings{}, 50, 10);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  ASSERT_EQ(newton.solve(cubic, x).reason, "DIVERGED_LINEAR_SOLVE");
  cubic.fail_solve = false;
  x.setZero();
  const solve::NewtonReport report = newton.solve(cubic, x);
  EXPECT_TRUE(report.converged) << report.reason << ": " << report.message;
}

TEST(NewtonSolver, AStateOutsideTheDomainShortensTheStep) {
  // From 0 the first full Newton step reaches x_4 = 30 (the Jacobian there is 1): outside |x| <= 5. The
  // line search takes a shorter step inside, as it would for a residual that grew.
  Cubic cubic(kC);
  cubic.refuse_beyond = 5.0;
  solve::NewtonSolver newton(solve::SolverSettings{}, 50, 10);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const solve::NewtonReport report = newton.solve(cubic, x);
  ASSERT_TRUE(report.converged) << report.reason;
  EXPECT_GT(cubic.refused, 0);
  EXPECT_LT((x - roots(kC)).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(NewtonSolver, AStartOutsideTheDomainStopsTheSolve) {
  Cubic cubic(kC);
  cubic.refuse_beyond = 0.5;
  solve::NewtonSolver newton(solve::SolverSettings{}, 50, 10);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(4, 1.0);
  const solve::NewtonReport report = newton.solve(cubic, x);
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.reason, "DIVERGED_FUNCTION_DOMAIN");
  EXPECT_EQ(report.iterations, 0);
}

TEST(NewtonSolver, ALineSearchThatFindsNoDecreaseIsAFailure) {
  // The root x_4 = 3.0 lies outside |x| <= 2: every step towards it ends outside, or does not reduce
  // |R| enough, until the backtracks run out.
  Cubic cubic(kC);
  cubic.refuse_beyond = 2.0;
  solve::NewtonSolver newton(solve::SolverSettings{}, 50, 3);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const solve::NewtonReport report = newton.solve(cubic, x);
  EXPECT_FALSE(report.converged);
  std::printf("reason %s after %d iterations\n", report.reason.c_str(), report.iterations);
  EXPECT_TRUE(report.reason == "DIVERGED_LINE_SEARCH" || report.reason == "DIVERGED_FUNCTION_DOMAIN") << report.reason;
}

TEST(NewtonSolver, TheSolverIsReusedForSystemsOfOtherSizes) {
  solve::NewtonSolver newton(solve::SolverSettings{}, 50, 10);
  for (int size : {4, 2, 4}) {
    const Eigen::VectorXd c = kC.head(size);
    Cubic cubic(c);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(size);
    ASSERT_TRUE(newton.solve(cubic, x).converged);
    EXPECT_LT((x - roots(c)).lpNorm<Eigen::Infinity>(), 1e-12);
  }
}

}  // namespace

namespace {

// Eisenstat and Walker's second choice as solve::Forcing states it: the tight `enough` at the start,
// then gamma (|F_k| / |F_{k-1}|)^alpha, the floor `enough`, the cap eta_max, and `enough` itself where
// the residual fell by less than kSlow. Every expected value is
// computed from the formula, to rounding.
TEST(Forcing, FollowsEisenstatWalkersSecondChoice) {
  using solve::Forcing;
  Forcing f;
  EXPECT_EQ(f.next(10.0, 1e-9), 1e-9);  // the first solve: tight
  // The residual fell 100 times: gamma 0.01^alpha = 9e-5.
  EXPECT_NEAR(f.next(0.1, 1e-9), Forcing::kGamma * std::pow(0.01, Forcing::kAlpha), 1e-15);
  // Fell 1e4 times: gamma 1e-4^alpha = 9e-9, below the floor 1e-5, which wins.
  EXPECT_EQ(f.next(1e-5, 1e-5), 1e-5);
  // Fell 2.5 times: gamma 0.4^alpha = 0.144, capped.
  EXPECT_EQ(f.next(4e-6, 1e-9), Forcing::kMax);
  // A floor beyond the cap (nearly converged already): the cap.
  Forcing g;
  EXPECT_EQ(g.next(1.0, 0.5), Forcing::kMax);
  EXPECT_EQ(g.next(1.0, 0.5), Forcing::kMax);  // and where Newton slowed down
  // Fell 10 times: gamma 0.1^alpha = 0.009.
  EXPECT_NEAR(g.next(0.1, 1e-9), Forcing::kGamma * std::pow(0.1, Forcing::kAlpha), 1e-15);
  // Fell by less than kSlow (0.6 of the last): Newton has slowed down, the tight forcing `enough`.
  EXPECT_EQ(g.next(0.06, 1e-7), 1e-7);
  // Fell 10 times again: back to gamma 0.1^alpha.
  EXPECT_NEAR(g.next(0.006, 1e-7), Forcing::kGamma * std::pow(0.1, Forcing::kAlpha), 1e-15);
}

}  // namespace
