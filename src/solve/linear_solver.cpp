#include "solve/linear_solver.hpp"

// GCC 12 reports a null dereference inside Eigen's sparse storage after inlining (a false positive:
// the pointer is checked by the size it comes with); Eigen is a system header for everything else.
#pragma GCC diagnostic ignored "-Wnull-dereference"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <exception>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include "solve/petsc.hpp"
#include "solve/petsc_calls.hpp"

namespace mfsoil::solve {
namespace {

using petsc::check;
using petsc::copy_in;
using petsc::copy_out;
using petsc::new_vector;
using petsc::Options;
using petsc::OptionsText;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The preset's PETSc options for a system of `points` points (docs/benchmarks.md: which converge, at
// what cost, and why these).
std::string preset_options(System system, std::string_view preset, std::size_t points) {
  if (preset == "auto") preset = points <= kDirectPoints ? "direct" : "gamg";
  // SuperLU: on this machine's clouds up to 1e3 points the fastest of PETSc's sparse LUs (MUMPS, UMFPACK,
  // PETSc's own), 1.8 times faster than MUMPS on SPARC's exact Jacobian (docs/benchmarks.md); but
  // sequential: on several ranks MUMPS, a parallel LU.
  const std::string lu =
      std::string("-pc_type lu -pc_factor_mat_solver_type ") + (ranks() > 1 ? "mumps" : "superlu");
  if (preset == "direct") return "-ksp_type preonly " + lu;
  // GMRES keeps up to 300 vectors: on distorted clouds the compact matrix's preconditioner leaves 100-200
  // iterations, and a shorter restart stagnates (PETSc allocates the vectors only as they are needed).
  const std::string krylov = "-ksp_type gmres -ksp_gmres_restart 300";
  // One Chebyshev step a level, not two, on SPARC's compact matrix: at 9 984 points 8 % more
  // iterations, each a quarter cheaper (the V-cycle's products with the matrix, beyond the caches
  // there, are most of an iteration), the step 10-25 % less CPU time; at 1 140 points the same time.
  // FPM's velocity-pressure matrix needs both (20 iterations a Newton iteration instead of 12).
  const std::string smoothing = system == System::velocity ? " -mg_levels_ksp_max_it 1" : "";
  if (preset == "gamg") return krylov + " -pc_type gamg -pc_gamg_sym_graph true -pc_gamg_agg_nsmooths 0" + smoothing;
  if (preset == "gmres-lu") return krylov + " " + lu;
  throw std::invalid_argument(fmt::format("unknown solver preset '{}'", preset));
}

// The texts of a solver's options database: the preset's (or the Newton solves' defaults), then the
// scenario's.
// fallen_back: "auto" has fallen back from "gamg" to "gmres-lu" (LinearSolver::solve).
std::vector<OptionsText> option_texts(System system, Role role, const SolverSettings& settings, std::size_t points,
                                      bool fallen_back) {
  std::vector<OptionsText> texts;
  // The Newton solves keep as many vectors as the presets' GMRES, for the same reason: SPARC's centred
  // solve on a jittered cloud of 576 points takes about 275 iterations a Newton iteration with the LU of
  // the compact matrix, and stalls at 1.5e-7 after 3000 with 200 vectors.
  if (role == Role::newton) texts.push_back({"-newton_ksp_type gmres -newton_ksp_gmres_restart 300", ""});
  else texts.push_back({preset_options(system, fallen_back ? "gmres-lu" : settings.preset, points), ""});
  if (!settings.options.empty()) texts.push_back({settings.options, "solver.options"});
  return texts;
}

// The options that watch a Krylov solve, not change it: its monitors, its converged reason and rate,
// its views.
bool watches_a_krylov_solve(std::string_view name) {
  return name.starts_with("ksp_monitor") || name.starts_with("ksp_view") || name.starts_with("ksp_converged_reason") ||
         name.starts_with("ksp_converged_rate");
}

// The Newton steps' Krylov solve (Role::newton) is where the step's linear work is done when it runs:
// SPARC's centred solve, which takes only the system solver's preconditioner (so the system's own
// Krylov solve never runs and never reports), FPM's Newton-Krylov steps. A user who types
// -ksp_converged_reason wants to see the solve that runs, so the options that watch a Krylov solve,
// given without the prefix, reach this one too (under the prefix, in the database in force), and count
// as used; given with the prefix too, the prefixed one is taken. The options that change a solve (-ksp_type,
// -ksp_rtol, -pc_type, ...) stay the system's: the Newton steps' solve takes its own only under the
// prefix, its preconditioner being the system's.
void watch_under(const std::string& prefix) {
  for (const auto& [name, value] : petsc::options_in_force()) {
    if (!watches_a_krylov_solve(name)) continue;
    const std::string plain = "-" + name, prefixed = "-" + prefix + name;
    PetscBool given = PETSC_FALSE;
    check(PetscOptionsHasName(nullptr, nullptr, prefixed.c_str(), &given));
    if (given) continue;
    check(PetscOptionsSetValue(nullptr, prefixed.c_str(), value.empty() ? nullptr : value.c_str()));
    check(PetscOptionsHasName(nullptr, nullptr, plain.c_str(), &given));  // counts as used
  }
}

// A copy of S a (a square, S = diag(sign), sign a PETSc vector of a's rows) in PETSc's compressed rows
// (AIJ), with the point's unknowns as a block; on several ranks each rank copies its own rows
// (petsc::owned_rows) of the a it holds (whose other rows it may have left empty). PETSc's copy is the
// only one: a's rows are PETSc's layout, and S is applied to PETSc's copy in place.
Mat to_petsc(MPI_Comm comm, const SparseMatrix& a, Vec sign, int block) {
  static_assert(std::is_same_v<PetscInt, SparseMatrix::StorageIndex>, "PETSc's indices are the matrices' own");
  SparseMatrix compressed;
  if (!a.isCompressed()) (compressed = a).makeCompressed();
  const SparseMatrix& rows = a.isCompressed() ? a : compressed;
  const auto n = static_cast<PetscInt>(a.rows());
  const Rows owned = petsc::owned_range(comm, n, block);
  const auto begin = static_cast<PetscInt>(owned.begin), local = static_cast<PetscInt>(owned.end - owned.begin);
  // The owned rows' starts, from 0.
  const PetscInt* outer = rows.outerIndexPtr() + begin;
  std::vector<PetscInt> starts(outer, outer + local + 1);
  for (PetscInt& k : starts) k -= outer[0];
  Mat m = nullptr;
  check(MatCreate(comm, &m));
  check(MatSetSizes(m, local, local, n, n));
  check(MatSetBlockSize(m, block));
  check(MatSetType(m, MATAIJ));
  // The call of the other type does nothing.
  check(MatSeqAIJSetPreallocationCSR(m, starts.data(), rows.innerIndexPtr() + outer[0], rows.valuePtr() + outer[0]));
  check(MatMPIAIJSetPreallocationCSR(m, starts.data(), rows.innerIndexPtr() + outer[0], rows.valuePtr() + outer[0]));
  check(MatDiagonalScale(m, sign, nullptr));
  // -mat_type (e.g. baij: the point's block stored whole, so that ILU and the smoothers invert 3 x 3 or
  // 4 x 4 blocks instead of single entries).
  char type[64] = "";
  PetscBool given = PETSC_FALSE;
  check(PetscOptionsGetString(nullptr, nullptr, "-mat_type", type, sizeof type, &given));
  if (given) check(MatConvert(m, type, MAT_INPLACE_MATRIX, &m));
  return m;
}


// The span of modes as a MatNullSpace (orthonormalised, dependent columns dropped: MatNullSpace wants
// an orthonormal basis), or nullptr for none; each rank holds `local` rows of its vectors, as of the
// matrix it is for.
MatNullSpace near_null_space(MPI_Comm comm, const Eigen::MatrixXd& modes, PetscInt local) {
  if (modes.cols() == 0) return nullptr;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(modes);
  const Eigen::Index rank = qr.rank();
  if (rank == 0) return nullptr;
  // The thin Q only (the full one is n x n).
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(modes.rows(), rank);
  std::vector<Vec> vecs(static_cast<std::size_t>(rank));
  for (Eigen::Index k = 0; k < rank; ++k) {
    Vec& v = vecs[static_cast<std::size_t>(k)];
    check(VecCreate(comm, &v));
    check(VecSetSizes(v, local, static_cast<PetscInt>(q.rows())));
    check(VecSetType(v, VECSTANDARD));
    copy_in(q.col(k), v);
  }
  MatNullSpace space = nullptr;
  const PetscErrorCode code = MatNullSpaceCreate(comm, PETSC_FALSE, static_cast<PetscInt>(rank), vecs.data(), &space);
  for (Vec& v : vecs) VecDestroy(&v);
  check(code);
  return space;
}

}  // namespace

const std::vector<std::string>& solver_presets() {
  static const std::vector<std::string> presets{"auto", "direct", "gamg", "gmres-lu"};
  return presets;
}

int unknowns_per_point(System system) { return system == System::velocity ? 3 : 4; }

namespace {

// "row r" or "column c" for the first row or column of a without entries, or empty; the same on every
// rank of comm, each of which holds (and reads) the rows it owns (petsc::owned_rows).
std::string first_empty_line(MPI_Comm comm, const SparseMatrix& a, int block) {
  const auto n = static_cast<PetscInt>(a.rows());
  const Rows owned = petsc::owned_range(comm, n, block);
  const auto begin = static_cast<PetscInt>(owned.begin), local = static_cast<PetscInt>(owned.end - owned.begin);
  PetscInt empty_row = n;
  std::vector<int> column_entries(static_cast<std::size_t>(a.cols()), 0);
  for (PetscInt k = begin; k < begin + local; ++k) {
    int entries = 0;
    for (SparseMatrix::InnerIterator e(a, k); e; ++e)
      if (e.value() != 0.0) ++entries, ++column_entries[static_cast<std::size_t>(e.col())];
    if (entries == 0) empty_row = std::min(empty_row, k);
  }
  MPI_Allreduce(MPI_IN_PLACE, &empty_row, 1, MPIU_INT, MPI_MIN, comm);
  if (empty_row < n) return fmt::format("row {}", empty_row);
  MPI_Allreduce(MPI_IN_PLACE, column_entries.data(), static_cast<int>(column_entries.size()), MPI_INT, MPI_SUM, comm);
  for (std::size_t i = 0; i < column_entries.size(); ++i)
    if (column_entries[i] == 0) return fmt::format("column {}", i);
  return {};
}

// The state of one solver: its options, KSP, shell operator and vectors.
struct Engine {
  System system;
  SolverSettings settings;
  Role role;
  int block;
  double tolerance;
  int max_iterations = 3000;
  PetscInt options_max_iterations = 0;  // -ksp_max_it of the options, which wins over max_iterations
  std::unique_ptr<Options> options;
  Eigen::Index rows = 0;
  KSP ksp = nullptr;
  Mat shell = nullptr;  // the operator when given by its action
  Vec rhs = nullptr, sol = nullptr;
  bool has_pmat = false;
  LinearOperator action, precondition;
  Eigen::VectorXd in, out;
  // The rows solved are S A x = S b, S = diag(+-1) turning over the rows whose diagonal entry in the
  // preconditioner's matrix is negative (traction rows, FPM's pressure rows): smoothers, AMG's strength
  // of connection and incomplete factors assume a positive diagonal; the solution and the residual's
  // norm do not change. Empty: S = I (no preconditioner's matrix yet).
  Eigen::VectorXd sign;
  Vec sign_vec = nullptr;  // S as a PETSc vector, for the shell's rows
  Eigen::MatrixXd modes;
  std::vector<Field> fields;
  std::exception_ptr failure;  // thrown by a callback from inside PETSc, rethrown once PETSc has returned
  // A trial (check_settings, describe): the options resolved for `resolution` points instead of the
  // system's own, with or without the command line's, and what it reads not counted as used.
  bool trial = false, with_command_line = true;
  std::size_t resolution = 0;
  bool fallen_back = false;  // "auto" beyond the direct solve: from "gamg" to "gmres-lu" for good
  // A row or column of the preconditioner's matrix without entries ("row 3", "column 5"), or empty. Such
  // a matrix is singular by its structure; Debian's SuperLU 5 reads out of bounds factoring it (found
  // by AddressSanitizer), so a factorisation of it is refused before it starts.
  std::string empty_line;

