// mfsoil: meshfree generalized finite difference methods (FPM, SPARC) for the laboratory tests of
// soil mechanics. This file only dispatches; each subcommand lives in its own *_command.cpp.
#include <fmt/format.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "app/commands.hpp"
#include "solve/petsc.hpp"

namespace {

// Out of memory ends the program at once with one line, keeping what is on disk (the last checkpoint).
// Unwinding cannot be trusted then: Eigen 3.4's DenseStorage::resize frees the old storage before it
// allocates the new one, so the destructor of a matrix whose resize failed frees it a second time (glibc
// aborts with "double free or corruption"). Called from operator new (the new-handler) and from malloc.
void out_of_memory() {
  static const char message[] =
      "mfsoil: failed: out of memory (more than this machine gives the program; what was written so far is "
      "kept)\n";
  [[maybe_unused]] const auto written = write(STDERR_FILENO, message, sizeof message - 1);
  std::_Exit(1);
}

}  // namespace

// Eigen allocates with malloc, not operator new, and throws std::bad_alloc itself when malloc fails: the
// program's malloc (glibc's, which this one forwards to) ends the program instead. Not under the
// sanitizers, which bring their own malloc.
#ifndef __SANITIZE_ADDRESS__
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) {
  void* p = __libc_malloc(size);
  if (!p && size > 0) out_of_memory();
  return p;
}
#endif

namespace {

// PETSc's options that nothing used (a misspelt -ksp_monitor, an option of a solver the run did not
// take), one line, as any PETSc program reports them (not after bad input: its error is the one line);
// then PETSc ends.
void finish_petsc(bool report) {
  const std::vector<std::string> unused = mfsoil::solve::unused_petsc_options();
  if (report && !unused.empty() && mfsoil::solve::first_rank()) {
    std::string names;
    for (const std::string& u : unused) names += (names.empty() ? "" : ", ") + u;
    fmt::print(stderr, "mfsoil: warning: PETSc option{} not used: {}\n", unused.size() > 1 ? "s" : "", names);
  }
  mfsoil::solve::finish_petsc();
}

// On several ranks (mpirun) the first rank alone prints; every rank ends alike, since every rank runs the
// whole problem and an error of the first rank's alone is passed on to all (solve::on_first_rank).
int run(int argc, char** argv) {
  CLI::App app{"mfsoil: meshfree soil mechanics (element tests, WMLS, FPM and SPARC)"};
  app.require_subcommand(1);
  mfsoil::app::add_element_command(app);
  mfsoil::app::add_wmls_demo_command(app);
  mfsoil::app::add_run_command(app);
  mfsoil::app::add_compare_command(app);
  mfsoil::app::add_materials_command(app);
  // PETSc's options (-ksp_monitor, -log_view, ...) are PETSc's, as in any PETSc program; the rest is ours.
  std::vector<char*> own = mfsoil::solve::take_petsc_options(argc, argv);
  argc = static_cast<int>(own.size());
  argv = own.data();
  bool first = true;
  try {
    // Under mpirun every rank takes part in the solves from the start.
    mfsoil::solve::start_petsc_under_mpirun();
    first = mfsoil::solve::first_rank();
    // CLI11 would take an unknown command for a missing one ("A subcommand is required").
    if (argc == 1 || argv[1][0] != '-') {
      std::string known;
      bool found = false;
      for (const CLI::App* sub : app.get_subcommands({})) {
        found = found || (argc > 1 && sub->check_name(argv[1]));
        known += (known.empty() ? "" : ", ") + sub->get_name();
      }
      if (argc == 1) throw std::invalid_argument(fmt::format("give a command: {} (mfsoil --help)", known));
      if (!found) throw std::invalid_argument(fmt::format("unknown command '{}' (commands: {})", argv[1], known));
      // Only `run` shares its solves among ranks; any other command would run as many times as ranks.
      if (mfsoil::solve::ranks() > 1 && std::string_view(argv[1]) != "run")
        throw std::invalid_argument(fmt::format("{}: runs on one rank; start it without mpirun (only `run` uses several)",
                                                argv[1]));
    }
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    if (first) std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    if (first) std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    // One line, naming the option or value: CLI11's own message does that.
    if (first) fmt::print(stderr, "mfsoil: error: {}\n", e.what());
    return 2;
  } catch (const mfsoil::app::ExitStatus& e) {  // a command that chose its exit code (an interrupted run)
    if (first) fmt::print(stderr, "mfsoil: {}\n", e.what());
    return e.code();
  } catch (const std::invalid_argument& e) {  // bad input found while running a command
    if (first) fmt::print(stderr, "mfsoil: error: {}\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {  // a length beyond any allocation (std::bad_array_new_length)
    out_of_memory();
  } catch (const std::exception& e) {  // a run that failed (divergence, I/O)
    if (first) fmt::print(stderr, "mfsoil: failed: {}\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::set_new_handler(out_of_memory);
  const int status = run(argc, argv);
  finish_petsc(status != 2);
  return status;
}
