// PETSc, the engine of every linear solve, as the program sees it: started once per process on the
// first solve (with MPI: one rank, no mpirun needed), or at the program's start under mpirun (every
// rank then takes part in every solve); its options taken from the command line as in any PETSc
// program, and the options nobody used reported at the end.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <span>
#include <string>
#include <vector>

namespace mfsoil::solve {

// Removes PETSc's options from a command line and keeps them for PETSc's start: every word of one dash
// and a name (-ksp_monitor, -pc_type, -log_view), with the word after it as its value unless that
// word begins with a dash and is not a number (PETSc's own rule). Returns the other words, argv[0]
// first, for the program's own parser (pointers into argv).
std::vector<char*> take_petsc_options(int argc, char** argv);

// PETSc's options of the command line that no solve used, and those of a scenario's [solver] options
// that its solver did not use, each as "-name" ("-name (solver.options)" for the latter); empty when
// all were used. Valid until finish_petsc.
std::vector<std::string> unused_petsc_options();

// Whether the program was started by mpirun (OpenMPI's or PMIx's environment): then PETSc and MPI
// start at the program's start (start_petsc_under_mpirun), with every rank mpirun started.
bool under_mpirun();
// Starts PETSc and MPI now under mpirun; without mpirun nothing (PETSc starts with the first solve, on
// one rank).
void start_petsc_under_mpirun();

// This process's rank and the number of ranks: 0 and 1 without mpirun. Under mpirun every rank holds
// the whole problem (cloud, stencils, law), the solves are distributed over the ranks and each rank
// computes the rows of the program's residuals and actions that it owns (owned_rows; README, "Running
// on several ranks"); the first rank alone writes files and prints.
int rank();
int ranks();
inline bool first_rank() { return rank() == 0; }

// Rows [begin, end) of a system.
struct Rows {
  Eigen::Index begin = 0, end = 0;
};
// The rows this rank owns of a system of `rows` unknowns in blocks of `block` (a point's unknowns), the
// same in every object of the solves (PETSc's vectors and matrices, the rows a residual or an action
// of the program must give: the others are never read): the blocks split evenly, the first ranks
// taking one more where they do not divide, so that a last incomplete block (a border of constraints)
// is the last rank's. [0, rows) on one rank.
Rows owned_rows(Eigen::Index rows, int block);

// Items of `per_item` doubles each, this rank's [mine.begin, mine.end) of them right in `values` (the
// ranks' ranges one after another, covering all): afterwards every rank holds all of them (MPI's
// all-gather). Collective; nothing on one rank.
void gather_on_all_ranks(std::span<double> values, int per_item, Rows mine);

// The sum over the ranks of each rank's values, on every rank (MPI's all-reduce). Collective; nothing
// on one rank.
void sum_over_ranks(Eigen::VectorXd& values);

// The first rank's text (and number) of those whose text is not empty, on every rank: what one rank
// alone met (a state the law refuses at one of its points) told alike by all. Collective.
void first_told_of_ranks(std::string& text, long& number);

// Runs f on the first rank only (writing a file, taking the output folder) and throws what it threw on
// every rank (std::invalid_argument as itself, any other std::exception as std::runtime_error, the
// first rank the original), so that all ranks take the same way out. Collective: every rank calls it.
void on_first_rank(const std::function<void()>& f);

// The largest of the ranks' values (the value itself on one rank). Collective.
int largest_of_ranks(int value);

// A decision every rank must take alike (a step accepted or failed), checked: where the ranks' values
// differ (a fault of one rank alone, as a UMAT's worker that dies on one machine), they could only
// wait for each other for ever, so the job ends at once (MPI_Abort, exit code 1) with one line on
// stderr naming `what`. Collective; nothing on one rank.
void expect_same_on_all_ranks(int value, const std::string& what);

// Ends the job on every rank at once (MPI_Abort, exit code 1) with one line on stderr from this rank,
// "mfsoil: failed: rank R of N: what; the run ends on every rank": for a fault of this rank alone that
// the others, waiting for it in a collective call, cannot learn of. Under mpirun only.
[[noreturn]] void end_every_rank(const std::string& what);

// PETSc's profiling (-log_view), for the program's own parts: while a ProfiledStage lives, what runs is
// summed in a stage of its own in -log_view's "Summary of Stages" and tables (the run's first step apart
// from its later steps); a ProfiledEvent times a part outside the solves (the operators, the outputs)
// within the stage it runs in. Both do nothing where PETSc is not running (a run without solves) and
// cost nothing measurable without -log_view. Stages nest as PETSc's do: the last begun ends first.
class ProfiledStage {
 public:
  explicit ProfiledStage(const char* name);
  ~ProfiledStage();
  ProfiledStage(const ProfiledStage&) = delete;
  ProfiledStage& operator=(const ProfiledStage&) = delete;

 private:
  bool pushed_ = false;
};
class ProfiledEvent {
 public:
  explicit ProfiledEvent(const char* name);
  ~ProfiledEvent();
  ProfiledEvent(const ProfiledEvent&) = delete;
  ProfiledEvent& operator=(const ProfiledEvent&) = delete;

 private:
  int event_ = -1;
};

// Ends PETSc (and MPI, if PETSc started it) if it was started; later solves are an error. Without a
// call PETSc ends at exit.
void finish_petsc();

}  // namespace mfsoil::solve
