// Neighbour search, nanoflann kd-tree against a cell list, at 1e4, 1e5 and 1e6 points (3D jittered
// lattice, radius 2.2 spacings, about 45 neighbours): build, radius_all (the neighbour lists of every
// point, what a step of FPM or SPARC needs; into lists reused from the last step) and the two together,
// in points per second
// (items_per_second); k-nearest (k = 20, what adapt_smoothing_length asks) on the kd-tree.
// docs/benchmarks.md, "WMLS stencils and neighbour search", records the figures.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "cloud/neighbour_search.hpp"
#include "cloud/point_cloud.hpp"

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

// The same points reordered along a Z-order (Morton) curve of cells of the search radius
// (cloud::morton_order, as cloud::sort_for_locality does to a whole cloud): neighbours in space become
// neighbours in memory in all three directions, not only along x.
std::vector<Eigen::Vector3d> morton_lattice(long n) {
  const auto p = lattice(n);
  std::vector<Eigen::Vector3d> q;
  q.reserve(p.size());
  for (std::size_t i : cloud::morton_order(p, 2.2)) q.push_back(p[i]);
  return q;
}

constexpr double radius = 2.2;

void per_point(benchmark::State& state, std::size_t points, std::size_t neighbours = 0) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(points));
  state.counters["points"] = static_cast<double>(points);
  if (neighbours > 0) state.counters["nb_mean"] = static_cast<double>(neighbours) / static_cast<double>(points);
}

// Moves every point a little (a time step), outside the timing: a rebuild must not profit from a tree
// or grid that is still valid.
void move(std::vector<Eigen::Vector3d>& p, double t) {
  for (Eigen::Vector3d& x : p) x[0] += 1e-3 * std::sin(x[1] + t);
}

void BM_KdTreeBuild(benchmark::State& state) {
  auto p = lattice(state.range(0));
  cloud::NeighbourSearch search(p);
  double t = 0;
  for (auto _ : state) {
    state.PauseTiming();
    move(p, t += 1e-3);
    state.ResumeTiming();
    search.rebuild();
  }
  per_point(state, p.size());
}
BENCHMARK(BM_KdTreeBuild)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_KdTreeRadiusAll(benchmark::State& state) {
  const auto p = state.range(1) ? morton_lattice(state.range(0)) : lattice(state.range(0));
  const cloud::NeighbourSearch search(p);
  const std::vector<double> h(p.size(), radius);
  cloud::NeighbourLists lists;  // reused, as in a time loop: one untimed step first
  search.radius_all(h, lists);
  for (auto _ : state) {
    search.radius_all(h, lists);
    benchmark::DoNotOptimize(lists.indices.data());
  }
  const std::size_t found = lists.indices.size();
  per_point(state, p.size(), found);
}
// Second argument: 0 lattice order, 1 Morton order.
BENCHMARK(BM_KdTreeRadiusAll)
    ->ArgsProduct({{10'000, 100'000, 1'000'000}, {0, 1}})
    ->ArgNames({"n", "morton"})
    ->Unit(benchmark::kMillisecond);

// Build and search together: the cost of new neighbour lists after the points moved, in a time loop
// (structure and lists keep their storage from the step before).
void BM_KdTreeBuildAndRadiusAll(benchmark::State& state) {
  auto p = lattice(state.range(0));
  const std::vector<double> h(p.size(), radius);
  cloud::NeighbourSearch search(p);
  cloud::NeighbourLists lists;
  search.radius_all(h, lists);  // the step before: lists with their storage
  double t = 0;
  for (auto _ : state) {
    state.PauseTiming();
    move(p, t += 1e-3);
    state.ResumeTiming();
    search.rebuild();
    search.radius_all(h, lists);
    benchmark::DoNotOptimize(lists.indices.data());
  }
  const std::size_t found = lists.indices.size();
  per_point(state, p.size(), found);
}
BENCHMARK(BM_KdTreeBuildAndRadiusAll)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_KdTreeNearest20(benchmark::State& state) {
  const auto p = lattice(state.range(0));
  const cloud::NeighbourSearch search(p);
  std::vector<cloud::PointIndex> found;
  std::vector<double> dist;
  for (auto _ : state) {
    for (const Eigen::Vector3d& x : p) {
      search.nearest(x, 20, found, dist);
      benchmark::DoNotOptimize(found.data());
    }
  }
  per_point(state, p.size());
}
BENCHMARK(BM_KdTreeNearest20)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_CellListBuild(benchmark::State& state) {
  auto p = lattice(state.range(0));
  cloud::CellList cells(p, radius);
  double t = 0;
  for (auto _ : state) {
    state.PauseTiming();
    move(p, t += 1e-3);
    state.ResumeTiming();
    cells.rebuild();
  }
  per_point(state, p.size());
}
BENCHMARK(BM_CellListBuild)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_CellListRadiusAll(benchmark::State& state) {
  const auto p = state.range(1) ? morton_lattice(state.range(0)) : lattice(state.range(0));
  const cloud::CellList cells(p, radius);
  const std::vector<double> h(p.size(), radius);
  cloud::NeighbourLists lists;  // reused, as in a time loop: one untimed step first
  cells.radius_all(h, lists);
  for (auto _ : state) {
    cells.radius_all(h, lists);
    benchmark::DoNotOptimize(lists.indices.data());
  }
  const std::size_t found = lists.indices.size();
  per_point(state, p.size(), found);
}
BENCHMARK(BM_CellListRadiusAll)
    ->ArgsProduct({{10'000, 100'000, 1'000'000}, {0, 1}})
    ->ArgNames({"n", "morton"})
    ->Unit(benchmark::kMillisecond);

void BM_CellListBuildAndRadiusAll(benchmark::State& state) {
  auto p = lattice(state.range(0));
  const std::vector<double> h(p.size(), radius);
  cloud::CellList cells(p, radius);
  cloud::NeighbourLists lists;
  cells.radius_all(h, lists);  // the step before: lists with their storage
  double t = 0;
  for (auto _ : state) {
    state.PauseTiming();
    move(p, t += 1e-3);
    state.ResumeTiming();
    cells.rebuild();
    cells.radius_all(h, lists);
    benchmark::DoNotOptimize(lists.indices.data());
  }
  const std::size_t found = lists.indices.size();
  per_point(state, p.size(), found);
}
BENCHMARK(BM_CellListBuildAndRadiusAll)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

}  // namespace
