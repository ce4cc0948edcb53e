#include "app/schemes.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "scenario/homogeneous_scheme.hpp"

#include "fpm/fpm.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil::app {
namespace {

// The keys the [solver] table took over from [sparc] and [fpm]: an error naming the new one.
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
    if (std::find(presets.begin(), presets.end(), s.preset) == presets.end()) {
      std::string expected;
      for (std::size_t k = 0; k < presets.size(); ++k)
        expected += fmt::format("{}\"{}\"", k == 0 ? "" : k + 1 == presets.size() ? " or " : ", ", presets[k]);
      t.fail("preset", "must be " + expected);
    }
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

// The [sparc] table (docs/sparc.md); defaults and their reasons: sparc/sparc.hpp.
std::unique_ptr<scenario::Scheme> make_sparc(const Material& material, const SchemeOptions& options,
                                             const io::Config* table, solve::SolverSettings solver) {
  sparc::SparcSettings s;
  s.jaumann = options.jaumann;
  if (table) {
    const io::Config& t = *table;
    s.tolerance = t.number("tolerance", s.tolerance, [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
    s.max_iterations = static_cast<int>(t.number("max_iterations", s.max_iterations,
                                                 [](double x) { return x >= 1 && x == std::floor(x); },
                                                 "must be a whole number >= 1"));
    s.max_halvings = static_cast<int>(t.number("max_halvings", s.max_halvings,
                                               [](double x) { return x >= 0 && x <= 50 && x == std::floor(x); },
                                               "must be a whole number in [0, 50]"));
    reject_solver_keys(t);
  }
  s.solver = std::move(solver);
  return std::make_unique<sparc::Sparc>(material, s);
}

// The [fpm] table (docs/fpm.md); defaults and their reasons: fpm/fpm.hpp.
std::unique_ptr<scenario::Scheme> make_fpm(const Material& material, const SchemeOptions& options,
                                           const io::Config* table, solve::SolverSettings solver) {
  fpm::FpmSettings s;
  s.jaumann = options.jaumann;
  if (table) {
    const io::Config& t = *table;
    const auto whole = [](double x) { return x >= 0 && x <= 1000 && x == std::floor(x); };
    s.dt_virt_factor = t.number("dt_virt_factor", s.dt_virt_factor, [](double x) { return x >= 0 && x <= 1e6; },
                                "must lie in [0, 1e6]");
    s.moduli_floor = t.number("moduli_floor", s.moduli_floor, [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
    s.tangent_bound = t.boolean("tangent_bound", s.tangent_bound);
    s.max_corrections =
        static_cast<int>(t.number("max_corrections", s.max_corrections, whole, "must be a whole number in [0, 1000]"));
    s.tolerance = t.number("tolerance", s.tolerance, [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
    s.max_newton_iterations = static_cast<int>(
        t.number("max_newton_iterations", s.max_newton_iterations, whole, "must be a whole number in [0, 1000]"));
    reject_solver_keys(t);
    s.refactor_after =
        static_cast<int>(t.number("refactor_after", s.refactor_after, whole, "must be a whole number in [0, 1000]"));
  }
  s.solver = std::move(solver);
  return std::make_unique<fpm::Fpm>(material, s);
}

std::unique_ptr<scenario::Scheme> make_homogeneous(const Material& material, const SchemeOptions& options,
                                                   const io::Config* table, solve::SolverSettings) {
  if (table) table->fail("homogeneous", "the homogeneous scheme has no parameters");
  return std::make_unique<scenario::HomogeneousScheme>(material, options.jaumann);
}

}  // namespace

const std::vector<SchemeInfo>& schemes() {
  static const std::vector<SchemeInfo> table{
      {"sparc", solve::System::velocity, make_sparc},
      {"fpm", solve::System::velocity_pressure, make_fpm},
      {"homogeneous", std::nullopt, make_homogeneous},
  };
  return table;
}

const SchemeInfo* find_scheme(std::string_view name) {
  for (const SchemeInfo& s : schemes())
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<std::string> scheme_names() {
  std::vector<std::string> names;
  for (const SchemeInfo& s : schemes()) names.push_back(s.name);
  return names;
}

std::unique_ptr<scenario::Scheme> make_scheme(std::string_view method, const Material& material,
                                              const SchemeOptions& options, const io::Config* method_table) {
  const SchemeInfo* info = find_scheme(method);
  if (!info)
    throw std::invalid_argument(fmt::format("unknown method '{}': give one of {}", method, fmt::join(scheme_names(), ", ")));
  solve::SolverSettings solver;
  if (info->linear_system) solver = read_solver(options.solver_table, *info->linear_system);
  return info->make(material, options, method_table, std::move(solver));
}

}  // namespace mfsoil::app
