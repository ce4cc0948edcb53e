// Neighbour search, nanoflann kd-tree against a cell list: radius queries (about 40 neighbours),
// k-nearest (k = 45, kd-tree) and rebuild after the points move, at 1e4, 1e5 and 1e6 points.
// docs/benchmarks.md records the figures.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "cloud/neighbour_search.hpp"

using namespace mfsoil;

namespace {

// A jittered cubic lattice of about n points with unit spacing, in lattice (memory-local) order.
std::vector<Eigen::Vector3d> lattice(long n) {
  const int side = static_cast<int>(std::lround(std::cbrt(static_cast<double>(n))));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.25, 0.25);
  std::vector<Eigen::Vector3d> p;
  p.reserve(static_cast<std::size_t>(side) * side * side);
  for (int k = 0; k < side; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i) p.emplace_back(i + u(rng), j + u(rng), k + u(rng));
  return p;
}

void BM_RadiusSearch(benchmark::State& state) {
  const auto p = lattice(state.range(0));
  const cloud::NeighbourSearch search(p);
  std::vector<cloud::PointIndex> found;
  std::size_t total = 0;
  for (auto _ : state) {
    total = 0;
    for (const Eigen::Vector3d& x : p) {
      search.radius(x, 2.2, found);
      total += found.size();
    }
    benchmark::DoNotOptimize(total);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * p.size()));
  state.counters["neighbours"] = static_cast<double>(total) / static_cast<double>(p.size());
  state.counters["us_per_query"] = benchmark::Counter(1e-6 * static_cast<double>(p.size()),
                                                      benchmark::Counter::kIsIterationInvariantRate |
                                                          benchmark::Counter::kInvert);
}
BENCHMARK(BM_RadiusSearch)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_NearestSearch(benchmark::State& state) {
  const auto p = lattice(state.range(0));
  const cloud::NeighbourSearch search(p);
  std::vector<cloud::PointIndex> found;
  std::vector<double> dist;
  for (auto _ : state) {
    for (const Eigen::Vector3d& x : p) {
      search.nearest(x, 45, found, dist);
      benchmark::DoNotOptimize(found.data());
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * p.size()));
  state.counters["us_per_query"] = benchmark::Counter(1e-6 * static_cast<double>(p.size()),
                                                      benchmark::Counter::kIsIterationInvariantRate |
                                                          benchmark::Counter::kInvert);
}
BENCHMARK(BM_NearestSearch)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

// Rebuild after a small displacement of every point (a time step), the tree over the same storage.
void BM_Rebuild(benchmark::State& state) {
  auto p = lattice(state.range(0));
  cloud::NeighbourSearch search(p);
  double t = 0;
  for (auto _ : state) {
    state.PauseTiming();
    t += 1e-3;
    for (Eigen::Vector3d& x : p) x[0] += 1e-3 * std::sin(x[1] + t);
    state.ResumeTiming();
    search.rebuild();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * p.size()));
}
BENCHMARK(BM_Rebuild)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_CellListRadiusSearch(benchmark::State& state) {
  const auto p = lattice(state.range(0));
  const cloud::CellList cells(p, 2.2);
  std::vector<cloud::PointIndex> found;
  std::size_t total = 0;
  for (auto _ : state) {
    total = 0;
    for (const Eigen::Vector3d& x : p) {
      cells.radius(x, 2.2, found);
      total += found.size();
    }
    benchmark::DoNotOptimize(total);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * p.size()));
  state.counters["neighbours"] = static_cast<double>(total) / static_cast<double>(p.size());
  state.counters["us_per_query"] = benchmark::Counter(1e-6 * static_cast<double>(p.size()),
                                                      benchmark::Counter::kIsIterationInvariantRate |
                                                          benchmark::Counter::kInvert);
}
BENCHMARK(BM_CellListRadiusSearch)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_CellListRebuild(benchmark::State& state) {
  auto p = lattice(state.range(0));
  cloud::CellList cells(p, 2.2);
  double t = 0;
  for (auto _ : state) {
    state.PauseTiming();
    t += 1e-3;
    for (Eigen::Vector3d& x : p) x[0] += 1e-3 * std::sin(x[1] + t);
    state.ResumeTiming();
    cells.rebuild();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * p.size()));
}
BENCHMARK(BM_CellListRebuild)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

}  // namespace
