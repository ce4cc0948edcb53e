// Inside src/solve/ only: PETSc's start, its errors as exceptions, and the options database of one
// solver. The rest of the program never sees a PETSc type (solve/linear_solver.hpp, solve/petsc.hpp).
#pragma once

#include <Eigen/Core>
#include <petscksp.h>

#include <exception>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "solve/petsc.hpp"

namespace mfsoil::solve::petsc {

// Starts PETSc (and MPI, on one rank, unless the program was started by mpirun) once per process,
// with the command line's options (take_petsc_options); later calls do nothing.
void start();
// Whether PETSc is running (started and not yet finished): objects left after finish_petsc are not
// destroyed through PETSc.
bool running();

// -log_view's event "ProgramAction": the program's matrix-free actions (a LinearOperator as the
// operator of a solve, the Jacobian's action of a nonlinear one), each rank computing the rows it owns;
// the gathers of its input are VecScatter's events.
PetscLogEvent program_action_event();
struct ProgramAction {
  ProgramAction() { PetscLogEventBegin(program_action_event(), nullptr, nullptr, nullptr, nullptr); }
  ~ProgramAction() { PetscLogEventEnd(program_action_event(), nullptr, nullptr, nullptr, nullptr); }
  ProgramAction(const ProgramAction&) = delete;
  ProgramAction& operator=(const ProgramAction&) = delete;
};

// A PETSc call that returned an error: PETSc's own message ("Unknown PC type: gamgg ...").
struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Throws Failure for an error code.
void check(PetscErrorCode code);

// What a callback from inside PETSc (an action, a preconditioner, the Jacobian's linearisation) threw,
// to keep for its caller to rethrow once PETSc has returned; call it in the callback's catch. On several
// ranks the others learn of it only if they throw it too: a std::runtime_error is what the ranks'
// collective work raises alike on every rank (PETSc's errors, a failed setup, a step's failure), and is
// kept. Any other exception (memory, a broken invariant) is one rank's own, met while the others wait
// for it in a collective call it will not reach: the job ends at once (solve::end_every_rank). The
// residual, the one callback whose work each rank does alone, tells every rank of what it threw instead
// (NewtonSolver).
std::exception_ptr kept_from_callback();

// On several ranks every PETSc object of a solve lives on PETSC_COMM_WORLD, each rank owning a
// contiguous range of whole blocks (a point's unknowns): the blocks are split evenly, the first ranks
// taking one more where they do not divide, so that the rows after the points' (a border of
// constraints) are the last rank's. On one rank it owns everything, as without MPI.
PetscInt owned_rows(MPI_Comm comm, PetscInt rows, int block);
// Where those rows lie: [begin, end) of the whole.
Rows owned_range(MPI_Comm comm, PetscInt rows, int block);
// A vector of `rows` rows in blocks of `block`, distributed so.
Vec new_vector(MPI_Comm comm, PetscInt rows, int block);

// The program's vectors are whole on every rank. copy_in: a whole Eigen vector into a PETSc vector of
// its size, each rank its own rows (the only ones of `from` read); copy_out: a PETSc vector gathered
// whole on every rank (to takes its size).
void copy_in(const Eigen::VectorXd& from, Vec to);
void copy_out(Vec from, Eigen::VectorXd& to);

// One piece of a solver's options: PETSc options text and where it comes from (for the report of
// unused options: empty for the program's own defaults, e.g. "solver.options" for a scenario's).
struct OptionsText {
  std::string text;
  std::string origin;
};

// Every option of the database in force (the Options in scope, else the program's): its name without
// the dash, and its value ("" for none), in the order PETSc holds them.
std::vector<std::pair<std::string, std::string>> options_in_force();

// The options database of one solver: its texts in order (a later one wins), then the options PETSc
// read at its start (the command line's, PETSC_OPTIONS), which win over all, unless left out (to tell
// a scenario's bad option from the command line's). PETSc reads options only from the database in force, so while a Scope
// is alive every call that reads options (KSPSetFromOptions, the setup of PC and its inner solvers,
// KSPSolve's monitors and views) reads this one and no other solver's. Throws Failure for a text
// PETSc cannot read.
class Options {
 public:
  // count_usage = false: what it reads does not count as used (a trial configuration).
  explicit Options(const std::vector<OptionsText>& texts, bool with_command_line = true, bool count_usage = true);
  ~Options();
  Options(const Options&) = delete;
  Options& operator=(const Options&) = delete;

  // Scopes of the same database nest (a scope inside one of its own is a no-op); scopes of different
  // databases nest as a stack.
  class Scope {
   public:
    explicit Scope(const Options& options);
    ~Scope();
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    const Options& options_;
  };

 private:
  PetscOptions db_ = nullptr;
  bool count_usage_ = true;
  mutable int depth_ = 0;  // of the scopes alive
  std::vector<std::pair<std::string, std::string>> given_;  // (name, origin) of every text's options
};

}  // namespace mfsoil::solve::petsc
