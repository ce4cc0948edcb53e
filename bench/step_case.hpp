// The cloud and the timing helpers of the one-step benchmarks of SPARC and FPM (bench_sparc.cpp,
// bench_fpm.cpp), shared so that both methods run on the same sample and are split the same way.
#pragma once

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <cstddef>
#include <string>
#include <vector>

#include "cloud/generators.hpp"
#include "cloud/neighbour_search.hpp"
#include "scenario/scheme.hpp"
#include "solve/linear_solver.hpp"
#include "wmls/stencil.hpp"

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

// The framework's discretisation of one step, timed in its two parts: the neighbour search (kd-tree
// build and radius query of every point, radius h) and the gradient stencils on the lists found.
struct Discretised {
  scenario::Discretisation ops;
  double search_seconds = 0, stencil_seconds = 0;
  double neighbours = 0;  // per point
};
inline Discretised discretise(const cloud::PointCloud& c) {
  Discretised d;
  auto t0 = std::chrono::steady_clock::now();
  cloud::NeighbourSearch search(c.position);
  cloud::NeighbourLists lists;
  search.radius_all(c.smoothing_length, lists);
  d.search_seconds = seconds(t0);
  t0 = std::chrono::steady_clock::now();
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2),
                               {wmls::DifferentialOperator::first(0), wmls::DifferentialOperator::first(1),
                                wmls::DifferentialOperator::first(2)});
  d.ops.stencils.resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    builder.build(c.position, c.position[i], static_cast<wmls::PointIndex>(i), lists.of(i), c.smoothing_length[i],
                  d.ops.stencils[i]);
  d.stencil_seconds = seconds(t0);
  d.neighbours = static_cast<double>(lists.indices.size()) / static_cast<double>(c.size());
  return d;
}

inline double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}


}  // namespace mfsoil::bench
