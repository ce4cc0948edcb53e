// Constitutive hot paths: one barodesy rate evaluation, with and without dH/dD, and whole element tests.
#include <benchmark/benchmark.h>

#include "element/lab_tests.hpp"
#include "material/barodesy.hpp"

namespace {

using namespace mfsoil;

const Barodesy& hostun() {
  static const Barodesy b(BarodesyParameters::hostun());
  return b;
}

// A general (non-principal) state, as at a point of an inhomogeneous sample.
Tensor stress() {
  Tensor T;
  T << -180, 12, -5, 12, -95, 8, -5, 8, -110;
  return T;
}
Tensor stretching_tensor() {
  Tensor D;
  D << -1.0, 0.1, 0.05, 0.1, 0.4, -0.02, 0.05, -0.02, 0.45;
  return D;
}

void BM_BarodesyRate(benchmark::State& state) {
  const Tensor T = stress(), D = stretching_tensor();
  for (auto _ : state) benchmark::DoNotOptimize(hostun().stress_rate(T, D, 0.7));
}
BENCHMARK(BM_BarodesyRate);

void BM_BarodesyRateAndTangent(benchmark::State& state) {
  const Tensor T = stress(), D = stretching_tensor();
  Tensor H;
  for (auto _ : state) {
    benchmark::DoNotOptimize(hostun().stress_rate_tangent(T, D, 0.7, &H));
    benchmark::DoNotOptimize(H);
  }
}
BENCHMARK(BM_BarodesyRateAndTangent);

void BM_ElementTriaxial(benchmark::State& state) {
  const element::LabTest t = element::triaxial_test(state.range(0) / 100.0, 100, 0.3);
  element::ElementResult r;
  for (auto _ : state) {
    r = element::run_element_test(hostun(), t.initial, t.phases);
    benchmark::DoNotOptimize(r.states.data());
  }
  state.counters["steps"] = r.accepted_steps;
  state.counters["rate_evals"] = r.rate_evaluations;
  state.counters["newton_its"] = r.newton_iterations;
}
BENCHMARK(BM_ElementTriaxial)->Arg(67)->Arg(90)->Unit(benchmark::kMillisecond);

void BM_ElementOedometer(benchmark::State& state) {
  const element::LabTest t = element::oedometer_test(0.8, 10, 1.0, element::parse_program("400/100/800/200/1600"));
  element::ElementResult r;
  for (auto _ : state) {
    r = element::run_element_test(hostun(), t.initial, t.phases);
    benchmark::DoNotOptimize(r.states.data());
  }
  state.counters["steps"] = r.accepted_steps;
  state.counters["rate_evals"] = r.rate_evaluations;
}
BENCHMARK(BM_ElementOedometer)->Unit(benchmark::kMillisecond);

}  // namespace