  Engine(System s, SolverSettings set, Role r)
      : system(s), settings(std::move(set)), role(r), block(unknowns_per_point(s)), tolerance(settings.tolerance) {}
  ~Engine() { release(); }

  // Of every PETSc object of the solve: all ranks, or for a trial this one alone (a trial is set up on
  // each rank by itself, nobody waiting for the others).
  MPI_Comm comm() const { return trial ? PETSC_COMM_SELF : PETSC_COMM_WORLD; }

  // The relative tolerance and the iteration limit in force (the options' -ksp_max_it wins).
  void apply_tolerances() {
    if (ksp == nullptr) return;
    const PetscInt its = options_max_iterations > 0 ? options_max_iterations : max_iterations;
    check(KSPSetTolerances(ksp, tolerance, PETSC_DEFAULT, PETSC_DEFAULT, its));
  }

  void release() {
    if (!petsc::running()) return;
    KSPDestroy(&ksp);
    MatDestroy(&shell);
    VecDestroy(&sign_vec);
    sign.resize(0);
    VecDestroy(&rhs);
    VecDestroy(&sol);
    options.reset();
    rows = 0;
    has_pmat = false;
  }

  Eigen::VectorXd turned(const Eigen::VectorXd& y) const { return sign.size() > 0 ? Eigen::VectorXd(sign.cwiseProduct(y)) : y; }

