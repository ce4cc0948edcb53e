// mfsoil: meshfree generalized finite difference methods (FPM, SPARC) for the laboratory tests of
// soil mechanics. This file only dispatches; each subcommand lives in its own *_command.cpp.
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <stdexcept>

#include "app/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mfsoil: meshfree soil mechanics (element tests, WMLS, FPM and SPARC)"};
  app.require_subcommand(1);
  mfsoil::app::add_element_command(app);
  mfsoil::app::add_wmls_demo_command(app);
  mfsoil::app::add_run_command(app);
  mfsoil::app::add_compare_command(app);
  mfsoil::app::add_materials_command(app);
  try {
    app.parse(argc, argv);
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
  } catch (const mfsoil::app::ExitStatus& e) {  // a command that chose its exit code (an interrupted run)
    fmt::print(stderr, "mfsoil: {}\n", e.what());
    return e.code();
  } catch (const std::invalid_argument& e) {  // bad input found while running a command
    fmt::print(stderr, "mfsoil: error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // a run that failed (divergence, I/O)
    fmt::print(stderr, "mfsoil: failed: {}\n", e.what());
    return 1;
  }
  return 0;
}
