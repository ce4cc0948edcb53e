// Constitutive hot paths: one barodesy rate evaluation, with and without dH/dD, and whole element tests;
// one point's evaluation (rate and tangent) of a UMAT, in mfsoil's process and in the worker process,
// against the built-in law (docs/benchmarks.md, "UMAT"); hypoplasticity's.
#include <benchmark/benchmark.h>

#include "element/lab_tests.hpp"
#include "material/barodesy.hpp"
#include "material/hypoplasticity.hpp"
#include "material/linear_elastic.hpp"
#include "material/umat.hpp"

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

// One point as a scheme evaluates it: H and dH/dD at (T, D, e) over a step of 1e-4 strain. Arg: 0 the
// built-in law, 1 its UMAT in mfsoil's process, 2 the UMAT in the worker process.
std::unique_ptr<Material> law(const std::string& umat, int where) {
  if (umat == "barodesy_f" && where == 0) return std::make_unique<Barodesy>(BarodesyParameters::hostun());
  if (umat == "linear_elastic_f" && where == 0) return std::make_unique<LinearElastic>(LinearElasticParameters{});
  UmatSettings s;
  s.library = std::string(MFSOIL_UMAT_DIR) + "/lib" + umat + ".so";
  s.isolation = where == 1 ? "none" : "process";
  if (umat == "barodesy_f") {
    for (const auto& [k, v] : BarodesyParameters::hostun().as_map()) s.props.push_back(v);
    s.statev = {0.7};
    s.void_ratio_statev = 1;
  } else {
    s.props = {1e5, 0.25};
  }
  return std::make_unique<Umat>(s);
}

void point_evaluation(benchmark::State& state, const std::string& umat) {
  const std::unique_ptr<Material> m = law(umat, static_cast<int>(state.range(0)));
  const Tensor T = stress(), D = stretching_tensor();
  std::vector<double> q(m->state_size());
  m->initial_state(T, 0.7, q);
  const PointState s{q, 1e-4 / norm(D), 0};
  Tensor H;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m->stress_rate_tangent(T, D, 0.7, s, &H));
    benchmark::DoNotOptimize(H);
  }
}
void BM_PointBarodesy(benchmark::State& state) { point_evaluation(state, "barodesy_f"); }
void BM_PointLinearElastic(benchmark::State& state) { point_evaluation(state, "linear_elastic_f"); }
BENCHMARK(BM_PointBarodesy)->Arg(0)->Arg(1)->Arg(2);
BENCHMARK(BM_PointLinearElastic)->Arg(0)->Arg(1)->Arg(2);

void BM_HypoplasticityRateAndTangent(benchmark::State& state) {
  const Hypoplasticity m(HypoplasticityParameters::hostun());
  const Tensor T = stress(), D = stretching_tensor();
  const std::vector<double> q{-0.5e-4, 0.2e-4, 0.2e-4, 0.1e-4, 0, 0};
  Tensor H;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.stress_rate_tangent(T, D, 0.7, {q}, &H));
    benchmark::DoNotOptimize(H);
  }
}
BENCHMARK(BM_HypoplasticityRateAndTangent);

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
