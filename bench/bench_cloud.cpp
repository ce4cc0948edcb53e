// Point clouds: generation (cuboid, cylinder), quality statistics, Morton reordering and VTU writing at
// about 1e4 and 1e5 points. Figures in docs/benchmarks.md, "Point clouds".
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "cloud/cloud_quality.hpp"
#include "cloud/generators.hpp"
#include "io/vtk_writer.hpp"

namespace {

using namespace mfsoil;

// Spacings that give about n points in a 0.1 m cube and in a 0.1 m x 0.1 m cylinder.
cloud::CuboidSpec cube(double n) {
  cloud::CuboidSpec s;
  s.spacing = 0.1 / (std::cbrt(n) - 1);
  s.jitter = 0.2;
  return s;
}

cloud::CylinderSpec cylinder(double n) {
  cloud::CylinderSpec s;
  s.spacing = std::cbrt(std::numbers::pi * 0.05 * 0.05 * 0.1 / n);
  s.jitter = 0.2;
  return s;
}

void BM_MakeCuboid(benchmark::State& state) {
  const cloud::CuboidSpec spec = cube(static_cast<double>(state.range(0)));
  std::size_t n = 0;
  for (auto _ : state) {
    cloud::PointCloud c = cloud::make_cuboid(spec);
    n = c.size();
    benchmark::DoNotOptimize(c.position.data());
  }
  state.counters["points"] = static_cast<double>(n);
  state.SetItemsProcessed(state.iterations() * static_cast<long>(n));
}

void BM_MakeCylinder(benchmark::State& state) {
  const cloud::CylinderSpec spec = cylinder(static_cast<double>(state.range(0)));
  std::size_t n = 0;
  for (auto _ : state) {
    cloud::PointCloud c = cloud::make_cylinder(spec);
    n = c.size();
    benchmark::DoNotOptimize(c.position.data());
  }
  state.counters["points"] = static_cast<double>(n);
  state.SetItemsProcessed(state.iterations() * static_cast<long>(n));
}

void BM_CloudQuality(benchmark::State& state) {
  const cloud::PointCloud c = cloud::make_cylinder(cylinder(static_cast<double>(state.range(0))));
  for (auto _ : state) benchmark::DoNotOptimize(cloud::cloud_quality(c).min_distance);
  state.counters["points"] = static_cast<double>(c.size());
  state.SetItemsProcessed(state.iterations() * static_cast<long>(c.size()));
}

void BM_SortForLocality(benchmark::State& state) {
  const cloud::CylinderSpec spec = cylinder(static_cast<double>(state.range(0)));
  const cloud::PointCloud original = cloud::make_cylinder(spec);
  for (auto _ : state) {
    state.PauseTiming();
    cloud::PointCloud c = original;
    state.ResumeTiming();
    cloud::sort_for_locality(c, spec.spacing);
    benchmark::DoNotOptimize(c.position.data());
  }
  state.counters["points"] = static_cast<double>(original.size());
  state.SetItemsProcessed(state.iterations() * static_cast<long>(original.size()));
}

template <io::VtuEncoding encoding>
void BM_WriteVtu(benchmark::State& state) {
  cloud::PointCloud c = cloud::make_cylinder(cylinder(static_cast<double>(state.range(0))));
  for (std::size_t i = 0; i < c.size(); ++i) {
    c.stress[i] = -100.0 * Tensor::Identity();
    c.void_ratio[i] = 0.67;
    c.density[i] = 1.6;
  }
  const auto path = std::filesystem::temp_directory_path() / "mfsoil_bench_cloud.vtu";
  for (auto _ : state) io::write_vtu(path, c, encoding, 0.0);
  state.counters["points"] = static_cast<double>(c.size());
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  state.SetItemsProcessed(state.iterations() * static_cast<long>(c.size()));
  std::filesystem::remove(path);
}

BENCHMARK(BM_MakeCuboid)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MakeCylinder)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CloudQuality)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SortForLocality)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteVtu<io::VtuEncoding::binary>)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteVtu<io::VtuEncoding::ascii>)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);

}  // namespace
