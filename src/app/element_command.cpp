#include "app/commands.hpp"

namespace mfsoil::app {
void add_element_command(CLI::App& app) { app.add_subcommand("element", "homogeneous element tests (in progress)"); }
}  // namespace mfsoil::app
