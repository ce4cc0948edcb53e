// "gmres-amg", "gmres-ilu", "gmres-ilut": restarted GMRES (solve/gmres.hpp) on an operator,
// right-preconditioned by one V-cycle of hypre's BoomerAMG or one application of hypre's incomplete LU,
// built from a (compact) matrix.
#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <HYPRE_utilities.h>
#include <mpi.h>
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/QR>

#include "solve/gmres.hpp"
#include "solve/linear_solver.hpp"

namespace mfsoil::solve {
namespace {

// hypre needs MPI (Debian builds it with OpenMPI) and its own initialisation, once per process: done
// here on first use, so that programs and tests that never use AMG do not pay for it and run without
// mpirun (one rank, MPI's singleton start). MPI is finalised at exit only if it was started here.
//
// Under AddressSanitizer the allocations of MPI_Init and MPI_Finalize are hidden from LeakSanitizer:
// OpenMPI keeps them until exit by design, and many come from its plug-ins, which MPI_Finalize unloads
// before the leak check, so that no suppression by library name can match them (scripts/lsan.supp
// covers the rest).
#if defined(__SANITIZE_ADDRESS__)
struct HiddenFromLeakCheck {
  HiddenFromLeakCheck() { __lsan_disable(); }
  ~HiddenFromLeakCheck() { __lsan_enable(); }
};
#else
struct HiddenFromLeakCheck {};
#endif

void start_hypre() {
  static std::once_flag once;
  std::call_once(once, [] {
    [[maybe_unused]] const HiddenFromLeakCheck hidden;
    int started = 0;
    MPI_Initialized(&started);
    if (!started) {
      MPI_Init(nullptr, nullptr);
      std::atexit([] {
        int finalised = 0;
        MPI_Finalized(&finalised);
        if (finalised) return;
        [[maybe_unused]] const HiddenFromLeakCheck hidden_at_exit;
        HYPRE_Finalize();
        MPI_Finalize();
      });
    }
    HYPRE_Init();
  });
}

bool mpi_running() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  return !finalised;
}

// Thrown out of the outer GMRES when an inner solve fails (GmresAmg::precondition).
struct InnerSolveFailed : std::runtime_error {
  InnerSolveFailed(const std::string& what, int outer) : std::runtime_error(what), outer_iterations(outer) {}
  int outer_iterations;
};

// The preconditioners of hypre that GMRES can use: one V-cycle of BoomerAMG, or one application of
// hypre's (global, on one rank) incomplete LU.
enum class Preconditioner { amg, ilu };

class GmresAmg final : public LinearSolver {
 public:
  GmresAmg(Preconditioner kind, std::string name, double tolerance, int max_iterations,
           const PreconditionerOptions& amg)
      : kind_(kind), name_(std::move(name)), tolerance_(tolerance), max_iterations_(max_iterations), options_(amg) {
    start_hypre();
  }
  ~GmresAmg() override { release(); }
  GmresAmg(const GmresAmg&) = delete;
  GmresAmg& operator=(const GmresAmg&) = delete;

  std::string_view name() const override { return name_; }
  bool matrix_free() const override { return true; }
  void set_tolerance(double relative_residual) override { tolerance_ = relative_residual; }

  SolveReport solve(const SparseMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                    const SparseMatrix* preconditioner) override {
    const LinearOperator op = [&a](const Eigen::VectorXd& in, Eigen::VectorXd& out) { out.noalias() = a * in; };
    return solve_operator(op, b, x, preconditioner != nullptr ? *preconditioner : a, false);
  }

  SolveReport solve_operator(const LinearOperator& a, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                             const SparseMatrix& preconditioner, bool reuse_preconditioner) override {
    SolveReport report;
    if (!reuse_preconditioner || !ready_ || size_ != preconditioner.rows()) {
      const auto start = std::chrono::steady_clock::now();
      const bool ok = setup(preconditioner, report.message);
      report.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (!ok) return report;
    }
    const LinearOperator m = [this](const Eigen::VectorXd& y, Eigen::VectorXd& z) { precondition(y, z); };
    const bool inner = options_.inner_tolerance > 0.0;
    inner_iterations_ = 0;
    applications_ = 0;
    SolveReport solved;
    try {
      solved = gmres(a, m, b, x, {tolerance_, max_iterations_, options_.restart, inner}, name_);
    } catch (const InnerSolveFailed& failed) {
      solved.message = failed.what();
      solved.iterations = failed.outer_iterations;
    }
    solved.setup_seconds = report.setup_seconds;
    solved.inner_iterations = inner_iterations_;
    return solved;
  }

