// PETSc, the engine of every linear solve, as the program sees it: started once per process on the
// first solve (with MPI: one rank, no mpirun needed), its options taken from the command line as in any
// PETSc program, and the options nobody used reported at the end.
#pragma once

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

// Ends PETSc (and MPI, if PETSc started it) if it was started; later solves are an error. Without a
// call PETSc ends at exit.
void finish_petsc();

}  // namespace mfsoil::solve
