// One FPM step on the triaxial cylinder of bench_sparc.cpp (bench/step_case.hpp), split the same way:
// neighbour search, stencils, FPM's assembly (moduli and the velocity-pressure matrix A), the
// preconditioner's setup (or A's factorisation), the Krylov iterations or triangular solves, and the
// residual evaluations, with the number of solves or Newton steps and the linear iterations, and given
// also in products with A (4 unknowns a point) and with SPARC's compact matrix of the same cloud (3
// unknowns a point, one ring of neighbours: the unit of bench_sparc.cpp). Peak memory as in
// bench_sparc.cpp: one size per process.
#include <benchmark/benchmark.h>

#include <chrono>

#include "fpm/fpm.hpp"
#include "material/material.hpp"
#include "step_case.hpp"

namespace {

using namespace mfsoil;

// range(0): spacing in 0.1 mm; range(1): the [solver] preset as in bench_sparc.cpp: 0 "auto" ("gamg"
// beyond 500 points, as at these sizes), 1 "direct" (one SuperLU factorisation of A per step, reused
// by the defect corrections), 2 "gamg" and 3 "gmres-lu" (the preconditioner of A Q, by GAMG or A's LU,
// preconditions the Newton-Krylov corrections; no solve of A itself).
void BM_FpmStep(benchmark::State& state) {
  constexpr double dt = 0.1;
  const double spacing = static_cast<double>(state.range(0)) * 1e-4;
  fpm::FpmSettings settings;
  settings.staggered = false;  // the collocated balance, whose figures docs/benchmarks.md gives
  settings.solver = bench::preset(state.range(1));
  const auto material = make_material("hostun");
  const cloud::PointCloud initial = bench::sample(spacing);
  const scenario::BoundaryConditions bc = bench::conditions();
  fpm::Fpm scheme(*material, settings);
  bench::StepFigures figures;
  for (auto _ : state) {
    state.PauseTiming();
    cloud::PointCloud c = initial;
    state.ResumeTiming();
    const auto wall0 = std::chrono::steady_clock::now();
    const double cpu0 = bench::cpu_now();
    const bench::Discretised d = bench::discretise(c);
    scenario::StepReport report;
    try {
      report = scheme.step(c, d.ops, bc, dt);
    } catch (const scenario::StepFailure& e) {
      state.SkipWithError(e.what());
      return;
    }
    const double setup = bench::seconds_of(report, "preconditioner setup") + bench::seconds_of(report, "factorisation");
    const double residual = bench::seconds_of(report, "residual");
    const double solves = bench::seconds_of(report, "linear solve") + bench::seconds_of(report, "corrections");
    figures.add(d, bench::seconds_of(report, "assembly"), setup, solves - setup - residual, residual, report,
                bench::seconds(wall0), bench::cpu_now() - cpu0);
  }
  const double rss = bench::peak_rss_mib();
  cloud::PointCloud c = initial;
  const bench::Discretised d = bench::discretise(c);
  const sparc::SparcSettings settings_of_unit;
  double compact_product = 0.0;
  {
    const solve::SparseMatrix compact = bench::first_sparc_system(*material, settings_of_unit, c, d.ops, bc, dt).compact;
    compact_product = bench::product_seconds(compact);
  }
  const solve::SparseMatrix a = fpm::step_system(*material, settings, c, d.ops, bc, dt).matrix;
  figures.report(state, initial.size(), bench::search_seconds(c), rss, bench::product_seconds(a), bench::nonzeros_per_row(a));
  state.counters["compact_product_ms"] = 1e3 * compact_product;
  state.counters["compact_products"] = figures.cpu / figures.steps / compact_product;
}
BENCHMARK(BM_FpmStep)->ArgsProduct({{95, 44, 20}, {0, 1, 2, 3}})->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
