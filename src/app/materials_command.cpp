// `mfsoil materials`: every law mfsoil knows, with its parameters (unit, default), its state variables
// and its presets, as the registry declares them (material/registry.hpp).
#include <fmt/format.h>

#include "app/commands.hpp"
#include "material/registry.hpp"

namespace mfsoil::app {

void add_materials_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("materials", "list the material laws with their parameters, units and defaults");
  cmd->callback([] { fmt::print("{}", describe_laws()); });
}

}  // namespace mfsoil::app
