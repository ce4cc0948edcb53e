// Each `mfsoil` subcommand registers itself on the top-level CLI11 app. A command's options are
// declared, with their meaning and default, where it is registered.
#pragma once

#include <CLI/CLI.hpp>

namespace mfsoil::app {

void add_element_command(CLI::App& app);
void add_wmls_demo_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_compare_command(CLI::App& app);

}  // namespace mfsoil::app
