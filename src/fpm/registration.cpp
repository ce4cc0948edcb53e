// FPM's registration: the method "fpm", its [fpm] table (docs/fpm.md) read into FpmSettings, whose
// defaults and their reasons are in fpm/fpm.hpp.
#include <cmath>
#include <memory>
#include <utility>

#include "fpm/fpm.hpp"
#include "scenario/scheme_registry.hpp"
#include "scenario/staggered_balance.hpp"

namespace mfsoil::fpm {
namespace {

std::unique_ptr<scenario::Scheme> make_fpm(const Material& material, const scenario::SchemeOptions& options,
                                           const io::Config* table, solve::SolverSettings solver) {
  FpmSettings s;
  s.jaumann = options.jaumann;
  if (table) {
    const io::Config& t = *table;
    const auto whole = [](double x) { return x >= 0 && x <= 1000 && x == std::floor(x); };
    s.dt_virt_factor = t.number("dt_virt_factor", s.dt_virt_factor, [](double x) { return x >= 0 && x <= 1e6; },
                                "must lie in [0, 1e6]");
    s.moduli_floor = t.number("moduli_floor", s.moduli_floor, [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
    s.tangent_bound = t.boolean("tangent_bound", s.tangent_bound);
    s.staggered = scenario::read_staggered_balance(t, s.staggered);
    s.max_corrections =
        static_cast<int>(t.number("max_corrections", s.max_corrections, whole, "must be a whole number in [0, 1000]"));
    s.tolerance = t.number("tolerance", s.tolerance, [](double x) { return x > 0 && x < 1; }, "must lie in (0, 1)");
    s.max_newton_iterations = static_cast<int>(
        t.number("max_newton_iterations", s.max_newton_iterations, whole, "must be a whole number in [0, 1000]"));
    s.refactor_after =
        static_cast<int>(t.number("refactor_after", s.refactor_after, whole, "must be a whole number in [0, 1000]"));
  }
  s.solver = std::move(solver);
  return std::make_unique<Fpm>(material, s);
}

// Output bytes per point: measured on the runs of docs/scenarios.md ("Resources").
const bool registered = (scenario::register_scheme({.name = "fpm",
                                                    .default_method = false,
                                                    .linear_system = solve::System::velocity_pressure,
                                                    .output_bytes = scenario::OutputBytes{520, 800, 375},
                                                    .make = make_fpm}),
                         true);

}  // namespace
}  // namespace mfsoil::fpm
