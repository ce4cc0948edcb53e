#include "solve/linear_solver.hpp"

// GCC 12 reports a null dereference inside Eigen's sparse storage after inlining (a false positive:
// the pointer is checked by the size it comes with); Eigen is a system header for everything else.
#pragma GCC diagnostic ignored "-Wnull-dereference"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseLU>
#include <fmt/format.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace mfsoil::solve {
namespace {

double relative_residual(const SparseMatrix& a, const Eigen::VectorXd& b, const Eigen::VectorXd& x) {
  const double nb = b.norm();
  return nb > 0.0 ? (a * x - b).norm() / nb : (a * x).norm();
}

using SparseLu = Eigen::SparseLU<SparseMatrix, Eigen::COLAMDOrdering<int>>;

class SparseLuSolver final : public LinearSolver {
 public:
  std::string_view name() const override { return "lu"; }
  SolveReport solve(const SparseMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                    const SparseMatrix* /*preconditioner*/) override {
    SolveReport report;
    // The pattern changes whenever the neighbours do, so the symbolic analysis is redone every time.
    lu_.analyzePattern(a);
    lu_.factorize(a);
    if (lu_.info() != Eigen::Success) {
      report.message = "sparse LU factorisation failed: " + lu_.lastErrorMessage();
      return report;
    }
    x = lu_.solve(b);
    report.relative_residual = relative_residual(a, b, x);
    report.ok = lu_.info() == Eigen::Success && x.allFinite();
    if (!report.ok) report.message = "sparse LU solve gave a non-finite solution";
    return report;
  }

 private:
  SparseLu lu_;
};

using Ilut = Eigen::IncompleteLUT<double, int>;
void configure(SparseLu&) {}
void configure(Ilut& ilut) {
  ilut.setDroptol(1e-4);
  ilut.setFillfactor(4);
}

// Eigen's iterative solvers factor their preconditioner from the operator in compute(); this one is
// factored beforehand from a separate matrix, and compute() leaves it alone.
template <typename Factorisation>
class SeparatePreconditioner {
 public:
  using StorageIndex = int;
  enum { ColsAtCompileTime = Eigen::Dynamic, MaxColsAtCompileTime = Eigen::Dynamic };
  template <typename M> SeparatePreconditioner& analyzePattern(const M&) { return *this; }
  template <typename M> SeparatePreconditioner& factorize(const M&) { return *this; }
  template <typename M> SeparatePreconditioner& compute(const M&) { return *this; }
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const { return factorisation_->solve(b); }
  Eigen::ComputationInfo info() const { return factorisation_->info(); }
  void use(Factorisation* f) { factorisation_ = f; }

 private:
  Factorisation* factorisation_ = nullptr;
};

template <typename Factorisation>
class BicgstabSolver final : public LinearSolver {
 public:
  BicgstabSolver(std::string name, double tolerance, int max_iterations) : name_(std::move(name)) {
    configure(factorisation_);
    solver_.setTolerance(tolerance);
    solver_.setMaxIterations(max_iterations);
  }
  std::string_view name() const override { return name_; }
  void set_tolerance(double relative_residual) override { solver_.setTolerance(relative_residual); }
  SolveReport solve(const SparseMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                    const SparseMatrix* preconditioner) override {
    SolveReport report;
    factorisation_.compute(preconditioner != nullptr ? *preconditioner : a);
    if (factorisation_.info() != Eigen::Success) {
      report.message = "the preconditioner's factorisation failed";
      return report;
    }
    solver_.preconditioner().use(&factorisation_);
    solver_.compute(a);
    x = solver_.solveWithGuess(b, x);
    report.iterations = static_cast<int>(solver_.iterations());
    report.relative_residual = relative_residual(a, b, x);
    report.ok = solver_.info() == Eigen::Success && x.allFinite();
    if (!report.ok) {
      report.message = fmt::format("BiCGSTAB did not converge in {} iterations (relative residual {:.3g})",
                                   report.iterations, report.relative_residual);
    }
    return report;
  }

 private:
  std::string name_;
  Factorisation factorisation_;
  Eigen::BiCGSTAB<SparseMatrix, SeparatePreconditioner<Factorisation>> solver_;
};

}  // namespace

std::unique_ptr<LinearSolver> make_gmres_amg(double tolerance, int max_iterations, const PreconditionerOptions& amg);
std::unique_ptr<LinearSolver> make_gmres_ilu(std::string name, double tolerance, int max_iterations,
                                             const PreconditionerOptions& options);

SolveReport LinearSolver::solve_operator(const LinearOperator&, const Eigen::VectorXd&, Eigen::VectorXd&,
                                         const SparseMatrix&, bool) {
  SolveReport report;
  report.message = fmt::format("the linear solver '{}' needs an assembled matrix", name());
  return report;
}

SolveReport LinearSolver::setup_preconditioner(const SparseMatrix&) {
  SolveReport report;
  report.message = fmt::format("the linear solver '{}' has no preconditioner of its own", name());
  return report;
}

void LinearSolver::apply_preconditioner(const Eigen::VectorXd&, Eigen::VectorXd&) {
  throw std::logic_error(fmt::format("the linear solver '{}' has no preconditioner of its own", name()));
}

const std::vector<std::string>& linear_solver_kinds() {
  static const std::vector<std::string> kinds{"lu", "bicgstab", "bicgstab-ilut", "gmres-amg", "gmres-ilu", "gmres-ilut"};
  return kinds;
}

std::unique_ptr<LinearSolver> make_linear_solver(std::string_view kind, double tolerance, int max_iterations,
                                                 PreconditionerOptions amg) {
  if (kind == "lu") return std::make_unique<SparseLuSolver>();
  if (kind == "bicgstab") return std::make_unique<BicgstabSolver<SparseLu>>("bicgstab", tolerance, max_iterations);
  if (kind == "bicgstab-ilut") {
    return std::make_unique<BicgstabSolver<Ilut>>("bicgstab-ilut", tolerance, max_iterations);
  }
  if (kind == "gmres-amg") return make_gmres_amg(tolerance, max_iterations, amg);
  if (kind == "gmres-ilu" || kind == "gmres-ilut") {
    PreconditionerOptions ilu = amg;
    ilu.ilu_type = kind == "gmres-ilu" ? 0 : 1;
    ilu.ilu_level = 0;
    return make_gmres_ilu(std::string(kind), tolerance, max_iterations, ilu);
  }
  throw std::invalid_argument(fmt::format(
      "unknown linear solver '{}' (expected 'lu', 'bicgstab', 'bicgstab-ilut', 'gmres-amg', 'gmres-ilu' or 'gmres-ilut')", kind));
}

}  // namespace mfsoil::solve
