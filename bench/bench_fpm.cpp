// One FPM step on the triaxial cylinder of bench_sparc.cpp (bench/step_case.hpp), split the same way:
// neighbour search, stencils, FPM's assembly (moduli and the velocity-pressure matrix) and its linear
// solves (the first solve and the defect corrections, each with its residual), with the number of solves
// and the linear solver's iterations. Peak memory as in bench_sparc.cpp: one size per process.
#include <benchmark/benchmark.h>

#include "fpm/fpm.hpp"
#include "material/material.hpp"
#include "step_case.hpp"

namespace {

using namespace mfsoil;

// range(0): spacing in 0.1 mm; range(1): the [solver] preset as in bench_sparc.cpp ("direct": one LU
// of A per step, reused by the corrections; the iterative ones: their preconditioner of A preconditions
// the Newton-Krylov corrections).
void BM_FpmStep(benchmark::State& state) {
  const double spacing = static_cast<double>(state.range(0)) * 1e-4;
  fpm::FpmSettings settings;
  settings.solver = bench::preset(state.range(1));
  const auto material = make_material("hostun");
  const cloud::PointCloud initial = bench::sample(spacing);
  const scenario::BoundaryConditions bc = bench::conditions();
  fpm::Fpm scheme(*material, settings);
  double t_search = 0, t_stencils = 0, t_assembly = 0, t_solve = 0, t_setup = 0, solves = 0, linear = 0, neighbours = 0;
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
    t_solve += bench::seconds_of(report, "linear solve") + bench::seconds_of(report, "corrections");
    t_setup += bench::seconds_of(report, "preconditioner setup");
    solves += report.iterations;
    linear += report.linear_iterations;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["points"] = static_cast<double>(initial.size());
  state.counters["neighbours"] = neighbours;
  state.counters["search_s"] = t_search / n;
  state.counters["stencils_s"] = t_stencils / n;
  state.counters["assembly_s"] = t_assembly / n;
  state.counters["solve_s"] = t_solve / n;
  state.counters["amg_setup_s"] = t_setup / n;
  state.counters["solves"] = solves / n;
  state.counters["linear_its"] = linear / n;
  state.counters["peak_rss_MiB"] = bench::peak_rss_mib();
}
BENCHMARK(BM_FpmStep)->ArgsProduct({{95, 44, 20}, {0, 1, 2, 3}})->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