  static PetscErrorCode multiply(Mat m, Vec x, Vec y) {
    Engine* self = nullptr;
    MatShellGetContext(m, &self);
    const PetscErrorCode code = self->call(self->action, x, y, true);
    return code != 0 || self->sign_vec == nullptr ? code : VecPointwiseMult(y, y, self->sign_vec);
  }
  static PetscErrorCode apply(PC pc, Vec x, Vec y) {
    Engine* self = nullptr;
    PCShellGetContext(pc, &self);
    return self->call(self->precondition, x, y, false);
  }
  // The operators are the program's functions of whole vectors: every rank gathers x whole, computes
  // y (an action: the rows it owns; a preconditioner: whole, the same on every rank) and keeps its own
  // rows. timed: an action (-log_view's ProgramAction), not a preconditioner (whose solves PETSc times
  // itself).
  PetscErrorCode call(const LinearOperator& f, Vec x, Vec y, bool timed) {
    try {
      copy_out(x, in);
      if (timed) {
        const petsc::ProgramAction timer;
        f(in, out);
      } else {
        f(in, out);
      }
      if (out.size() != in.size()) throw std::logic_error("a linear operator gave a vector of the wrong size");
      copy_in(out, y);
    } catch (...) {
      failure = petsc::kept_from_callback();
      return PETSC_ERR_USER;
    }
    return 0;
  }
  void rethrow() {
    if (!failure) return;
    std::exception_ptr f = std::exchange(failure, nullptr);
    std::rethrow_exception(f);
  }

