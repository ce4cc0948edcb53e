// The cloud and the timing helpers of the one-step benchmarks of SPARC and FPM (bench_sparc.cpp,
// bench_fpm.cpp) and of the solver study (bench_solvers.cpp), shared so that the methods run on the
// same sample, are split the same way and are given in the same unit: one sparse matrix-vector product
// of the step's size, measured in the same process.
#pragma once

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <cstddef>
#include <ctime>
#include <string>
#include <vector>

#include "cloud/generators.hpp"
#include "cloud/neighbour_search.hpp"
#include "material/material.hpp"
#include "scenario/apparatus.hpp"
#include "scenario/point_conditions.hpp"
#include "scenario/scenario.hpp"
#include "scenario/scheme.hpp"
#include "solve/linear_solver.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil::bench {

// The triaxial cylinder (0.1 m x 0.1 m) of dense Hostun sand at sigma_c = 100 kPa, moving with the
// homogeneous field of the plate (-1e-4 m/s top plate; lateral expansion 0.3 of the axial rate);
// jitter: the points' random displacement as a fraction of the spacing (cloud::CylinderSpec).
inline cloud::PointCloud sample(double spacing, double jitter = 0.0) {
  cloud::CylinderSpec spec;
  spec.height = spec.diameter = 0.1;
  spec.spacing = spacing;
  spec.jitter = jitter;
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

inline scenario::BoundaryConditions conditions() {
  scenario::BoundaryConditions bc;
  bc.plate_velocity = -1e-4;
  bc.confining_pressure = 100.0;
  return bc;
}

// A part's time from a step's report, 0 where the scheme did not report it.
inline double seconds_of(const scenario::StepReport& r, const char* key) {
  const auto it = r.seconds.find(key);
  return it == r.seconds.end() ? 0.0 : it->second;
}

// The benchmarks' solver argument: the index into solve::solver_presets() ("auto", "direct", ...).
inline solve::SolverSettings preset(long index) {
  solve::SolverSettings s;
  s.preset = solve::solver_presets().at(static_cast<std::size_t>(index));
  return s;
}

inline double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The discretisation of one step as `mfsoil run` makes it before every step (scenario::OperatorBuilder
// with the default [wmls] settings: smoothing lengths from the 30th neighbour, gradient stencils grown
// to the condition bound, the boundary correction, and the second-derivative stencils of SPARC's compact
// matrix), timed whole; search_seconds() gives the neighbour search's share of it, timed apart.
struct Discretised {
  scenario::Discretisation ops;
  double seconds = 0;
  double neighbours = 0;  // per point
};
inline Discretised discretise(cloud::PointCloud& c) {
  Discretised d;
  const auto t0 = std::chrono::steady_clock::now();
  d.ops = scenario::OperatorBuilder(scenario::WmlsSettings{}).build(c);
  d.seconds = seconds(t0);
  d.neighbours = static_cast<double>(d.ops.neighbours.indices.size()) / static_cast<double>(c.size());
  return d;
}
// The neighbour search of discretise(c) alone: the kd-tree, the k-nearest query for the smoothing
// lengths and the radius query of every point (OperatorBuilder::build's own queries inside the stencils'
// growth are not separable from it, and count as the stencils').
inline double search_seconds(const cloud::PointCloud& c) {
  const scenario::WmlsSettings settings;
  const auto t0 = std::chrono::steady_clock::now();
  const cloud::NeighbourSearch search(c.position);
  const std::vector<double> h = cloud::adapt_smoothing_length(search, c.position, 0.0, settings.neighbours, settings.margin);
  cloud::NeighbourLists lists;
  search.radius_all(h, lists);
  benchmark::DoNotOptimize(lists.indices.data());
  return seconds(t0);
}

inline double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

// The process's CPU time, s: the machine is shared, and the schemes run on one thread, so CPU time is
// what the load disturbs least.
inline double cpu_now() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Mean CPU time of y = m x (Eigen, compressed rows) over at least 0.2 s: the unit that step and solve
// times are given in, since it scales with the machine and its load as the schemes' own sparse work does.
inline double product_seconds(const solve::SparseMatrix& matrix) {
  const Eigen::SparseMatrix<double, Eigen::RowMajor, int> m = matrix;
  const Eigen::VectorXd x = Eigen::VectorXd::Ones(m.cols());
  Eigen::VectorXd y(m.rows());
  int k = 0;
  const double t0 = cpu_now();
  do {
    y.noalias() = m * x;
    benchmark::DoNotOptimize(y.data());
    ++k;
  } while (cpu_now() - t0 < 0.2);
  return (cpu_now() - t0) / k;
}

// SPARC's system of the sample's first Newton iterate (the prescribed velocities imposed on the
// sample's field), without the exact Jacobian: its compact matrix (3 unknowns a point, one ring of
// neighbours) gives the unit product. Its action refers to the arguments, which must outlive it.
inline sparc::StepSystem first_sparc_system(const Material& material, const sparc::SparcSettings& settings,
                                            const cloud::PointCloud& c, const scenario::Discretisation& ops,
                                            const scenario::BoundaryConditions& bc, double dt) {
  Eigen::VectorXd v(3 * static_cast<Eigen::Index>(c.size()));
  for (std::size_t i = 0; i < c.size(); ++i)
    v.segment<3>(3 * static_cast<Eigen::Index>(i)) =
        scenario::with_prescribed_velocity(c.velocity[i], scenario::point_conditions(c, i, bc));
  return sparc::step_system(material, settings, c, ops, bc, dt, v, false);
}

// One step of a scheme as the benchmarks report it, per step. The parts are the wall clock's inside
// the step (scenario::StepReport::seconds); `solve` is the Krylov iterations or triangular solves
// alone, without the preconditioner's setup and the residuals, which are given apart.
struct StepFigures {
  double discretisation = 0, assembly = 0, setup = 0, solve = 0, residual = 0;
  double newton = 0, linear = 0;  // Newton iterations (or FPM's solves) and linear iterations
  double wall = 0, cpu = 0;       // the whole step with its discretisation
  double neighbours = 0;          // per point
  int steps = 0;

  void add(const Discretised& d, double assembly_s, double setup_s, double solve_s, double residual_s,
           const scenario::StepReport& r, double wall_s, double cpu_s) {
    discretisation += d.seconds;
    neighbours = d.neighbours;
    assembly += assembly_s;
    setup += setup_s;
    solve += solve_s;
    residual += residual_s;
    newton += r.iterations;
    linear += r.linear_iterations;
    wall += wall_s;
    cpu += cpu_s;
    ++steps;
  }

  // The counters of one benchmark: seconds and iterations per step, the search's share of the
  // discretisation (search_s, timed apart), the unit product (product_s, CPU time) and the step's CPU
  // time in it ("products"), the peak memory, read before the unit's matrix was built.
  void report(benchmark::State& state, std::size_t points, double search_s, double rss_mib, double product_s,
              double nonzeros_per_row) const {
    const double n = steps;
    state.counters["points"] = static_cast<double>(points);
    state.counters["neighbours"] = neighbours;
    state.counters["search_s"] = search_s;
    state.counters["stencils_s"] = discretisation / n - search_s;
    state.counters["assembly_s"] = assembly / n;
    state.counters["setup_s"] = setup / n;
    state.counters["solve_s"] = solve / n;
    state.counters["residual_s"] = residual / n;
    state.counters["newton_its"] = newton / n;
    state.counters["linear_its"] = linear / n;
    state.counters["its_per_newton"] = newton > 0 ? linear / newton : 0.0;
    state.counters["wall_s"] = wall / n;
    state.counters["cpu_s"] = cpu / n;
    state.counters["product_ms"] = 1e3 * product_s;
    state.counters["product_nnz_per_row"] = nonzeros_per_row;
    state.counters["products"] = cpu / n / product_s;
    state.counters["peak_rss_MiB"] = rss_mib;
  }
};

inline double nonzeros_per_row(const solve::SparseMatrix& m) {
  return static_cast<double>(m.nonZeros()) / static_cast<double>(m.rows());
}

}  // namespace mfsoil::bench
