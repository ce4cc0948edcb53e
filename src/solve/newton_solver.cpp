#include "solve/newton_solver.hpp"

#include <fmt/format.h>
#include <petscsnes.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "solve/petsc.hpp"
#include "solve/petsc_calls.hpp"

namespace mfsoil::solve {

using petsc::check;
using petsc::copy_in;
using petsc::copy_out;
using petsc::Options;

double Forcing::next(double norm, double enough) {
  const double ratio = previous_norm_ > 0.0 ? norm / previous_norm_ : 0.0;
  previous_norm_ = norm;
  if (ratio == 0.0 || ratio > kSlow) return std::min(enough, kMax);
  return std::min(std::max(kGamma * std::pow(ratio, kAlpha), enough), kMax);
}

struct NewtonSolver::Impl {
  SolverSettings settings;
  int max_iterations = 0, max_backtracks = 0;
  std::unique_ptr<Options> options;
  SNES snes = nullptr;
  Mat jacobian = nullptr;  // a MATSHELL: the problem's J u
  Vec x = nullptr, f = nullptr;
  Eigen::Index rows = 0;
  int block = 1;

  // During a solve.
  NonlinearProblem* problem = nullptr;
  std::exception_ptr failure;
  std::string linear_message;
  Eigen::VectorXd in, out;

  ~Impl() { release(); }

  void release() {
    if (!petsc::running()) return;
    SNESDestroy(&snes);
    MatDestroy(&jacobian);
    VecDestroy(&x);
    VecDestroy(&f);
    options.reset();
    rows = 0;
  }

  // Runs a callback's body, keeping what it throws for solve() to rethrow (PETSc's C frames in between
  // must not see it; petsc::kept_from_callback).
  template <typename Body>
  PetscErrorCode guarded(Body&& body) {
    try {
      body();
    } catch (...) {
      failure = petsc::kept_from_callback();
      return PETSC_ERR_USER;
    }
    return 0;
  }

  static Impl& of(void* context) { return *static_cast<Impl*>(context); }

  // On several ranks SNES's vectors are distributed (in the problem's blocks: owned_rows) and the
  // problem's are whole: every callback gathers its input whole on every rank (petsc::copy_out), the
  // problem computes the rows this rank owns, and each rank keeps those (petsc::copy_in).

  static PetscErrorCode function(SNES snes, Vec x, Vec f, void* context) {
    Impl& self = of(context);
    return self.guarded([&] {
      copy_out(x, self.in);
      // Each rank computes its rows alone (the law at its own points), so that what one meets there the
      // others learn here, where all meet: outside the domain at one rank's rows is outside for all
      // (SNES's domain error is not shared), and an exception one rank threw is thrown on every rank, as
      // a std::runtime_error naming that rank (the first that threw), so that all take one way out (the
      // run fails, keeping its last good state). On one rank the exception itself.
      enum Outcome { computed, outside, threw };
      int outcome = computed;
      std::exception_ptr thrown;
      std::string told;
      try {
        outcome = self.problem->residual(self.in, self.out) ? computed : outside;
      } catch (const std::exception& e) {
        outcome = threw, thrown = std::current_exception();
        told = fmt::format("rank {} of {}: {}", rank(), ranks(), e.what());
      } catch (...) {
        outcome = threw, thrown = std::current_exception();
        told = fmt::format("rank {} of {}: an exception of unknown type", rank(), ranks());
      }
      outcome = largest_of_ranks(outcome);
      if (outcome == threw) {
        if (ranks() == 1) std::rethrow_exception(thrown);
        long unused = 0;
        first_told_of_ranks(told, unused);
        throw std::runtime_error(told);
      }
      if (outcome == outside) {
        check(SNESSetFunctionDomainError(snes));
        return;
      }
      if (self.out.size() != self.in.size()) throw std::logic_error("a residual of the wrong size");
      copy_in(self.out, f);
    });
  }
  static PetscErrorCode linearise(SNES, Vec x, Mat, Mat, void* context) {
    Impl& self = of(context);
    return self.guarded([&] {
      copy_out(x, self.in);
      self.problem->linearise(self.in);
    });
  }
  static PetscErrorCode multiply(Mat m, Vec u, Vec y) {
    void* context = nullptr;
    MatShellGetContext(m, &context);
    Impl& self = of(context);
    return self.guarded([&] {
      copy_out(u, self.in);
      {
        const petsc::ProgramAction timed;
        self.problem->apply_jacobian(self.in, self.out);
      }
      copy_in(self.out, y);
    });
  }
  static PetscErrorCode solve_linearised(PC pc, Vec b, Vec y) {
    void* context = nullptr;
    PCShellGetContext(pc, &context);
    Impl& self = of(context);
    return self.guarded([&] {
      copy_out(b, self.in);
      self.out = Eigen::VectorXd::Zero(self.in.size());
      const SolveReport solved = self.problem->solve_linearised(self.in, self.out);
      if (!solved.ok) {
        // KSP "preonly" turns it into KSP_DIVERGED_PC_FAILED, and SNES into DIVERGED_LINEAR_SOLVE.
        self.linear_message = solved.message;
        check(PCSetFailedReason(pc, PC_SUBPC_ERROR));
        self.out.setZero();
      }
      copy_in(self.out, y);
    });
  }
  static PetscErrorCode test(SNES snes, PetscInt iteration, PetscReal, PetscReal, PetscReal fnorm,
                             SNESConvergedReason* reason, void* context) {
    Impl& self = of(context);
    *reason = SNES_CONVERGED_ITERATING;
    return self.guarded([&] {
      Vec r = nullptr;
      check(SNESGetFunction(snes, &r, nullptr, nullptr));
      copy_out(r, self.in);
      PetscInt limit = 0;
      check(SNESGetTolerances(snes, nullptr, nullptr, nullptr, &limit, nullptr));
      if (PetscIsInfOrNanReal(fnorm))
        *reason = SNES_DIVERGED_FNORM_NAN;
      else if (self.problem->converged(self.in))
        *reason = SNES_CONVERGED_FNORM_ABS;
      else if (iteration >= limit)
        *reason = SNES_DIVERGED_MAX_IT;
    });
  }