  // The options, shell operator and vectors of a system of n unknowns, the options resolved for its
  // number of points; and a KSP.
  void prepare(Eigen::Index n) {
    if (n % block != 0) throw std::invalid_argument(fmt::format("a system of {} unknowns is not in blocks of {}", n, block));
    if (ksp != nullptr && n == rows) return;
    release();
    const std::size_t points = resolution > 0 ? resolution : static_cast<std::size_t>(n / block);
    options = std::make_unique<Options>(option_texts(system, role, settings, points, fallen_back), with_command_line, !trial);
    const Options::Scope scope(*options);
    rows = n;
    const auto size = static_cast<PetscInt>(n);
    const PetscInt local = petsc::owned_rows(comm(), size, block);
    check(MatCreateShell(comm(), local, local, size, size, this, &shell));
    check(MatShellSetOperation(shell, MATOP_MULT, reinterpret_cast<void (*)(void)>(&Engine::multiply)));
    check(MatSetBlockSize(shell, block));
    rhs = new_vector(comm(), size, block);
    check(VecDuplicate(rhs, &sol));
    make_ksp();
  }

  // A fresh KSP from the options (in scope). One per preconditioner's matrix: a field split keeps the
  // sets and sub-solvers of the matrix it was set up with.
  void make_ksp() {
    KSPDestroy(&ksp);
    check(KSPCreate(comm(), &ksp));
    // Right preconditioning: the residual the Krylov method measures is that of the system itself, so
    // the tolerance means |b - A x| <= tol |b| whatever the preconditioner (Newton's forcing term).
    check(KSPSetPCSide(ksp, PC_RIGHT));
    if (role == Role::newton) {
      check(KSPSetOptionsPrefix(ksp, "newton_"));
      watch_under("newton_");
      PC pc = nullptr;
      check(KSPGetPC(ksp, &pc));
      check(PCSetType(pc, PCSHELL));
      check(PCShellSetContext(pc, this));
      check(PCShellSetApply(pc, &Engine::apply));
      check(PCShellSetName(pc, "the system's preconditioner"));
    }
    check(KSPSetTolerances(ksp, tolerance, PETSC_DEFAULT, PETSC_DEFAULT, max_iterations));
    check(KSPSetFromOptions(ksp));
    PetscInt its = 0;
    check(KSPGetTolerances(ksp, nullptr, nullptr, nullptr, &its));
    options_max_iterations = its != max_iterations ? its : 0;
  }

  // The named sets of unknowns of a field split, if the preconditioner is one (in the options' scope):
  // those given, or for velocity and pressure the velocity ("v") and the pressure ("p") of every point;
  // each with the near-null space restricted to it. Without sets PETSc splits by the block's unknowns.
  void define_fields() {
    PC pc = nullptr;
    check(KSPGetPC(ksp, &pc));
    PetscBool split = PETSC_FALSE;
    check(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(pc), PCFIELDSPLIT, &split));
    if (!split) return;
    std::vector<Field> sets = fields;
    if (sets.empty() && system == System::velocity_pressure) {
      Field v{"v", {}}, p{"p", {}};
      for (Eigen::Index i = 0; i < rows; ++i) (i % 4 == 3 ? p : v).indices.push_back(static_cast<int>(i));
      sets = {v, p};
    }
    PetscInt begin = 0, end = 0;
    check(VecGetOwnershipRange(rhs, &begin, &end));
    for (const Field& f : sets) {
      // Each rank names its own rows of the set.
      std::vector<PetscInt> owned;
      for (const int i : f.indices)
        if (i >= begin && i < end) owned.push_back(i);
      IS is = nullptr;
      check(ISCreateGeneral(comm(), static_cast<PetscInt>(owned.size()), owned.data(), PETSC_COPY_VALUES, &is));
      if (modes.cols() > 0) {
        Eigen::MatrixXd restricted(static_cast<Eigen::Index>(f.indices.size()), modes.cols());
        for (std::size_t k = 0; k < f.indices.size(); ++k) restricted.row(static_cast<Eigen::Index>(k)) = modes.row(f.indices[k]);
        MatNullSpace space = near_null_space(comm(), restricted, static_cast<PetscInt>(owned.size()));
        if (space != nullptr) {
          check(PetscObjectCompose(reinterpret_cast<PetscObject>(is), "nearnullspace", reinterpret_cast<PetscObject>(space)));
          check(MatNullSpaceDestroy(&space));
        }
      }
      const PetscErrorCode code = PCFieldSplitSetIS(pc, f.name.c_str(), is);
      ISDestroy(&is);
      check(code);
    }
  }