  void set_near_null_space(Eigen::MatrixXd modes) override { modes_ = std::move(modes); }

  SolveReport setup_preconditioner(const SparseMatrix& matrix) override {
    SolveReport report;
    const auto start = std::chrono::steady_clock::now();
    report.ok = setup(matrix, report.message);
    report.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return report;
  }
  void apply_preconditioner(const Eigen::VectorXd& y, Eigen::VectorXd& z) override {
    if (!ready_) throw std::logic_error(name_ + ": apply_preconditioner before setup_preconditioner");
    precondition(y, z);
  }

 private:
  bool setup(const SparseMatrix& p, std::string& message) {
    release();
    if (p.rows() != p.cols()) {
      message = "the AMG preconditioner's matrix is not square";
      return false;
    }
    size_ = static_cast<int>(p.rows());
    if (!set_up_deflation(p, message)) return false;
    if (deflate_ || options_.inner_tolerance > 0.0) matrix_copy_ = p;
    // Rows whose diagonal is negative (traction conditions, FPM's pressure rows) are turned over: AMG's
    // strength of connection and its smoothers assume a positive diagonal; the sign changes neither the
    // solution nor the residual's norm.
    sign_ = Eigen::VectorXd::Ones(size_);
    for (int i = 0; i < size_; ++i)
      if (p.coeff(i, i) < 0.0) sign_[i] = -1.0;
    const Eigen::SparseMatrix<double, Eigen::RowMajor, int> rows = sign_.asDiagonal() * p;
    std::vector<HYPRE_Int> row_index(static_cast<std::size_t>(size_)), counts(static_cast<std::size_t>(size_));
    std::iota(row_index.begin(), row_index.end(), 0);
    for (int i = 0; i < size_; ++i) counts[static_cast<std::size_t>(i)] = rows.outerIndexPtr()[i + 1] - rows.outerIndexPtr()[i];
    const MPI_Comm comm = MPI_COMM_SELF;
    HYPRE_IJMatrixCreate(comm, 0, size_ - 1, 0, size_ - 1, &matrix_);
    HYPRE_IJMatrixSetObjectType(matrix_, HYPRE_PARCSR);
    HYPRE_IJMatrixSetRowSizes(matrix_, counts.data());
    HYPRE_IJMatrixInitialize(matrix_);
    HYPRE_IJMatrixSetValues(matrix_, size_, counts.data(), row_index.data(), rows.innerIndexPtr(), rows.valuePtr());
    HYPRE_IJMatrixAssemble(matrix_);
    HYPRE_IJMatrixGetObject(matrix_, reinterpret_cast<void**>(&parcsr_));
    for (HYPRE_IJVector* v : {&rhs_, &sol_}) {
      HYPRE_IJVectorCreate(comm, 0, size_ - 1, v);
      HYPRE_IJVectorSetObjectType(*v, HYPRE_PARCSR);
      HYPRE_IJVectorInitialize(*v);
      HYPRE_IJVectorAssemble(*v);
    }
    HYPRE_IJVectorGetObject(rhs_, reinterpret_cast<void**>(&par_rhs_));
    HYPRE_IJVectorGetObject(sol_, reinterpret_cast<void**>(&par_sol_));
    indices_ = std::move(row_index);
    zeros_.assign(static_cast<std::size_t>(size_), 0.0);

    if (kind_ == Preconditioner::ilu) {
      HYPRE_ILUCreate(&amg_);
      HYPRE_ILUSetType(amg_, options_.ilu_type);
      HYPRE_ILUSetLevelOfFill(amg_, options_.ilu_level);
      HYPRE_ILUSetDropThreshold(amg_, options_.ilu_drop);
      HYPRE_ILUSetMaxNnzPerRow(amg_, options_.ilu_row_entries);
      HYPRE_ILUSetMaxIter(amg_, 1);
      HYPRE_ILUSetTol(amg_, 0.0);
      HYPRE_ILUSetLocalReordering(amg_, 1);  // reverse Cuthill-McKee: less fill, a better factor
      const HYPRE_Int error = HYPRE_ILUSetup(amg_, parcsr_, par_rhs_, par_sol_);
      if (error != 0) {
        HYPRE_ClearAllErrors();
        message = fmt::format("hypre's ILU setup failed (hypre error {})", error);
        release();
        return false;
      }
      ready_ = true;
      return true;
    }
    HYPRE_BoomerAMGCreate(&amg_);
    HYPRE_BoomerAMGSetPrintLevel(amg_, 0);
    // A preconditioner: one V-cycle from a zero guess, a fixed linear operator, so plain (not flexible)
    // GMRES applies.
    HYPRE_BoomerAMGSetMaxIter(amg_, 1);
    HYPRE_BoomerAMGSetTol(amg_, 0.0);
    HYPRE_BoomerAMGSetStrongThreshold(amg_, options_.strong_threshold);
    if (options_.unknowns_per_point > 1) {
      HYPRE_BoomerAMGSetNumFunctions(amg_, options_.unknowns_per_point);
      if (options_.nodal > 0) HYPRE_BoomerAMGSetNodal(amg_, options_.nodal);
    }
    if (options_.relax_type >= 0) HYPRE_BoomerAMGSetRelaxType(amg_, options_.relax_type);
    if (options_.coarsen_type >= 0) HYPRE_BoomerAMGSetCoarsenType(amg_, options_.coarsen_type);
    if (options_.interp_type >= 0) HYPRE_BoomerAMGSetInterpType(amg_, options_.interp_type);
    if (options_.sweeps >= 0) HYPRE_BoomerAMGSetNumSweeps(amg_, options_.sweeps);
    if (options_.smooth_type >= 0) {
      HYPRE_BoomerAMGSetSmoothType(amg_, options_.smooth_type);
      HYPRE_BoomerAMGSetSmoothNumLevels(amg_, options_.smooth_levels);
      if (options_.smooth_type == 5) {
        HYPRE_BoomerAMGSetILUType(amg_, options_.ilu_type);
        HYPRE_BoomerAMGSetILULevel(amg_, options_.ilu_level);
        HYPRE_BoomerAMGSetILUDroptol(amg_, options_.ilu_drop);
        HYPRE_BoomerAMGSetILUMaxRowNnz(amg_, options_.ilu_row_entries);
      }
    }
    const HYPRE_Int error = HYPRE_BoomerAMGSetup(amg_, parcsr_, par_rhs_, par_sol_);
    if (error != 0) {
      HYPRE_ClearAllErrors();
      message = fmt::format("BoomerAMG setup failed (hypre error {})", error);
      release();
      return false;
    }
    ready_ = true;
    return true;
  }