  // The SNES of a system of n unknowns in blocks of `unknowns` (a point's), from the defaults, the
  // scenario's options and the command line.
  void prepare(Eigen::Index n, int unknowns) {
    if (snes != nullptr && n == rows && unknowns == block) return;
    release();
    // Backtracking (Armijo with a cubic model of |R|^2): the Jacobian of a rate-independent law jumps
    // where a point's stretching turns, so that a full Newton step can overshoot.
    std::vector<petsc::OptionsText> texts{{"-snes_type newtonls -snes_linesearch_type bt", ""}};
    if (!settings.options.empty()) texts.push_back({settings.options, "solver.options"});
    options = std::make_unique<Options>(texts);
    const Options::Scope scope(*options);
    rows = n;
    block = unknowns;
    const auto size = static_cast<PetscInt>(n);
    check(VecCreate(PETSC_COMM_WORLD, &x));
    check(VecSetSizes(x, petsc::owned_rows(PETSC_COMM_WORLD, size, block), size));
    check(VecSetType(x, VECSTANDARD));
    check(VecDuplicate(x, &f));
    PetscInt local = 0;
    check(VecGetLocalSize(x, &local));
    check(MatCreateShell(PETSC_COMM_WORLD, local, local, size, size, this, &jacobian));
    check(MatShellSetOperation(jacobian, MATOP_MULT, reinterpret_cast<void (*)(void)>(&Impl::multiply)));
    check(SNESCreate(PETSC_COMM_WORLD, &snes));
    check(SNESSetFunction(snes, f, &Impl::function, this));
    check(SNESSetJacobian(snes, jacobian, jacobian, &Impl::linearise, this));
    check(SNESSetConvergenceTest(snes, &Impl::test, this, nullptr));
    // stol 0: the problem's criterion alone ends the iteration (SNES would otherwise call a tiny
    // step "converged").
    check(SNESSetTolerances(snes, PETSC_DEFAULT, PETSC_DEFAULT, 0.0, max_iterations, PETSC_DEFAULT));
    KSP ksp = nullptr;
    check(SNESGetKSP(snes, &ksp));
    // The pass-through: its own options only under the prefix step_, so that the command line's -ksp_*
    // and -pc_* reach the schemes' solvers and not this one.
    check(KSPSetOptionsPrefix(ksp, "step_"));
    check(KSPSetType(ksp, KSPPREONLY));
    PC pc = nullptr;
    check(KSPGetPC(ksp, &pc));
    check(PCSetType(pc, PCSHELL));
    check(PCShellSetContext(pc, this));
    check(PCShellSetApply(pc, &Impl::solve_linearised));
    check(PCShellSetName(pc, "the step's linear solve"));
    SNESLineSearch search = nullptr;
    check(SNESGetLineSearch(snes, &search));
    check(SNESLineSearchSetTolerances(search, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT,
                                      max_backtracks));
    check(SNESSetFromOptions(snes));
  }
};

NewtonSolver::NewtonSolver(SolverSettings settings, int max_iterations, int max_backtracks)
    : impl_(std::make_unique<Impl>()) {
  if (max_iterations < 1) throw std::invalid_argument("Newton: the iteration limit must be at least 1");
  impl_->settings = std::move(settings);
  impl_->max_iterations = max_iterations;
  impl_->max_backtracks = max_backtracks;
}

NewtonSolver::~NewtonSolver() = default;

NewtonReport NewtonSolver::solve(NonlinearProblem& problem, Eigen::VectorXd& x) {
  Impl& s = *impl_;
  s.prepare(x.size(), problem.unknowns_per_point());
  const Options::Scope scope(*s.options);
  s.problem = &problem;
  s.failure = nullptr;
  s.linear_message.clear();
  // A failed linear solve of an earlier solve (a step retried with a smaller one) stays as the
  // pass-through's failed reason until reset, and would fail this one at once.
  KSP ksp = nullptr;
  PC pc = nullptr;
  check(SNESGetKSP(s.snes, &ksp));
  check(KSPGetPC(ksp, &pc));
  check(PCSetFailedReason(pc, PC_NOERROR));
  copy_in(x, s.x);
  const PetscErrorCode code = SNESSolve(s.snes, nullptr, s.x);
  s.problem = nullptr;
  if (s.failure) std::rethrow_exception(std::exchange(s.failure, nullptr));
  check(code);
  copy_out(s.x, x);
  NewtonReport report;
  SNESConvergedReason reason = SNES_CONVERGED_ITERATING;
  check(SNESGetConvergedReason(s.snes, &reason));
  PetscInt iterations = 0;
  check(SNESGetIterationNumber(s.snes, &iterations));
  report.iterations = static_cast<int>(iterations);
  report.converged = reason == SNES_CONVERGED_FNORM_ABS;
  report.reason = SNESConvergedReasons[reason];
  if (reason == SNES_DIVERGED_LINEAR_SOLVE) report.message = s.linear_message;
  return report;
}

}  // namespace mfsoil::solve
