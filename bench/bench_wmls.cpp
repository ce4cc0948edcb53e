// WMLS stencil construction (3D, degree 2, 30-60 neighbours) and operator application, at 1e4, 1e5 and
// 1e6 points. docs/benchmarks.md ("WMLS and neighbour search") records the figures and the command.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "cloud/neighbour_search.hpp"
#include "wmls/sparse_operator.hpp"
#include "wmls/stencil.hpp"

using namespace mfsoil;
using wmls::DifferentialOperator;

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

std::vector<DifferentialOperator> five_operators() {  // value, gradient, Laplacian: what FPM/SPARC need
  return {DifferentialOperator::value(), DifferentialOperator::first(0), DifferentialOperator::first(1),
          DifferentialOperator::first(2), DifferentialOperator::laplacian(3)};
}

// Floating-point operations of one stencil: Householder QR of the N x D matrix W Phi (2 N D^2 - 2 D^3/3),
// R^{-1} (D^3/3), R^{-T} b for K operators (2 D^2 K), applying Q to K columns (4 N D K - 2 D^2 K), and the
// weights, basis and scaling (about N (D + 15 + K)).
double stencil_flops(double n, double d, double k) {
  return 2 * n * d * d - 2 * d * d * d / 3 + d * d * d / 3 + 2 * d * d * k + 4 * n * d * k - 2 * d * d * k +
         n * (d + 15 + k);
}

// h = 2.2 spacings (about 45 neighbours inside), enlarged near the boundary to at least 30.
struct Neighbourhoods {
  std::vector<Eigen::Vector3d> p;
  std::vector<double> h;
  cloud::NeighbourLists lists;
};
Neighbourhoods neighbourhoods(long n) {
  Neighbourhoods nb{lattice(n), {}, {}};
  const cloud::NeighbourSearch search(nb.p);
  nb.h = cloud::adapt_smoothing_length(search, nb.p, 2.2, 30);
  nb.lists = search.radius_all(nb.h);
  return nb;
}

void BM_StencilConstruction(benchmark::State& state) {
  const Neighbourhoods nb = neighbourhoods(state.range(0));
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2), five_operators());
  wmls::Stencil s;
  double flops = 0;
  for (std::size_t i = 0; i < nb.p.size(); ++i) flops += stencil_flops(static_cast<double>(nb.lists.of(i).size()), 10, 5);
  for (auto _ : state) {
    for (std::size_t i = 0; i < nb.p.size(); ++i) {
      builder.build(nb.p, nb.p[i], static_cast<wmls::PointIndex>(i), nb.lists.of(i), nb.h[i], s);
      benchmark::DoNotOptimize(s.coefficients.data());
    }
  }
  const double points = static_cast<double>(nb.p.size());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * nb.p.size()));
  state.counters["points"] = points;
  state.counters["neighbours"] = static_cast<double>(nb.lists.indices.size()) / points;
  state.counters["us_per_stencil"] =
      benchmark::Counter(1e-6 * points, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["FLOPS"] = benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_StencilConstruction)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

// One stencil with exactly N neighbours (random in the unit ball), as in docs/performance-notes.md.
void BM_StencilConstructionFixedNeighbours(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3d> p{Eigen::Vector3d::Zero()};
  while (p.size() < n) {
    const Eigen::Vector3d x(u(rng), u(rng), u(rng));
    if (x.norm() < 0.95) p.push_back(x);
  }
  std::vector<wmls::PointIndex> all(n);
  for (std::size_t j = 0; j < n; ++j) all[j] = static_cast<wmls::PointIndex>(j);
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2), five_operators());
  wmls::Stencil s;
  for (auto _ : state) {
    builder.build(p, p[0], 0, all, 1.0, s);
    benchmark::DoNotOptimize(s.coefficients.data());
  }
  state.counters["FLOPS"] =
      benchmark::Counter(stencil_flops(static_cast<double>(n), 10, 5), benchmark::Counter::kIsIterationInvariantRate);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_StencilConstructionFixedNeighbours)->Arg(30)->Arg(40)->Arg(60)->Unit(benchmark::kMicrosecond);

// The assembled Laplacian (one row per point) times a field: what an implicit solver does per iteration.
void BM_OperatorApplication(benchmark::State& state) {
  const Neighbourhoods nb = neighbourhoods(state.range(0));
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2), {DifferentialOperator::laplacian(3)});
  const auto n = static_cast<wmls::PointIndex>(nb.p.size());
  wmls::SparseOperator lap(n, n);  // filled row by row, without keeping the stencils
  lap.reserve(static_cast<Eigen::Index>(nb.lists.indices.size()));
  wmls::Stencil s;
  std::vector<std::pair<wmls::PointIndex, double>> row;
  for (wmls::PointIndex i = 0; i < n; ++i) {
    builder.build(nb.p, nb.p[static_cast<std::size_t>(i)], i, nb.lists.of(static_cast<std::size_t>(i)),
                  nb.h[static_cast<std::size_t>(i)], s);
    row.clear();
    for (int j = 0; j < s.size(); ++j) row.emplace_back(s.neighbours[static_cast<std::size_t>(j)], s.coefficients(0, j));
    std::sort(row.begin(), row.end());
    lap.startVec(i);
    for (const auto& [col, v] : row) lap.insertBack(i, col) = v;
  }
  lap.finalize();
  Eigen::VectorXd f(n), g(n);
  for (wmls::PointIndex i = 0; i < n; ++i) f[i] = std::sin(0.1 * nb.p[static_cast<std::size_t>(i)].sum());
  for (auto _ : state) {
    g.noalias() = lap * f;
    benchmark::DoNotOptimize(g.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["nnz_per_row"] = static_cast<double>(lap.nonZeros()) / n;
  state.counters["FLOPS"] =
      benchmark::Counter(2.0 * static_cast<double>(lap.nonZeros()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_OperatorApplication)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

}  // namespace
