// One SPARC step on the triaxial cylinder (bench/step_case.hpp) at about 1e3, 1e4 and 1e5 points, split
// into neighbour search, stencils, and SPARC's own assembly, preconditioner setup, Krylov iterations and
// residual evaluations, with Newton's and the linear solver's iterations, and given also in products
// with the step's compact matrix (bench::StepFigures). Peak memory is the process's maximum resident
// set: run one size per process (--benchmark_filter) to read it per size.
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>

#include "material/material.hpp"
#include "sparc/sparc.hpp"
#include "step_case.hpp"

namespace {

using namespace mfsoil;

// range(0): spacing in units of 0.1 mm (95, 44, 20: 1 140, 9 984, 104 244 points); range(1): the
// [solver] preset, an index into solve::solver_presets(): 0 "auto" (at these sizes, all beyond 500
// points, "gamg" with its fallback to "gmres-lu"), 1 "direct" (SuperLU of the assembled exact
// Jacobian), 2 "gamg" and 3 "gmres-lu" (the matrix-free exact Jacobian, preconditioned by GAMG or the
// LU of the compact matrix).
void step(benchmark::State& state, bool staggered) {
  constexpr double dt = 0.1;
  const double spacing = static_cast<double>(state.range(0)) * 1e-4;
  sparc::SparcSettings settings;
  settings.solver = bench::preset(state.range(1));
  settings.staggered = staggered;
  const auto material = make_material("hostun");
  const cloud::PointCloud initial = bench::sample(spacing);
  const scenario::BoundaryConditions bc = bench::conditions();
  sparc::Sparc scheme(*material, settings);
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
    const double setup = bench::seconds_of(report, "preconditioner setup");
    figures.add(d, bench::seconds_of(report, "assembly"), setup, bench::seconds_of(report, "linear solve") - setup,
                bench::seconds_of(report, "residual"), report, bench::seconds(wall0), bench::cpu_now() - cpu0);
  }
  const double rss = bench::peak_rss_mib();
  cloud::PointCloud c = initial;
  const bench::Discretised d = bench::discretise(c);
  const sparc::SparcSettings settings_of_unit;
  const solve::SparseMatrix compact = bench::first_sparc_system(*material, settings_of_unit, c, d.ops, bc, dt).compact;
  figures.report(state, initial.size(), bench::search_seconds(c), rss, bench::product_seconds(compact), bench::nonzeros_per_row(compact));
}
void BM_SparcStep(benchmark::State& state) { step(state, false); }
BENCHMARK(BM_SparcStep)->ArgsProduct({{95, 44, 20}, {0, 1, 2, 3}})->Unit(benchmark::kMillisecond)->Iterations(1);

// The same step with the staggered balance (docs/sparc.md, "The staggered balance"): its stress points'
// law evaluations, divergence and Jacobian in the residual and assembly figures; in units of the same
// compact matrix's product as the collocated case, so that the two compare directly.
void BM_SparcStepStaggered(benchmark::State& state) { step(state, true); }
BENCHMARK(BM_SparcStepStaggered)->ArgsProduct({{95, 44}, {0, 1, 3}})->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