  // op: the operator (the shell), or nullptr for the assembled p itself; p: the preconditioner's
  // matrix (a new one: a fresh KSP), or nullptr for op itself.
  void set_operators(Mat op, const SparseMatrix* p) {
    const Options::Scope scope(*options);
    Mat pmat = op;
    if (p != nullptr) {
      make_ksp();
      apply_tolerances();
      sign = p->diagonal().unaryExpr([](double d) { return d < 0.0 ? -1.0 : 1.0; });
      if (sign_vec == nullptr) check(VecDuplicate(rhs, &sign_vec));
      copy_in(sign, sign_vec);
      pmat = to_petsc(comm(), *p, sign_vec, block);
      empty_line = first_empty_line(comm(), *p, block);
      MatNullSpace space = near_null_space(comm(), modes, petsc::owned_rows(comm(), static_cast<PetscInt>(modes.rows()), block));
      if (space != nullptr) {
        MatSetNearNullSpace(pmat, space);
        MatNullSpaceDestroy(&space);
      }
    }
    const PetscErrorCode code = KSPSetOperators(ksp, op != nullptr ? op : pmat, pmat);
    if (p != nullptr) MatDestroy(&pmat);  // the KSP keeps its own reference
    check(code);
    if (p != nullptr) define_fields();
    has_pmat = true;
  }

  // Whether the preconditioner is a factorisation (LU, Cholesky, ILU), or one inside a field split.
  bool factorises() const {
    PC pc = nullptr;
    check(KSPGetPC(ksp, &pc));
    PetscBool factor = PETSC_FALSE;
    check(PetscObjectTypeCompareAny(reinterpret_cast<PetscObject>(pc), &factor, PCLU, PCCHOLESKY, PCILU, PCFIELDSPLIT, ""));
    return factor == PETSC_TRUE;
  }

  std::string describe() const {
    const Options::Scope scope(*options);
    KSPType ksp_type = nullptr;
    PCType pc_type = nullptr;
    PC pc = nullptr;
    check(KSPGetType(ksp, &ksp_type));
    check(KSPGetPC(ksp, &pc));
    check(PCGetType(pc, &pc_type));
    std::string text = fmt::format("{} + {}", ksp_type, pc_type);
    PetscBool factor = PETSC_FALSE;
    check(PetscObjectTypeCompareAny(reinterpret_cast<PetscObject>(pc), &factor, PCLU, PCCHOLESKY, PCILU, ""));
    if (factor) {
      MatSolverType package = nullptr;
      check(PCFactorGetMatSolverType(pc, &package));
      if (package != nullptr) text += fmt::format(" ({})", package);
    }
    return text;
  }

  // "auto" on a large cloud whose iterative solve failed (a distorted cloud, where the multigrid of the
  // compact matrix does not converge) falls back to the LU of the same preconditioner's matrix, once
  // and for the rest of the run; the explicit presets do as they are told.
  bool can_fall_back() const { return role == Role::system && settings.preset == "auto" && !fallen_back; }
  void fall_back() {
    Mat op = nullptr, pmat = nullptr;
    check(KSPGetOperators(ksp, &op, &pmat));
    check(PetscObjectReference(reinterpret_cast<PetscObject>(op)));
    check(PetscObjectReference(reinterpret_cast<PetscObject>(pmat)));
    fallen_back = true;
    KSPDestroy(&ksp);
    const std::size_t points = static_cast<std::size_t>(rows / block);
    options = std::make_unique<Options>(option_texts(system, role, settings, points, fallen_back), with_command_line, !trial);
    const Options::Scope scope(*options);
    make_ksp();
    apply_tolerances();
    const PetscErrorCode code = KSPSetOperators(ksp, op, pmat);
    MatDestroy(&op);
    MatDestroy(&pmat);
    check(code);
    define_fields();
  }

  SolveReport setup() {
    SolveReport report;
    if (!has_pmat) throw std::logic_error("LinearSolver::setup before an operator was set");
    const Options::Scope scope(*options);
    if (!empty_line.empty() && factorises()) {
      report.message = fmt::format("{}: the setup failed: FACTOR_STRUCT_ZEROPIVOT: {} of the matrix has no entries",
                                   describe(), empty_line);
      return report;
    }
    const auto start = std::chrono::steady_clock::now();
    const PetscErrorCode code = KSPSetUp(ksp);
    report.setup_seconds = seconds_since(start);
    rethrow();
    if (code != 0) {
      try {
        check(code);
      } catch (const petsc::Failure& e) {
        report.message = fmt::format("{}: the setup failed: {}", describe(), e.what());
        return report;
      }
    }
    report.ok = true;
    return report;
  }
};

}  // namespace

// A system whose size is not in whole blocks (a border of constraints after the points' unknowns, as
// scenario::Centring adds) is completed to the next whole block by unknowns of their own, x_k = b_k = 0,
// which the caller never sees: PETSc's blocked matrices and vectors want whole blocks.
struct LinearSolver::Impl : Engine {
  using Engine::Engine;
  Eigen::Index pad = 0;

