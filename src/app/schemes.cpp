#include "app/schemes.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "scenario/homogeneous_scheme.hpp"

#include "fpm/fpm.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil::app {
namespace {

// The names solve::make_linear_solver knows, quoted, for the error that names the key.
void check_linear_solver(const io::Config& table, const std::string& kind) {
  const auto& kinds = solve::linear_solver_kinds();
  if (std::find(kinds.begin(), kinds.end(), kind) != kinds.end()) return;
  std::string expected;
  for (std::size_t k = 0; k < kinds.size(); ++k)
    expected += fmt::format("{}\"{}\"", k == 0 ? "" : k + 1 == kinds.size() ? " or " : ", ", kinds[k]);
  table.fail("linear_solver", "must be " + expected);
}

// "gmres-ilut"'s fill: the ilu_drop and ilu_row_entries keys of a method's table (solve::PreconditionerOptions).
void read_ilut(const io::Config& t, double& drop, int& row_entries) {
  drop = t.number("ilu_drop", drop, [](double x) { return x >= 0 && x < 1; }, "must lie in [0, 1)");
  row_entries = static_cast<int>(t.number("ilu_row_entries", row_entries,
                                          [](double x) { return x >= 1 && x <= 100000 && x == std::floor(x); },
                                          "must be a whole number in [1, 100000]"));
}

}  // namespace

std::unique_ptr<scenario::Scheme> make_scheme(std::string_view method, const Material& material,
                                              const SchemeOptions& options, const io::Config* method_table) {
  if (method == "homogeneous") {
    if (method_table) method_table->fail("homogeneous", "the homogeneous scheme has no parameters");
    return std::make_unique<scenario::HomogeneousScheme>(material, options.jaumann);
  }
  if (method == "sparc") {
    sparc::SparcSettings s;  // defaults and their reasons: sparc/sparc.hpp, docs/sparc.md
    s.jaumann = options.jaumann;
    if (method_table) {
      const io::Config& t = *method_table;
      s.tolerance = t.number("tolerance", s.tolerance, [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
      s.max_iterations = static_cast<int>(t.number("max_iterations", s.max_iterations,
                                                   [](double x) { return x >= 1 && x == std::floor(x); },
                                                   "must be a whole number >= 1"));
      s.max_halvings = static_cast<int>(t.number("max_halvings", s.max_halvings,
                                                 [](double x) { return x >= 0 && x <= 50 && x == std::floor(x); },
                                                 "must be a whole number in [0, 50]"));
      s.linear_solver = t.string("linear_solver", s.linear_solver);
      check_linear_solver(t, s.linear_solver);
      s.linear_tolerance = t.number("linear_tolerance", s.linear_tolerance,
                                    [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
      read_ilut(t, s.ilu_drop, s.ilu_row_entries);
      s.amg_inner_tolerance = t.number("amg_inner_tolerance", s.amg_inner_tolerance,
                                       [](double x) { return x >= 0 && x < 1; }, "must lie in [0, 1)");
    }
    return std::make_unique<sparc::Sparc>(material, s);
  }
  // ---- register further schemes here: read their settings from *method_table (may be nullptr) ----
  if (method == "fpm") {
    fpm::FpmSettings s;  // defaults and their reasons: fpm/fpm.hpp, docs/fpm.md
    s.jaumann = options.jaumann;
    if (method_table) {
      const io::Config& t = *method_table;
      s.dt_virt_factor = t.number("dt_virt_factor", s.dt_virt_factor, [](double x) { return x >= 0 && x <= 1e6; },
                                  "must lie in [0, 1e6]");
      s.moduli_floor = t.number("moduli_floor", s.moduli_floor, [](double x) { return x > 0 && x < 1; },
                                "must lie in (0, 1)");
      s.tangent_bound = t.boolean("tangent_bound", s.tangent_bound);
      s.max_corrections = static_cast<int>(t.number("max_corrections", s.max_corrections,
                                                    [](double x) { return x >= 0 && x <= 1000 && x == std::floor(x); },
                                                    "must be a whole number in [0, 1000]"));
      s.tolerance = t.number("tolerance", s.tolerance, [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
      s.max_newton_iterations = static_cast<int>(t.number("max_newton_iterations", s.max_newton_iterations,
                                                          [](double x) { return x >= 0 && x <= 1000 && x == std::floor(x); },
                                                          "must be a whole number in [0, 1000]"));
      s.linear_solver = t.string("linear_solver", s.linear_solver);
      check_linear_solver(t, s.linear_solver);
      s.linear_tolerance = t.number("linear_tolerance", s.linear_tolerance,
                                    [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
      read_ilut(t, s.ilu_drop, s.ilu_row_entries);
      s.refactor_after = static_cast<int>(t.number("refactor_after", s.refactor_after,
                                                   [](double x) { return x >= 0 && x <= 1000 && x == std::floor(x); },
                                                   "must be a whole number in [0, 1000]"));
    }
    return std::make_unique<fpm::Fpm>(material, s);
  }
  throw std::invalid_argument(fmt::format("unknown method '{}': give fpm, sparc or homogeneous", method));
}

}  // namespace mfsoil::app
