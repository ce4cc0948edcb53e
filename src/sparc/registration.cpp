// SPARC's registration: the method "sparc", its [sparc] table (docs/sparc.md) read into SparcSettings,
// whose defaults and their reasons are in sparc/sparc.hpp.
#include <cmath>
#include <memory>
#include <utility>

#include "scenario/scheme_registry.hpp"
#include "scenario/staggered_balance.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil::sparc {
namespace {

std::unique_ptr<scenario::Scheme> make_sparc(const Material& material, const scenario::SchemeOptions& options,
                                             const io::Config* table, solve::SolverSettings solver) {
  SparcSettings s;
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
    s.staggered = scenario::read_staggered_balance(t, s.staggered);
  }
  s.solver = std::move(solver);
  return std::make_unique<Sparc>(material, s);
}

// The method of a config without `method` (docs/scenarios.md). Output bytes per point: measured on the
// runs of docs/scenarios.md ("Resources").
const bool registered = (scenario::register_scheme({.name = "sparc",
                                                    .default_method = true,
                                                    .linear_system = solve::System::velocity,
                                                    .output_bytes = scenario::OutputBytes{485, 740, 350},
                                                    .make = make_sparc}),
                         true);

}  // namespace
}  // namespace mfsoil::sparc