  void set_size(Eigen::Index n) { pad = (block - n % block) % block; }
  Eigen::VectorXd padded(const Eigen::VectorXd& v) const {
    if (pad == 0) return v;
    Eigen::VectorXd p = Eigen::VectorXd::Zero(v.size() + pad);
    p.head(v.size()) = v;
    return p;
  }
  // a itself where no unknown is added (no copy of a matrix of the step's size), else the padded copy
  // in storage.
  const SparseMatrix& padded(const SparseMatrix& a, SparseMatrix& storage) const {
    if (pad == 0) return a;
    SparseMatrix& p = storage;
    p.resize(a.rows() + pad, a.cols() + pad);
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(static_cast<std::size_t>(a.nonZeros() + pad));
    for (Eigen::Index k = 0; k < a.outerSize(); ++k)
      for (SparseMatrix::InnerIterator e(a, k); e; ++e) entries.emplace_back(e.row(), e.col(), e.value());
    for (Eigen::Index k = 0; k < pad; ++k) entries.emplace_back(a.rows() + k, a.cols() + k, 1.0);
    p.setFromTriplets(entries.begin(), entries.end());
    return p;
  }
  LinearOperator padded(LinearOperator a) const {
    if (pad == 0) return a;
    return [a = std::move(a), n = rows - pad](const Eigen::VectorXd& x, Eigen::VectorXd& y) {
      Eigen::VectorXd head;
      a(x.head(n), head);
      y.resize(x.size());
      y.head(n) = head;
      y.tail(x.size() - n) = x.tail(x.size() - n);
    };
  }
  void pad_modes() {
    if (modes.cols() > 0 && modes.rows() < rows) modes.conservativeResizeLike(Eigen::MatrixXd::Zero(rows, modes.cols()));
  }
};

bool PreconditionerReuse::due(Eigen::Index rows) {
  const bool due = rows != rows_ || (reference_ > 0.0 && last_ > kGrowth * reference_);
  rows_ = -1;  // until the step is accepted
  return due;
}

void PreconditionerReuse::accepted(Eigen::Index rows, bool set_up, int linear_iterations, int newton_iterations) {
  rows_ = rows;
  last_ = static_cast<double>(linear_iterations) / std::max(newton_iterations, 1);
  if (set_up) reference_ = 0.0;
  if (reference_ == 0.0 && newton_iterations > 1) reference_ = last_;
}

LinearSolver::LinearSolver(System system, SolverSettings settings, Role role)
    : impl_(std::make_unique<Impl>(system, std::move(settings), role)) {
  const auto& presets = solver_presets();
  if (std::find(presets.begin(), presets.end(), impl_->settings.preset) == presets.end())
    throw std::invalid_argument(fmt::format("unknown solver preset '{}'", impl_->settings.preset));
}

LinearSolver::~LinearSolver() = default;

bool LinearSolver::direct(std::size_t points) const {
  return impl_->role == Role::system &&
         (impl_->settings.preset == "direct" || (impl_->settings.preset == "auto" && points <= kDirectPoints));
}

std::string LinearSolver::describe(std::size_t points) const {
  if (impl_->ksp != nullptr && static_cast<std::size_t>(impl_->rows / impl_->block) == points) return impl_->describe();
  // The options as resolved for `points`, on a system of one point: describing a cloud of millions
  // (the resource estimate does, before the run) allocates nothing of its size.
  Engine probe(impl_->system, impl_->settings, impl_->role);
  probe.trial = true;
  probe.resolution = points;
  probe.prepare(probe.block);
  return probe.describe();
}

void LinearSolver::set_matrix(const SparseMatrix& a) {
  impl_->set_size(a.rows());
  impl_->prepare(a.rows() + impl_->pad);
  impl_->pad_modes();
  SparseMatrix storage;
  const SparseMatrix& p = impl_->padded(a, storage);
  impl_->set_operators(nullptr, &p);
}

void LinearSolver::set_operator(LinearOperator a, const SparseMatrix& p) {
  impl_->set_size(p.rows());
  impl_->prepare(p.rows() + impl_->pad);
  impl_->pad_modes();
  impl_->action = impl_->padded(std::move(a));
  SparseMatrix storage;
  const SparseMatrix& padded = impl_->padded(p, storage);
  impl_->set_operators(impl_->shell, &padded);
}

void LinearSolver::set_operator(LinearOperator a) {
  if (!impl_->has_pmat) throw std::logic_error("LinearSolver::set_operator(a) before a preconditioner's matrix");
  impl_->action = impl_->padded(std::move(a));
}

void LinearSolver::set_operator(LinearOperator a, LinearOperator preconditioner, Eigen::Index rows) {
  if (impl_->role != Role::newton) throw std::logic_error("LinearSolver: a preconditioner of its own only for Role::newton");
  impl_->set_size(rows);
  impl_->prepare(rows + impl_->pad);
  impl_->action = impl_->padded(std::move(a));
  impl_->precondition = impl_->padded(std::move(preconditioner));
  impl_->set_operators(impl_->shell, nullptr);
}