  // The coarse space of the near-null modes Z: E = Z^T P Z, factored once per setup. Modes that the
  // caller gave for another size are an error of the caller's.
  bool set_up_deflation(const SparseMatrix& p, std::string& message) {
    deflate_ = modes_.cols() > 0;
    if (!deflate_) return true;
    if (modes_.rows() != p.rows()) {
      message = fmt::format("{}: {} near-null rows for a matrix of {}", name_, modes_.rows(), p.rows());
      return false;
    }
    modes_image_ = p * modes_;
    coarse_.compute(modes_.transpose() * modes_image_);
    return true;
  }

  // z = M^{-1} y. Without inner iterations: one cycle, and where modes are known the deflated cycle
  // z1 = Z E^{-1} Z^T y, z2 = z1 + B (y - P z1), z = z2 + Z E^{-1} Z^T (y - P z2) (B the V-cycle or ILU;
  // the two coarse corrections make it the multiplicative two-level method). With them: an inner GMRES
  // on P to inner_tolerance, preconditioned by that.
  void precondition(const Eigen::VectorXd& y, Eigen::VectorXd& z) {
    if (options_.inner_tolerance <= 0.0) {
      deflated_cycle(y, z);
      return;
    }
    const LinearOperator p = [this](const Eigen::VectorXd& in, Eigen::VectorXd& out) { out.noalias() = matrix_copy_ * in; };
    const LinearOperator m = [this](const Eigen::VectorXd& in, Eigen::VectorXd& out) { deflated_cycle(in, out); };
    z = Eigen::VectorXd::Zero(y.size());
    const SolveReport inner =
        gmres(p, m, y, z, {options_.inner_tolerance, options_.inner_max_iterations, options_.inner_max_iterations});
    inner_iterations_ += inner.iterations;
    ++applications_;
    // Missing the inner tolerance a little only costs the outer (flexible) GMRES iterations; an inner solve
    // that does not even reach 1e-2 means the V-cycle does not work on this matrix (a distorted cloud's
    // compact matrix, docs/benchmarks.md), and the outer iterations would repeat it thousands of times.
    if (!(inner.relative_residual <= 1e-2)) {
      throw InnerSolveFailed(fmt::format("{}: the inner solve of the preconditioner's matrix did not converge (relative "
                                         "residual {:.3g} after {} iterations): BoomerAMG does not work on this matrix; "
                                         "on distorted clouds use gmres-ilut",
                                         name_, inner.relative_residual, inner.iterations),
                             applications_);
    }
  }

