// One SPARC step on the triaxial cylinder (smooth plates, sigma_c = 100 kPa, dense Hostun sand, moving
// with the homogeneous field), at about 1e3, 1e4 and 1e5 points, split into neighbour search, stencils,
// and SPARC's own assembly, residual evaluations and linear solve. Peak memory is the process's maximum
// resident set: run one size per process (--benchmark_filter) to read it per size.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <string>

#include "cloud/generators.hpp"
#include "cloud/neighbour_search.hpp"
#include "material/material.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;

cloud::PointCloud sample(double spacing) {
  cloud::CylinderSpec spec;
  spec.height = spec.diameter = 0.1;
  spec.spacing = spacing;
  spec.smoothing_ratio = 2.2;
  cloud::PointCloud c = cloud::make_cylinder(spec);
  for (std::size_t i = 0; i < c.size(); ++i) {
    c.stress[i] = -100.0 * Tensor::Identity();
    c.void_ratio[i] = 0.67;
    c.density[i] = 2.65 / 1.67;
    const Vector3& x = c.position[i];
    c.velocity[i] = Vector3(-1e-3 * x[0], 0.3e-3 * x[1], 0.3e-3 * x[2]);
  }
  return c;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// range(0): spacing in units of 0.1 mm; range(1): linear solver, 0 = sparse LU of the Jacobian, 1 = BiCGSTAB
// with the sparse LU of the compact preconditioner, 2 = BiCGSTAB with its incomplete LU.
void BM_SparcStep(benchmark::State& state) {
  const double spacing = static_cast<double>(state.range(0)) * 1e-4;
  sparc::SparcSettings settings;
  static const char* const kinds[] = {"lu", "bicgstab", "bicgstab-ilut"};
  settings.linear_solver = kinds[state.range(1)];
  settings.linear_tolerance = 1e-10;
  const auto material = make_material("hostun");
  const cloud::PointCloud initial = sample(spacing);
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2),
                               {wmls::DifferentialOperator::first(0), wmls::DifferentialOperator::first(1),
                                wmls::DifferentialOperator::first(2)});
  scenario::BoundaryConditions bc;
  bc.plate_velocity = -1e-4;
  bc.confining_pressure = 100.0;
  sparc::Sparc scheme(*material, settings);
  double t_search = 0, t_stencils = 0, t_assembly = 0, t_solve = 0, t_residual = 0, newton = 0, linear = 0;
  std::size_t neighbours = 0;
  for (auto _ : state) {
    state.PauseTiming();
    cloud::PointCloud c = initial;
    state.ResumeTiming();
    auto t0 = std::chrono::steady_clock::now();
    cloud::NeighbourSearch search(c.position);
    t_search += seconds(t0);
    t0 = std::chrono::steady_clock::now();
    scenario::Discretisation ops;
    std::vector<double> h = c.smoothing_length;
    ops.stencils = cloud::build_all_stencils(search, c.position, h, builder);
    t_stencils += seconds(t0);
    const auto report = scheme.step(c, ops, bc, 0.1);
    t_assembly += report.seconds.at("assembly");
    t_solve += report.seconds.at("linear solve");
    t_residual += report.seconds.at("residual");
    newton += report.iterations;
    linear += report.linear_iterations;
    neighbours = 0;
    for (const auto& s : ops.stencils) neighbours += s.neighbours.size();
  }
  const double n = static_cast<double>(state.iterations());
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["points"] = static_cast<double>(initial.size());
  state.counters["neighbours"] = static_cast<double>(neighbours) / static_cast<double>(initial.size());
  state.counters["search_s"] = t_search / n;
  state.counters["stencils_s"] = t_stencils / n;
  state.counters["assembly_s"] = t_assembly / n;
  state.counters["residual_s"] = t_residual / n;
  state.counters["solve_s"] = t_solve / n;
  state.counters["newton_its"] = newton / n;
  state.counters["linear_its"] = linear / n;
  state.counters["peak_rss_MiB"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
}
// Spacings 9.5 mm, 4.4 mm and 2 mm give about 1e3, 1e4 and 1e5 points.
BENCHMARK(BM_SparcStep)->Args({95, 0})->Args({95, 1})->Args({95, 2})->Args({44, 0})->Args({44, 1})->Args({20, 1})
    ->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
