// One SPARC step on the triaxial cylinder (bench/step_case.hpp) at about 1e3, 1e4 and 1e5 points, split
// into neighbour search, stencils, and SPARC's own assembly, residual evaluations and linear solve, with
// Newton's and the linear solver's iterations. Peak memory is the process's maximum resident set: run
// one size per process (--benchmark_filter) to read it per size.
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>

#include "material/material.hpp"
#include "sparc/sparc.hpp"
#include "step_case.hpp"

namespace {

using namespace mfsoil;

// range(0): spacing in units of 0.1 mm; range(1): the [solver] preset, an index into
// solve::solver_presets() (0 "auto", 1 "direct": MUMPS's LU of the assembled Jacobian; the others the
// matrix-free Jacobian, preconditioned from the compact matrix).
void BM_SparcStep(benchmark::State& state) {
  const double spacing = static_cast<double>(state.range(0)) * 1e-4;
  sparc::SparcSettings settings;
  settings.solver = bench::preset(state.range(1));
  const auto material = make_material("hostun");
  const cloud::PointCloud initial = bench::sample(spacing);
  const scenario::BoundaryConditions bc = bench::conditions();
  sparc::Sparc scheme(*material, settings);
  double t_search = 0, t_stencils = 0, t_assembly = 0, t_solve = 0, t_setup = 0, t_residual = 0, newton = 0,
         linear = 0, neighbours = 0;
  for (auto _ : state) {
    state.PauseTiming();
    cloud::PointCloud c = initial;
    state.ResumeTiming();
    const bench::Discretised d = bench::discretise(c);
    t_search += d.search_seconds;
    t_stencils += d.stencil_seconds;
    neighbours = d.neighbours;
    scenario::StepReport report;
    try {
      report = scheme.step(c, d.ops, bc, 0.1);
    } catch (const scenario::StepFailure& e) {
      state.SkipWithError(e.what());
      break;
    }
    t_assembly += bench::seconds_of(report, "assembly");
    t_solve += bench::seconds_of(report, "linear solve");
    t_setup += bench::seconds_of(report, "preconditioner setup");
    t_residual += bench::seconds_of(report, "residual");
    newton += report.iterations;
    linear += report.linear_iterations;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["points"] = static_cast<double>(initial.size());
  state.counters["neighbours"] = neighbours;
  state.counters["search_s"] = t_search / n;
  state.counters["stencils_s"] = t_stencils / n;
  state.counters["assembly_s"] = t_assembly / n;
  state.counters["residual_s"] = t_residual / n;
  state.counters["solve_s"] = t_solve / n;
  state.counters["amg_setup_s"] = t_setup / n;
  state.counters["newton_its"] = newton / n;
  state.counters["linear_its"] = linear / n;
  state.counters["peak_rss_MiB"] = bench::peak_rss_mib();
}
BENCHMARK(BM_SparcStep)->ArgsProduct({{95, 44, 20}, {0, 1, 2, 3}})->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
