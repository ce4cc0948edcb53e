// WMLS stencil construction (3D, degree 2, 30-60 neighbours) and operator application (stencil by
// stencil, and as a sparse matrix-vector product), at 1e4, 1e5 and 1e6 points, in points per second
// (items_per_second). Reference kernels (dense Eigen products) give the flop rate this machine achieves,
// against which the construction's flop count is compared. docs/benchmarks.md, "WMLS stencils and
// neighbour search", records the figures and the command.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "cloud/neighbour_search.hpp"
#include "wmls/sparse_operator.hpp"
#include "wmls/stencil.hpp"

using namespace mfsoil;
using wmls::DifferentialOperator;

namespace {

// A jittered cubic lattice of about n points with unit spacing, in lattice (memory-local) order: the
// "regular-ish" cloud of a freshly generated sample.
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

// What FPM and SPARC need of one stencil: value, gradient, Laplacian (K = 5 rows).
std::vector<DifferentialOperator> five_operators() {
  return {DifferentialOperator::value(), DifferentialOperator::first(0), DifferentialOperator::first(1),
          DifferentialOperator::first(2), DifferentialOperator::laplacian(3)};
}

// Floating-point operations of one stencil of N neighbours, D basis functions, K operators:
//   Householder QR of the N x D matrix W Phi      2 N D^2 - 2 D^3 / 3
//   R^{-1} (for the condition estimate and S)     D^3 / 3
//   R^{-T} b for K operators                      2 D^2 K
//   Q [R^{-T} b; 0]: D reflectors on K columns    4 N D K - 2 D^2 K
//   weights, basis values, W Phi and W y          N (D + 15 + K)   (exp counted as ~10)
double stencil_flops(double n, double d, double k) {
  return 2 * n * d * d - 2 * d * d * d / 3 + d * d * d / 3 + 2 * d * d * k + 4 * n * d * k - 2 * d * d * k +
         n * (d + 15 + k);
}

// h = max(2.2 spacings, 1.25 x the distance to the 20th nearest point): about 45 neighbours inside,
// and at least 20 with a weight not too close to 0 at the boundary (30-60 in all).
struct Neighbourhoods {
  std::vector<Eigen::Vector3d> p;
  std::vector<double> h;
  cloud::NeighbourLists lists;
};
// Built once per size and kept: Google Benchmark calls a case once per repetition, and at 1e6 points
// the search would otherwise dominate the run time of the suite (it is measured in bench_neighbours).
const Neighbourhoods& neighbourhoods(long n) {
  static std::map<long, std::unique_ptr<Neighbourhoods>> cache;
  auto& slot = cache[n];
  if (!slot) {
    slot = std::make_unique<Neighbourhoods>();
    slot->p = lattice(n);
    const cloud::NeighbourSearch search(slot->p);
    slot->h = cloud::adapt_smoothing_length(search, slot->p, 2.2, 20);
    slot->lists = search.radius_all(slot->h);
  }
  return *slot;
}

void neighbour_counters(benchmark::State& state, const Neighbourhoods& nb) {
  const double points = static_cast<double>(nb.p.size());
  std::size_t lo = nb.lists.indices.size(), hi = 0;
  for (std::size_t i = 0; i < nb.p.size(); ++i) {
    lo = std::min(lo, nb.lists.of(i).size());
    hi = std::max(hi, nb.lists.of(i).size());
  }
  state.counters["points"] = points;
  state.counters["nb_mean"] = static_cast<double>(nb.lists.indices.size()) / points;
  state.counters["nb_min"] = static_cast<double>(lo);
  state.counters["nb_max"] = static_cast<double>(hi);
}

void BM_StencilConstruction(benchmark::State& state) {
  const Neighbourhoods& nb = neighbourhoods(state.range(0));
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
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * nb.p.size()));
  neighbour_counters(state, nb);
  state.counters["FLOPS"] = benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_StencilConstruction)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

// One stencil with exactly N neighbours (random in the unit ball): the cost per stencil without the
// memory traffic of a whole cloud, comparable with docs/performance-notes.md.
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
BENCHMARK(BM_StencilConstructionFixedNeighbours)->Arg(30)->Arg(45)->Arg(60)->Unit(benchmark::kMicrosecond);