  void deflated_cycle(const Eigen::VectorXd& y, Eigen::VectorXd& z) {
    if (!deflate_) {
      cycle(y, z);
      return;
    }
    Eigen::VectorXd coarse = coarse_.solve(Eigen::VectorXd(modes_.transpose() * y));
    z.noalias() = modes_ * coarse;
    Eigen::VectorXd r = y - modes_image_ * coarse, dz;
    cycle(r, dz);
    z += dz;
    r = y - matrix_copy_ * z;
    coarse = coarse_.solve(Eigen::VectorXd(modes_.transpose() * r));
    z.noalias() += modes_ * coarse;
  }

  // One V-cycle from zero (or one ILU application) on the turned-over rows.
  void cycle(const Eigen::VectorXd& y, Eigen::VectorXd& z) {
    turned_ = sign_.cwiseProduct(y);
    // Values reach an assembled IJ vector only through a new Initialize ... Assemble.
    for (auto [v, values] : {std::pair{rhs_, turned_.data()}, std::pair{sol_, zeros_.data()}}) {
      HYPRE_IJVectorInitialize(v);
      HYPRE_IJVectorSetValues(v, size_, indices_.data(), values);
      HYPRE_IJVectorAssemble(v);
    }
    HYPRE_IJVectorGetObject(rhs_, reinterpret_cast<void**>(&par_rhs_));
    HYPRE_IJVectorGetObject(sol_, reinterpret_cast<void**>(&par_sol_));
    if (kind_ == Preconditioner::amg) HYPRE_BoomerAMGSolve(amg_, parcsr_, par_rhs_, par_sol_);
    else HYPRE_ILUSolve(amg_, parcsr_, par_rhs_, par_sol_);
    // A V-cycle that reports not reaching tolerance 0 in one iteration is the normal case here.
    HYPRE_ClearAllErrors();
    z.resize(size_);
    HYPRE_IJVectorGetValues(sol_, size_, indices_.data(), z.data());
  }

  void release() {
    if (!mpi_running()) return;
    if (amg_ != nullptr) {
      if (kind_ == Preconditioner::amg) HYPRE_BoomerAMGDestroy(amg_);
      else HYPRE_ILUDestroy(amg_);
    }
    if (matrix_ != nullptr) HYPRE_IJMatrixDestroy(matrix_);
    if (rhs_ != nullptr) HYPRE_IJVectorDestroy(rhs_);
    if (sol_ != nullptr) HYPRE_IJVectorDestroy(sol_);
    amg_ = nullptr;
    matrix_ = nullptr;
    rhs_ = sol_ = nullptr;
    ready_ = false;
  }

  Preconditioner kind_;
  std::string name_;
  double tolerance_;
  int max_iterations_;
  PreconditionerOptions options_;
  int size_ = 0;
  bool ready_ = false;
  HYPRE_IJMatrix matrix_ = nullptr;
  HYPRE_ParCSRMatrix parcsr_ = nullptr;
  HYPRE_IJVector rhs_ = nullptr, sol_ = nullptr;
  HYPRE_ParVector par_rhs_ = nullptr, par_sol_ = nullptr;
  HYPRE_Solver amg_ = nullptr;
  std::vector<HYPRE_Int> indices_;
  std::vector<double> zeros_;
  Eigen::VectorXd sign_, turned_;
  SparseMatrix matrix_copy_;         // P, for the inner iterations and the deflation
  Eigen::MatrixXd modes_, modes_image_;  // Z and P Z
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> coarse_;  // of E = Z^T P Z (rank-deficient allowed)
  bool deflate_ = false;
  int inner_iterations_ = 0;
  int applications_ = 0;  // of the preconditioner in this solve
};

}  // namespace

std::unique_ptr<LinearSolver> make_gmres_amg(double tolerance, int max_iterations, const PreconditionerOptions& amg) {
  return std::make_unique<GmresAmg>(Preconditioner::amg, "gmres-amg", tolerance, max_iterations, amg);
}
std::unique_ptr<LinearSolver> make_gmres_ilu(std::string name, double tolerance, int max_iterations,
                                             const PreconditionerOptions& options) {
  return std::make_unique<GmresAmg>(Preconditioner::ilu, std::move(name), tolerance, max_iterations, options);
}

}  // namespace mfsoil::solve
