// mfsoil: meshfree generalized finite difference methods (FPM, SPARC) for the laboratory tests of
// soil mechanics. This file only dispatches; each subcommand lives in its own *_command.cpp.
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "solve/petsc.hpp"

namespace {

// PETSc's options that nothing used (a misspelt -ksp_monitor, an option of a solver the run did not
// take), one line, as any PETSc program reports them (not after bad input: its error is the one line);
// then PETSc ends.
void finish_petsc(bool report) {
  const std::vector<std::string> unused = mfsoil::solve::unused_petsc_options();
  if (report && !unused.empty()) {
    std::string names;
    for (const std::string& u : unused) names += (names.empty() ? "" : ", ") + u;
    fmt::print(stderr, "mfsoil: warning: PETSc option{} not used: {}\n", unused.size() > 1 ? "s" : "", names);
  }
  mfsoil::solve::finish_petsc();
}

int run(int argc, char** argv) {
  CLI::App app{"mfsoil: meshfree soil mechanics (element tests, WMLS, FPM and SPARC)"};
  app.require_subcommand(1);
  mfsoil::app::add_element_command(app);
  mfsoil::app::add_wmls_demo_command(app);
  mfsoil::app::add_run_command(app);
  mfsoil::app::add_compare_command(app);
  // PETSc's options (-ksp_monitor, -log_view, ...) are PETSc's, as in any PETSc program; the rest is ours.
  std::vector<char*> own = mfsoil::solve::take_petsc_options(argc, argv);
  try {
    app.parse(static_cast<int>(own.size()), own.data());
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    // One line, naming the option or value: CLI11's own message does that.
    fmt::print(stderr, "mfsoil: error: {}\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {  // bad input found while running a command
    fmt::print(stderr, "mfsoil: error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // a run that failed (divergence, I/O)
    fmt::print(stderr, "mfsoil: failed: {}\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const int status = run(argc, argv);
  finish_petsc(status != 2);
  return status;
}
