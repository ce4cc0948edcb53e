// The [material] table of a config file (`mfsoil run` and `mfsoil element --config`): the law's name and
// its parameters, each read as the law declares it (material/registry.hpp), and the law built once so
// that a bad value is an error naming its key and line.
#pragma once

#include <string>

#include "io/config.hpp"
#include "material/material.hpp"

namespace mfsoil::scenario {

struct MaterialChoice {
  std::string name = "hostun";
  Parameters parameters;  // every parameter of the law, defaults filled in
};

// Throws io::ConfigError naming the key (or `name`) of whatever the law rejects.
MaterialChoice read_material(const io::Config& table);

}  // namespace mfsoil::scenario
