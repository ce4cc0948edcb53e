// Each `mfsoil` subcommand registers itself on the top-level CLI11 app. A command's options are
// declared, with their meaning and default, where it is registered.
#pragma once

#include <CLI/CLI.hpp>

#include <stdexcept>
#include <string>

namespace mfsoil::app {

// A command that ends with an exit code of its own and a one-line message on stderr: `mfsoil run`
// interrupted by SIGINT or SIGTERM exits with 128 + the signal (130, 143), as a shell reports it.
class ExitStatus : public std::runtime_error {
 public:
  ExitStatus(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

void add_element_command(CLI::App& app);
void add_wmls_demo_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_materials_command(CLI::App& app);

}  // namespace mfsoil::app
