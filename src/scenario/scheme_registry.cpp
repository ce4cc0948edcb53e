#include "scenario/scheme_registry.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstddef>
#include <map>
#include <stdexcept>
#include <utility>

namespace mfsoil::scenario {
namespace {

// A function's static, not a namespace-scope one: the schemes register from the static initialisation
// of other files, whose order relative to this one is unspecified.
std::map<std::string, SchemeRegistration, std::less<>>& registry() {
  static std::map<std::string, SchemeRegistration, std::less<>> schemes;
  return schemes;
}

// The keys the [solver] table took over from the schemes' own tables: an error naming the new one.
void reject_solver_keys(const io::Config& t) {
  for (const auto& [old_key, new_key] : {std::pair{"linear_solver", "solver.preset"}, std::pair{"linear_tolerance", "solver.tolerance"},
                                         std::pair{"ilu_drop", "solver.options"}, std::pair{"ilu_row_entries", "solver.options"},
                                         std::pair{"amg_inner_tolerance", "solver.options"}}) {
    if (t.contains(old_key))
      t.fail(old_key, fmt::format("the linear solver is chosen in the [solver] table now: use {} (docs/scenarios.md)", new_key));
  }
}

// The [solver] table (docs/scenarios.md), checked by setting up a small solve with it: a preset or an
// option PETSc refuses is an error naming the key, and one of the command line's names the command line.
solve::SolverSettings read_solver(const io::Config* table, solve::System system) {
  solve::SolverSettings s;
  if (table) {
    const io::Config& t = *table;
    s.preset = t.string("preset", s.preset);
    const auto& presets = solve::solver_presets();
    if (std::find(presets.begin(), presets.end(), s.preset) == presets.end()) t.fail("preset", "must be " + quoted_choices(presets));
    s.options = t.string("options", s.options);
    s.tolerance = t.number("tolerance", s.tolerance, [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
  }
  try {
    solve::check_settings(system, s);
  } catch (const solve::SettingsError& e) {
    if (e.command_line || !table) throw solve::SettingsError(fmt::format("a PETSc option of the command line: {}", e.what()), true);
    table->fail(s.options.empty() ? "preset" : "options", fmt::format("PETSc: {}", e.what()));
  }
  return s;
}

}  // namespace

void register_scheme(SchemeRegistration registration) {
  auto& schemes = registry();
  if (schemes.contains(registration.name))
    throw std::logic_error(fmt::format("the scheme '{}' is registered twice", registration.name));
  if (registration.default_method)
    for (const auto& [name, other] : schemes)
      if (other.default_method)
        throw std::logic_error(fmt::format("the schemes '{}' and '{}' both say they are the default method", name,
                                           registration.name));
  std::string name = registration.name;
  schemes.emplace(std::move(name), std::move(registration));
}

const SchemeRegistration* find_scheme(std::string_view name) {
  const auto& schemes = registry();
  const auto it = schemes.find(name);
  return it == schemes.end() ? nullptr : &it->second;
}

std::vector<std::string> scheme_names() {
  std::vector<std::string> names;
  for (const auto& [name, registration] : registry()) names.push_back(name);
  return names;
}

std::string default_scheme() {
  for (const auto& [name, registration] : registry())
    if (registration.default_method) return name;
  throw std::logic_error("no registered scheme is the default method");
}

std::string quoted_choices(const std::vector<std::string>& names) {
  std::string text;
  for (std::size_t k = 0; k < names.size(); ++k)
    text += fmt::format("{}\"{}\"", k == 0 ? "" : k + 1 == names.size() ? " or " : ", ", names[k]);
  return text;
}

std::unique_ptr<Scheme> make_scheme(std::string_view method, const Material& material, const SchemeOptions& options,
                                    const io::Config* method_table) {
  const SchemeRegistration* info = find_scheme(method);
  if (!info)
    throw std::invalid_argument(fmt::format("unknown method '{}': give one of {}", method, fmt::join(scheme_names(), ", ")));
  solve::SolverSettings solver;
  if (info->linear_system) {
    solver = read_solver(options.solver_table, *info->linear_system);
    if (method_table) reject_solver_keys(*method_table);
  }
  return info->make(material, options, method_table, std::move(solver));
}

}  // namespace mfsoil::scenario
