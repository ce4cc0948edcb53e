// The registry of time-step schemes: every scheme registers itself by name from its own folder, so that
// the framework and the program choose a scheme by the config's `method` without naming any. A new
// scheme is a folder src/<name>/ with a scenario::Scheme, a registration.cpp calling register_scheme,
// and a CMakeLists.txt calling mfsoil_scheme (docs/scenarios.md, "The methods").
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/config.hpp"
#include "material/material.hpp"
#include "scenario/resources.hpp"
#include "scenario/scheme.hpp"
#include "solve/linear_solver.hpp"

namespace mfsoil::scenario {

// What every scheme is told besides its own table.
struct SchemeOptions {
  bool jaumann = true;  // Jaumann-Zaremba spin terms in the stress rate (config key `jaumann`)
  // The scenario's [solver] table (nullptr: the defaults), for the schemes with linear solves.
  const io::Config* solver_table = nullptr;
};

struct SchemeRegistration {
  std::string name;  // the config's `method` and the table [<name>] of its parameters
  // The method of a config without `method`: exactly one scheme says so.
  bool default_method = false;
  // The kind of linear system its steps solve, which the [solver] table configures; none without.
  std::optional<solve::System> linear_system;
  // What the run writes per point, as measured (OutputBytes); none: counted as the largest registered.
  std::optional<OutputBytes> output_bytes;
  // Builds the scheme from its table [<name>] (or nullptr) and the [solver] settings read for
  // linear_system. It reads the table with io::Config's checks, so a bad value is a one-line error naming
  // key and line; every key it does not read is reported as unknown by the caller's check_all_keys_used.
  std::function<std::unique_ptr<Scheme>(const Material&, const SchemeOptions&, const io::Config* table,
                                        solve::SolverSettings solver)>
      make;
};

// Called once per scheme, from the initialisation of its registration.cpp. Throws std::logic_error for
// a name registered twice or a second default method.
void register_scheme(SchemeRegistration registration);
const SchemeRegistration* find_scheme(std::string_view name);  // nullptr if none
std::vector<std::string> scheme_names();                       // sorted, whatever the order of registration
std::string default_scheme();                                  // throws std::logic_error if none says so
// The names as a config error lists them: "\"a\", \"b\" or \"c\"".
std::string quoted_choices(const std::vector<std::string>& names);

// The scheme registered as `method`. material: must outlive the scheme. method_table: the scenario's
// [<method>] table, or nullptr. Throws std::invalid_argument for an unknown method, naming the registered
// ones.
std::unique_ptr<Scheme> make_scheme(std::string_view method, const Material& material, const SchemeOptions& options,
                                    const io::Config* method_table);

}  // namespace mfsoil::scenario