void LinearSolver::set_near_null_space(Eigen::MatrixXd modes) { impl_->modes = std::move(modes); }

void LinearSolver::set_fields(std::vector<Field> fields) { impl_->fields = std::move(fields); }

void LinearSolver::set_tolerance(double relative_residual) {
  impl_->tolerance = std::max(relative_residual, impl_->settings.tolerance);
  impl_->apply_tolerances();
}

void LinearSolver::set_max_iterations(int iterations) {
  impl_->max_iterations = iterations;
  impl_->apply_tolerances();
}

SolveReport LinearSolver::setup() { return impl_->setup(); }

SolveReport LinearSolver::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  if (impl_->pad > 0 && b.size() == impl_->rows - impl_->pad) {
    Eigen::VectorXd padded = x.size() == b.size() ? impl_->padded(x) : Eigen::VectorXd();
    const SolveReport report = solve(impl_->padded(b), padded);
    x = padded.head(b.size());
    return report;
  }
  const Eigen::VectorXd guess = x;
  SolveReport report = solve_once(b, x);
  if (report.ok || !fall_back()) return report;
  x = guess;
  SolveReport again = solve_once(b, x);
  again.fallback = report.message;
  again.setup_seconds += report.setup_seconds;
  again.iterations += report.iterations;
  return again;
}

bool LinearSolver::fall_back() {
  if (impl_->ksp == nullptr || direct(static_cast<std::size_t>(impl_->rows / impl_->block)) || !impl_->can_fall_back())
    return false;
  impl_->fall_back();
  return true;
}

SolveReport LinearSolver::solve_once(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  Impl& s = *impl_;
  SolveReport report = s.setup();
  if (!report.ok) return report;
  const Options::Scope scope(*s.options);
  KSPType type = nullptr;
  check(KSPGetType(s.ksp, &type));
  const bool krylov = std::string_view(type) != KSPPREONLY;
  // A direct solve takes no initial guess (nor does anything from a non-finite one).
  if (x.size() != b.size() || !krylov || !x.allFinite()) x = Eigen::VectorXd::Zero(b.size());
  copy_in(s.turned(b), s.rhs);
  copy_in(x, s.sol);
  check(KSPSetInitialGuessNonzero(s.ksp, x.isZero(0.0) ? PETSC_FALSE : PETSC_TRUE));
  KSPConvergedReason reason = KSP_CONVERGED_ITERATING;
  PetscInt iterations = 0, total = 0;
  PetscReal norm = 0.0;
  const double b_norm = b.norm();
  // A Krylov method stops on its own estimate of the residual, which rounding (loss of orthogonality,
  // a preconditioner far from A^{-1}) can put far below the true one: measured 7.5e-10 against 1.4e-8
  // on a distorted cloud's Newton system. So the true residual is checked, and the solve continues
  // from the iterate (a restart) while it is above the tolerance and falls. The continued solve aims
  // below the tolerance by the factor its estimate was off: its test is still relative to |b|, and an
  // iterate the estimate already calls converged would stop at once (measured: a true residual stuck at
  // 1.06e-9 for a 1e-9 tolerance, SPARC's staggered Newton system with its compact matrix's LU).
  double true_residual = std::numeric_limits<double>::infinity();
  PetscReal wanted = 0.0;
  PetscInt limit = 0;
  check(KSPGetTolerances(s.ksp, &wanted, nullptr, nullptr, &limit));
  PetscReal aimed = wanted;
  for (int restart = 0;; ++restart) {
    const PetscErrorCode code = KSPSolve(s.ksp, s.rhs, s.sol);
    s.rethrow();
    if (code != 0) {
      try {
        check(code);
      } catch (const petsc::Failure& e) {
        report.ok = false;
        report.message = fmt::format("{}: {}", s.describe(), e.what());
        return report;
      }
    }
    check(KSPGetConvergedReason(s.ksp, &reason));
    check(KSPGetIterationNumber(s.ksp, &iterations));
    total += iterations;
    if (!krylov) break;
    check(KSPGetResidualNorm(s.ksp, &norm));
    if (reason <= 0) break;
    Mat op = nullptr;
    check(KSPGetOperators(s.ksp, &op, nullptr));
    Vec r = nullptr;
    check(VecDuplicate(s.rhs, &r));
    check(MatMult(op, s.sol, r));
    s.rethrow();
    check(VecAYPX(r, -1.0, s.rhs));
    PetscReal r_norm = 0.0;
    check(VecNorm(r, NORM_2, &r_norm));
    VecDestroy(&r);
    const double previous = true_residual;
    true_residual = b_norm > 0.0 ? r_norm / b_norm : r_norm;
    norm = r_norm;
    if (true_residual <= wanted || !(true_residual < 0.5 * previous) || total >= limit || restart == 10) break;
    aimed *= std::max(0.5 * wanted / true_residual, 1e-6);
    check(KSPSetTolerances(s.ksp, aimed, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT));
    check(KSPSetInitialGuessNonzero(s.ksp, PETSC_TRUE));
  }
  if (aimed != wanted) check(KSPSetTolerances(s.ksp, wanted, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT));
  iterations = total;
  copy_out(s.sol, x);
  report.reason = KSPConvergedReasons[reason];
  report.iterations = krylov ? static_cast<int>(iterations) : 0;
  report.relative_residual = krylov ? (b_norm > 0.0 ? norm / b_norm : norm) : 0.0;
  // Converged by the method's own test, but the true residual stayed above the tolerance: reported as
  // PETSc's reason with the true residual beside it.
  report.ok = reason > 0 && x.allFinite() && (!krylov || report.relative_residual <= 1.01 * wanted);
  if (!report.ok) {
    std::string why = report.reason;
    if (reason == KSP_DIVERGED_PC_FAILED) {
      PC pc = nullptr;
      PCFailedReason failed = PC_NOERROR;
      check(KSPGetPC(s.ksp, &pc));
      check(PCGetFailedReason(pc, &failed));
      why += fmt::format(" ({})", PCFailedReasons[failed]);
    } else if (reason > 0 && !x.allFinite()) {
      why = "a non-finite solution";
    } else if (reason > 0) {
      why += fmt::format(" by its own estimate, but the true residual stalled above {:.3g}", wanted);
    }
    report.message = krylov ? fmt::format("{} did not converge: {} after {} iterations (relative residual {:.3g})",
                                          s.describe(), why, report.iterations, report.relative_residual)
                            : fmt::format("{} failed: {}", s.describe(), why);
  }
  return report;
}