// The stencils of one operator (the Laplacian) for the whole cloud, kept for the application cases.
struct LaplacianStencils {
  std::vector<wmls::Stencil> stencils;
  wmls::SparseOperator matrix;
  Eigen::VectorXd field;
};
const LaplacianStencils& laplacian_stencils(long n) {
  static std::map<long, std::unique_ptr<LaplacianStencils>> cache;
  auto& slot = cache[n];
  if (!slot) {
    const Neighbourhoods& nb = neighbourhoods(n);
    slot = std::make_unique<LaplacianStencils>();
    wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2), {DifferentialOperator::laplacian(3)});
    slot->stencils.resize(nb.p.size());
    for (std::size_t i = 0; i < nb.p.size(); ++i) {
      builder.build(nb.p, nb.p[i], static_cast<wmls::PointIndex>(i), nb.lists.of(i), nb.h[i], slot->stencils[i]);
    }
    const auto points = static_cast<wmls::PointIndex>(nb.p.size());
    slot->matrix = wmls::assemble(slot->stencils, 0, points);
    slot->field.resize(points);
    for (wmls::PointIndex i = 0; i < points; ++i) slot->field[i] = std::sin(0.1 * nb.p[static_cast<std::size_t>(i)].sum());
  }
  return *slot;
}

// Operator application stencil by stencil (Stencil::apply through wmls::apply): gathers f at the
// neighbour indices, as an explicit scheme does every step.
void BM_StencilApply(benchmark::State& state) {
  const LaplacianStencils& l = laplacian_stencils(state.range(0));
  Eigen::VectorXd g;
  for (auto _ : state) {
    g = wmls::apply(l.stencils, 0, l.field);
    benchmark::DoNotOptimize(g.data());
  }
  const double nnz = static_cast<double>(l.matrix.nonZeros());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * l.field.size());
  state.counters["nnz_per_row"] = nnz / static_cast<double>(l.field.size());
  state.counters["FLOPS"] = benchmark::Counter(2.0 * nnz, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_StencilApply)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

// The assembled Laplacian (one row per point, Eigen row-major CSR) times a field: what an implicit solver
// does per iteration.
void BM_SparseMatVec(benchmark::State& state) {
  const LaplacianStencils& l = laplacian_stencils(state.range(0));
  Eigen::VectorXd g(l.field.size());
  for (auto _ : state) {
    g.noalias() = l.matrix * l.field;
    benchmark::DoNotOptimize(g.data());
  }
  const double nnz = static_cast<double>(l.matrix.nonZeros());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * l.field.size());
  state.counters["nnz_per_row"] = nnz / static_cast<double>(l.field.size());
  state.counters["FLOPS"] = benchmark::Counter(2.0 * nnz, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SparseMatVec)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

// Reference flop rates of this machine, measured rather than taken from a data sheet.
// (a) A dense product of the size of one stencil's work, A^T A with A of 45 x 10 (9000 flops): the rate
// Eigen reaches on matrices this small, where loop overhead and not the FMA units set the pace.
void BM_ReferenceSmallProduct(benchmark::State& state) {
  const Eigen::Index n = state.range(0), d = 10;
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, d);
  Eigen::MatrixXd c(d, d);
  for (auto _ : state) {
    c.noalias() = a.transpose() * a;
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.counters["FLOPS"] =
      benchmark::Counter(2.0 * static_cast<double>(n * d * d), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReferenceSmallProduct)->Arg(45);

// (b) A large dense product (blocked, cache-resident panels): about the achievable peak of one core.
void BM_ReferenceLargeProduct(benchmark::State& state) {
  const Eigen::Index n = state.range(0);
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, n), b = Eigen::MatrixXd::Random(n, n);
  Eigen::MatrixXd c(n, n);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.counters["FLOPS"] =
      benchmark::Counter(2.0 * static_cast<double>(n * n * n), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReferenceLargeProduct)->Arg(512)->Unit(benchmark::kMillisecond);

// (c) Eigen's own Householder QR of one 45 x 10 matrix (about 8300 flops), the kernel that dominates a
// stencil, for comparison with the hand-written one in wmls/stencil.cpp.
void BM_ReferenceEigenQR(benchmark::State& state) {
  const Eigen::Index n = state.range(0), d = 10;
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, d);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(n, d);
  for (auto _ : state) {
    qr.compute(a);
    benchmark::DoNotOptimize(qr.matrixQR().data());
  }
  const double nn = static_cast<double>(n), dd = static_cast<double>(d);
  state.counters["FLOPS"] =
      benchmark::Counter(2 * nn * dd * dd - 2 * dd * dd * dd / 3, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReferenceEigenQR)->Arg(45);

}  // namespace
