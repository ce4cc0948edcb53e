// The schemes' table: the one place where `mfsoil run` learns which time-step schemes exist.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/config.hpp"
#include "material/material.hpp"
#include "scenario/scheme.hpp"
#include "solve/linear_solver.hpp"

namespace mfsoil::app {

// What every scheme is told besides its own table.
struct SchemeOptions {
  bool jaumann = true;  // Jaumann-Zaremba spin terms in the stress rate (config key `jaumann`)
  // The scenario's [solver] table (nullptr: the defaults), for the schemes with linear solves.
  const io::Config* solver_table = nullptr;
};

// The time-step schemes `mfsoil run` knows, by name. A new scheme: a class implementing scenario::Scheme
// in its own folder, a maker reading its table, and one entry in the table of schemes.cpp.
struct SchemeInfo {
  std::string name;  // the config's `method` and the table [<name>] of its parameters
  // The kind of linear system its steps solve, which the [solver] table configures; none without.
  std::optional<solve::System> linear_system;
  // Builds the scheme from its table (or nullptr) and the [solver] settings read for linear_system.
  std::function<std::unique_ptr<scenario::Scheme>(const Material&, const SchemeOptions&, const io::Config* table,
                                                  solve::SolverSettings solver)>
      make;
};
const std::vector<SchemeInfo>& schemes();
const SchemeInfo* find_scheme(std::string_view name);  // nullptr if none
std::vector<std::string> scheme_names();

// The scheme registered as `method`. material: must outlive the scheme. method_table: the scenario's
// [<method>] table, or nullptr; the scheme reads its numerical parameters from it (with Config's checks,
// so a bad value is a one-line error naming key and line) and every key it does not read is reported
// as unknown by the caller's check_all_keys_used. Throws std::invalid_argument for an unknown method.
std::unique_ptr<scenario::Scheme> make_scheme(std::string_view method, const Material& material,
                                              const SchemeOptions& options, const io::Config* method_table);

}  // namespace mfsoil::app