void LinearSolver::apply_preconditioner(const Eigen::VectorXd& y, Eigen::VectorXd& z) {
  Impl& s = *impl_;
  if (s.pad > 0 && y.size() == s.rows - s.pad) {
    apply_preconditioner(s.padded(y), z);
    z.conservativeResize(y.size());
    return;
  }
  const SolveReport set = s.setup();
  if (!set.ok) throw std::runtime_error(set.message);
  const Options::Scope scope(*s.options);
  PC pc = nullptr;
  check(KSPGetPC(s.ksp, &pc));
  copy_in(s.turned(y), s.rhs);
  const PetscErrorCode code = PCApply(pc, s.rhs, s.sol);
  s.rethrow();
  check(code);
  copy_out(s.sol, z);
}

Eigen::Index LinearSolver::size() const { return impl_->rows - impl_->pad; }

void check_settings(System system, const SolverSettings& settings) {
  const auto& presets = solver_presets();
  if (std::find(presets.begin(), presets.end(), settings.preset) == presets.end())
    throw SettingsError(fmt::format("unknown preset '{}'", settings.preset), false);
  // PETSc reads a word that follows a value, or begins the text, as nothing at all: a missing dash would
  // pass unnoticed.
  std::istringstream words(settings.options);
  bool after_value = true;
  for (std::string word; words >> word;) {
    const bool option = word.size() > 1 && word[0] == '-' && std::isdigit(static_cast<unsigned char>(word[1])) == 0 && word[1] != '.';
    if (!option && after_value)
      throw SettingsError(fmt::format("'{}' is not an option: PETSc's options begin with a dash (-ksp_type gmres)", word), false);
    after_value = !option;
  }
  // The corners of a cube, each coupled to its three edge neighbours in every unknown: a small regular
  // system with the rigid-body motions of the corners as its near-null space.
  const int block = unknowns_per_point(system);
  std::vector<Eigen::Triplet<double, int>> entries;
  Eigen::MatrixXd modes = Eigen::MatrixXd::Zero(8 * block, 6);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d x(i & 1, (i >> 1) & 1, (i >> 2) & 1);
    for (int c = 0; c < block; ++c) {
      entries.emplace_back(block * i + c, block * i + c, 3.5);
      for (int bit : {1, 2, 4}) entries.emplace_back(block * i + c, block * (i ^ bit) + c, -1.0);
    }
    for (int a = 0; a < 3; ++a) {
      modes(block * i + a, a) = 1.0;
      modes.block<3, 1>(block * i, 3 + a) = Eigen::Vector3d::Unit(a).cross(x - Eigen::Vector3d::Constant(0.5));
    }
  }
  SparseMatrix a(8 * block, 8 * block);
  a.setFromTriplets(entries.begin(), entries.end());
  for (const std::size_t points : {std::size_t{8}, kDirectPoints + 1}) {
    for (const bool command_line : {false, true}) {
      std::string why;
      try {
        Engine trial(system, settings, Role::system);
        trial.trial = true;
        trial.resolution = points;
        trial.with_command_line = command_line;
        trial.modes = modes;
        trial.prepare(a.rows());
        trial.set_operators(nullptr, &a);
        const SolveReport set = trial.setup();
        if (!set.ok) why = set.message;
      } catch (const petsc::Failure& e) {
        why = e.what();
      }
      if (!why.empty()) throw SettingsError(why, command_line);
    }
  }
}

}  // namespace mfsoil::solve
