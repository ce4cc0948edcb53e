// The framework's check case (issue 4, first "Done when"): with every point's velocity prescribed by the
// homogeneous oedometric kinematics, every point's stress and void ratio follow the element test of the
// same program to round-off plus the time-discretisation error, and that error is of first order.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "element/element_test.hpp"
#include "element/lab_tests.hpp"
#include "homogeneous/homogeneous_scheme.hpp"
#include "io/config.hpp"
#include "scenario/scenario.hpp"
#include "scenario/simulation.hpp"

namespace mfsoil::scenario {
namespace {

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("mfsoil-scenario-" + name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

// The oedometer program of examples/oedometer.toml (e0 = 0.8, sigma0 = 10 kPa, 400/100/800 kPa) on a
// coarse jittered cube of 6 x 6 x 6 points: jitter makes the stencils irregular, so that their
// exactness for the linear field is really exercised.
std::string config(double strain_increment) {
  return fmt::format(R"(test = "oedometer"
method = "homogeneous"
[geometry]
spacing = 0.02
jitter = 0.2
[initial]
e0 = 0.8
sigma0 = 10
[loading]
program = [400, 100, 800]
[time]
strain_increment = {}
[wmls]
neighbours = 30
[output]
field_interval = 0
checkpoint_interval = 0
progress = false
)",
                     strain_increment);
}

struct PointStates {
  std::vector<double> eps1;                      // per step
  std::vector<std::vector<Tensor>> stress;       // per step, per point
  std::vector<std::vector<double>> void_ratio;   // per step, per point
  std::vector<int> phase_end_steps;              // the step that ended each phase
  std::vector<double> phase_end_sigma1;
};

PointStates run_homogeneous(double strain_increment, const std::string& name) {
  const io::Config cfg = io::Config::parse(config(strain_increment), "test.toml");
  Scenario s = read_scenario(cfg);
  cfg.check_all_keys_used();
  auto material = s.make_material();
  auto scheme = std::make_unique<homogeneous::HomogeneousScheme>(*material);
  Simulation sim(RunInput{"test.toml", config(strain_increment), {}}, s, std::move(material), std::move(scheme),
                 scratch(name));
  PointStates out;
  int phase = 0;
  RunOptions options;
  options.quiet = true;
  options.on_step = [&](const Simulation& x) {
    out.eps1.push_back(x.measurement().eps1);
    out.stress.push_back(x.cloud().stress);
    out.void_ratio.push_back(x.cloud().void_ratio);
    if (x.state().phase != phase) {
      phase = x.state().phase;
      out.phase_end_steps.push_back(static_cast<int>(x.state().step));
      out.phase_end_sigma1.push_back(x.measurement().sigma1);
    }
  };
  const RunResult r = sim.run(options);
  EXPECT_EQ(r.status, RunStatus::complete) << r.message;
  std::filesystem::remove_all(sim.out_dir());
  return out;
}

struct Errors {
  double stress = 0;      // max over steps and points of |T_i - T_element| / |T_element|
  double void_ratio = 0;  // max of |e_i - e_element|
  double spread = 0;      // max over steps of the spread of T between points, relative to |T|
};

// The element test along exactly the same strain path: one strain-target phase per step of the run,
// ending on the run's eps1 of that step, so that both are compared at the same axial strain.
Errors compare_with_element_test(const PointStates& run) {
  std::vector<element::ProgramTarget> program;
  for (std::size_t k = 1; k < run.eps1.size(); ++k) program.emplace_back(element::StrainTarget{run.eps1[k]});
  const element::LabTest t = element::oedometer_test(0.8, 10.0, 1.0, program);
  element::IntegrationSettings settings;
  settings.tolerance = 1e-11;  // the reference's own error far below the run's
  const auto material = make_material("hostun");
  const element::ElementResult ref = element::run_element_test(*material, t.initial, t.phases, settings);
  EXPECT_TRUE(ref.ok()) << ref.failure;
  // The state at the end of each phase k is the reference of step k + 1.
  std::vector<const element::ElementState*> at_step{&ref.states.front()};
  for (std::size_t i = 1; i < ref.states.size(); ++i)
    if (i + 1 == ref.states.size() || ref.states[i + 1].phase != ref.states[i].phase) at_step.push_back(&ref.states[i]);
  EXPECT_EQ(at_step.size(), run.eps1.size());
  Errors err;
  for (std::size_t k = 0; k < std::min(at_step.size(), run.eps1.size()); ++k) {
    const Tensor T_ref = at_step[k]->stress;
    Tensor mean = Tensor::Zero();
    for (const Tensor& T : run.stress[k]) mean += T;
    mean /= double(run.stress[k].size());
    for (std::size_t i = 0; i < run.stress[k].size(); ++i) {
      err.stress = std::max(err.stress, (run.stress[k][i] - T_ref).norm() / T_ref.norm());
      err.void_ratio = std::max(err.void_ratio, std::abs(run.void_ratio[k][i] - at_step[k]->void_ratio));
      err.spread = std::max(err.spread, (run.stress[k][i] - mean).norm() / mean.norm());
    }
  }
  return err;
}

TEST(HomogeneousOedometer, EveryPointFollowsTheElementTestWithFirstOrderError) {
  const PointStates coarse = run_homogeneous(2e-4, "coarse");
  const PointStates fine = run_homogeneous(1e-4, "fine");
  const Errors e1 = compare_with_element_test(coarse), e2 = compare_with_element_test(fine);
  RecordProperty("stress_error_coarse", std::to_string(e1.stress));
  RecordProperty("stress_error_fine", std::to_string(e2.stress));
  std::printf("strain increment 2e-4: stress %.3e, e %.3e, spread %.1e\n", e1.stress, e1.void_ratio, e1.spread);
  std::printf("strain increment 1e-4: stress %.3e, e %.3e, spread %.1e\n", e2.stress, e2.void_ratio, e2.spread);
  std::printf("ratio of the stress errors: %.3f\n", e1.stress / e2.stress);
  // Round-off: the stencils reproduce the linear velocity field exactly, so all points carry the same
  // state up to the rounding of the stencil sums (observed ~1e-13).
  EXPECT_LT(e1.spread, 1e-10);
  EXPECT_LT(e2.spread, 1e-10);
  // Time discretisation: explicit Euler, first order in the stress. Bound: the observed 2.57e-2 (max
  // over all steps and points, at the start of loading from 10 kPa, where the stress changes fastest
  // relative to itself) with a margin; the ratio when the step halves must be that of first order.
  EXPECT_LT(e1.stress, 4e-2);
  EXPECT_NEAR(e1.stress / e2.stress, 2.0, 0.3);
  // The void ratio carries no time-discretisation error here: with D11 = v_p / h^n the update
  // 1 + e^{n+1} = (1 + e^n)(1 + dt v_p / h^n) = (1 + e^n) h^{n+1} / h^n is the exact (1 + e) ~ h, so
  // only rounding remains (observed 2e-13).
  EXPECT_LT(e1.void_ratio, 1e-11);
  EXPECT_LT(e2.void_ratio, 1e-11);
  // Every phase ended on its stress target.
  const std::vector<double> targets{400, 100, 800};
  ASSERT_EQ(fine.phase_end_sigma1.size(), targets.size());
  for (std::size_t k = 0; k < targets.size(); ++k) EXPECT_NEAR(fine.phase_end_sigma1[k], targets[k], 1e-6 * targets[k]);
}

}  // namespace
}  // namespace mfsoil::scenario
