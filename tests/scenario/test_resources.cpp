// The resources a run needs, estimated before anything is built (scenario/resources.hpp): the point
// count of the generators, the steps of the program, and the refusals with their numbers.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

#include "checkpoint_sample.hpp"
#include "fpm/fpm.hpp"
#include "homogeneous/homogeneous_scheme.hpp"
#include "io/config.hpp"
#include "scenario/resources.hpp"
#include "scenario/scenario.hpp"
#include "scenario/scheme_registry.hpp"
#include "scenario/simulation.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil::scenario {
namespace {

Scenario scenario(const std::string& text) {
  const io::Config cfg = io::Config::parse(text, "test.toml");
  return read_scenario(cfg);
}

std::string oedometer(const std::string& geometry, const std::string& program, const std::string& time) {
  return fmt::format(R"(test = "oedometer"
method = "homogeneous"
[geometry]
{}
[initial]
e0 = 0.8
sigma0 = 10
[loading]
program = {}
[time]
{}
)",
                     geometry, program, time);
}

std::string triaxial(const std::string& geometry, const std::string& method = "sparc") {
  return fmt::format(R"(test = "triaxial"
method = "{}"
[geometry]
{}
[initial]
e0 = 0.67
[loading]
sigma_c = 100
eps1_max = 0.1
)",
                     method, geometry);
}

// The estimate for the scenario's own scheme (SPARC, FPM or the homogeneous one), SPARC and FPM with
// the [solver] preset `preset`.
ResourceEstimate estimate_resources(const Scenario& s, const std::string& preset = "auto") {
  const auto material = s.make_material();
  if (s.method == "homogeneous") return scenario::estimate_resources(s, homogeneous::HomogeneousScheme(*material));
  if (s.method == "fpm") {
    fpm::FpmSettings settings;
    settings.solver.preset = preset;
    return scenario::estimate_resources(s, fpm::Fpm(*material, settings));
  }
  sparc::SparcSettings settings;
  settings.solver.preset = preset;
  return scenario::estimate_resources(s, sparc::Sparc(*material, settings));
}

std::string refusal(const Scenario& s, const MachineResources& have, bool allow_large = false) {
  try {
    check_resources(s, estimate_resources(s), have, allow_large);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

const MachineResources kLarge{1e15, 1e15};

// The estimate counts the points exactly as the generators place them, on lattices and rings of every
// kind: cubes, flat and tall cuboids, odd spacings, cylinders from one ring to many.
TEST(Resources, PointCountIsTheGenerators) {
  for (const std::string g : {"spacing = 0.01", "spacing = 0.013\nwidth_y = 0.05\nheight = 0.03", "spacing = 0.0071",
                              "spacing = 0.02\nheight = 0.3\nwidth_z = 0.07"}) {
    const Scenario s = scenario(oedometer(g, "[100]", "strain_increment = 1e-3"));
    EXPECT_EQ(estimate_resources(s).points, double(make_initial_cloud(s).size())) << g;
  }
  for (const std::string g : {"spacing = 0.01", "spacing = 0.0095", "spacing = 0.015\ndiameter = 0.07", "spacing = 0.004"}) {
    const Scenario s = scenario(triaxial(g));
    EXPECT_EQ(estimate_resources(s).points, double(make_initial_cloud(s).size())) << g;
  }
}

TEST(Resources, StepsFollowTheProgram) {
  // Strain targets: exact, 20 steps of 1e-3 up and 19 down.
  Scenario s = scenario(oedometer("spacing = 0.025", "[\"eps1=0.02\", \"eps1=0.001\"]", "strain_increment = 1e-3"));
  EXPECT_EQ(estimate_resources(s).steps, 39);
  // With dt: the plate moves 1e-3 m/s x 0.01 s = 1e-5 m, 1e-4 of the 0.1 m height, a step.
  s = scenario(oedometer("spacing = 0.025", "[\"eps1=0.02\"]", "dt = 0.01"));
  EXPECT_EQ(estimate_resources(s).steps, 200);
  // Stress targets: the strains at which the element test reaches them, against the steps the
  // homogeneous run of the same program takes.
  const std::string text = oedometer("spacing = 0.025", "[60, 30, 100]", "strain_increment = 1e-4");
  s = scenario(text);
  const double estimate = estimate_resources(s).steps;
  auto material = s.make_material();
  auto scheme = std::make_unique<homogeneous::HomogeneousScheme>(*material);
  Simulation sim(RunInput{"test.toml", text, {}}, s, std::move(material), std::move(scheme), test::scratch_dir("res-steps"));
  RunOptions quiet;
  quiet.quiet = true;
  const RunResult r = sim.run(quiet);
  ASSERT_EQ(r.status, RunStatus::complete) << r.message;
  std::printf("estimated %.0f steps, the run took %ld\n", estimate, r.steps);
  EXPECT_NEAR(estimate, double(r.steps), 0.02 * double(r.steps));  // each phase's last step is a part step
}

// A scheme that states no output bytes in a registration (none has it registered).
class Unmeasured final : public Scheme {
 public:
  std::string_view name() const override { return "unmeasured"; }
  StepReport step(cloud::PointCloud&, const Discretisation&, const BoundaryConditions&, double) override {
    throw StepFailure(-1, "not run");
  }
  double step_memory(double) const override { return 0; }
};

// The output written follows the figures each scheme's registration states; a scheme without counts as
// the largest registered (FPM's), so that a run is never refused too late for want of disk.
TEST(Resources, OutputFollowsTheSchemesOwnFigures) {
  const Scenario s = scenario(oedometer("spacing = 0.025", "[60, 30]", "strain_increment = 1e-4"));
  const auto material = s.make_material();
  const ResourceEstimate h = scenario::estimate_resources(s, homogeneous::HomogeneousScheme(*material));
  const ResourceEstimate u = scenario::estimate_resources(s, Unmeasured{});
  ASSERT_NE(find_scheme("homogeneous"), nullptr);
  ASSERT_NE(find_scheme("fpm"), nullptr);
  const OutputBytes hb = *find_scheme("homogeneous")->output_bytes, fb = *find_scheme("fpm")->output_bytes;
  EXPECT_GT(fb.checkpoint, hb.checkpoint);
  // Only the per-point terms differ: a VTU every 25 steps and the first and last, three checkpoints.
  const double vtus = std::floor(h.steps / 25) + 2;
  const double expected = h.points * (vtus * (fb.vtu_binary - hb.vtu_binary) + 3 * (fb.checkpoint - hb.checkpoint));
  EXPECT_NEAR(u.output_bytes - h.output_bytes, expected, 1e-9 * u.output_bytes);
}

TEST(Resources, ATimeStepThatCannotAdvanceTheTestIsRefused) {
  // 1e-300 s moves the plate by 1e-303 m: 0.1 m - 1e-303 m is 0.1 m in floating point.
  std::string why = refusal(scenario(oedometer("spacing = 0.025", "[60, 30]", "dt = 1e-300")), kLarge, true);
  EXPECT_NE(why.find("time.dt = 1e-300 moves the plate by 1e-303 m a step (to sigma1 = 60 kPa), which does not change "
                     "its position (0.1 m) in floating point"),
            std::string::npos)
      << why;
  // 1e-9 s moves it (by 1e-12 m) but would need 6.7e8 steps to the targets.
  why = refusal(scenario(oedometer("spacing = 0.025", "[60, 30]", "dt = 1e-9")), kLarge, true);
  EXPECT_NE(why.find("time.dt = 1e-09 needs about 6.7"), std::string::npos) << why;
  EXPECT_NE(why.find("more than time.max_steps = 1000000"), std::string::npos) << why;
  EXPECT_EQ(refusal(scenario(oedometer("spacing = 0.025", "[60, 30]", "dt = 1e-9\nmax_steps = 1e9")), kLarge), "accepted");
}

TEST(Resources, ACloudTooLargeForTheMachineIsRefusedWithTheNumbersUnlessAllowed) {
  // 7.6 million points for SPARC: "auto" takes GAMG there, and even so it does not fit in 16 GiB.
  const Scenario s = scenario(triaxial("spacing = 0.00047"));
  const ResourceEstimate need = estimate_resources(s);
  EXPECT_GT(need.points, 7e6);
  EXPECT_EQ(need.linear_solver, "gmres + gamg");
  const std::string why = refusal(s, {16.0 * (1ull << 30), 1e15});
  EXPECT_NE(why.find("the run needs about "), std::string::npos) << why;
  EXPECT_NE(why.find(fmt::format("of memory ({:.4g} points, sparc with gmres + gamg) and this machine has 16 GiB "
                                 "available; --allow-large runs it anyway",
                                 need.points)),
            std::string::npos)
      << why;
  EXPECT_EQ(refusal(s, {16.0 * (1ull << 30), 1e15}, true), "accepted");
  // The output: every 25 steps a VTU of a few hundred bytes a point, on 200 steps.
  EXPECT_NE(refusal(s, {1e15, 1e9}).find("the run writes about "), std::string::npos);
  // A small cloud passes on a small machine.
  EXPECT_EQ(refusal(scenario(triaxial("spacing = 0.025")), {1e9, 1e9}), "accepted");
}

// The memory follows the solve the cloud gets: "auto" is a direct solve on small clouds and GAMG on
// large ones, whose memory grows as the cloud does; a direct solve's fill-in grows faster. A 30 000-point
// run with "auto" fits in this machine's 24 GiB; asked to solve it directly, it does not.
TEST(Resources, TheMemoryFollowsTheSolveTheCloudGets) {
  const Scenario small = scenario(triaxial("spacing = 0.025")), large = scenario(triaxial("spacing = 0.003"));
  const ResourceEstimate at_small = estimate_resources(small), at_large = estimate_resources(large);
  EXPECT_EQ(at_small.linear_solver, "preonly + lu (superlu)");
  EXPECT_EQ(at_large.linear_solver, "gmres + gamg");
  ASSERT_GT(at_large.points, 3e4);
  const MachineResources machine{24.0 * (1ull << 30), 1e15};
  EXPECT_EQ(refusal(large, machine), "accepted");
  const ResourceEstimate direct = estimate_resources(large, "direct");
  EXPECT_EQ(direct.linear_solver, "preonly + lu (superlu)");
  EXPECT_GT(direct.memory_bytes, machine.memory_bytes);
  EXPECT_GT(direct.memory_bytes, 5 * at_large.memory_bytes);
}

// The iterative solves' estimates against the peaks measured (two steps of examples/triaxial.toml,
// /usr/bin/time's maximum resident size, the larger of smooth and rough plates; docs/scenarios.md,
// "Resources"). At 9 984 points FPM's GAMG peaks at 1 039 MB: the estimate is within 10 % above it (it
// was 1.51 GB, 45 % above, before the preconditioner was kept from the first step to the second), so a
// machine with 1.25 GiB available runs it, and refuses the direct solve (7.4 GB). Beyond, it holds no
// less than measured: 3 660 MB at 32 742 points, 14.3 GB in the first step of 104 244. SPARC's GAMG
// (linear in the points, 33 kB a point at 1 045 points, less beyond): no less than its 293 MB at 9 984
// points, 856 MB at 32 742 and 2 719 MB at 104 244, and within 35 % above them.
TEST(Resources, AnIterativeSolveIsEstimatedNoLessThanMeasuredAndNotFarAbove) {
  const Scenario fpm = scenario(triaxial("spacing = 0.0044", "fpm"));
  const ResourceEstimate at_1e4 = estimate_resources(fpm);
  ASSERT_EQ(at_1e4.points, 9984);
  EXPECT_EQ(at_1e4.linear_solver, "gmres + gamg");
  EXPECT_GE(at_1e4.memory_bytes, 1039e6);
  EXPECT_LE(at_1e4.memory_bytes, 1.1 * 1039e6);
  const MachineResources machine{1.25 * (1ull << 30), 1e15};
  EXPECT_EQ(refusal(fpm, machine), "accepted");
  try {
    check_resources(fpm, estimate_resources(fpm, "direct"), machine, false);
    ADD_FAILURE() << "FPM's direct solve at 9 984 points accepted in 1.25 GiB";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fpm with preonly + lu"), std::string::npos) << e.what();
  }
  EXPECT_GE(estimate_resources(scenario(triaxial("spacing = 0.003", "fpm"))).memory_bytes, 3660e6);
  EXPECT_GE(estimate_resources(scenario(triaxial("spacing = 0.002", "fpm"))).memory_bytes, 14.3e9);
  const std::pair<const char*, double> sparc_peaks[] = {{"spacing = 0.0044", 293e6}, {"spacing = 0.003", 856e6},
                                                       {"spacing = 0.002", 2719e6}};
  for (const auto& [spacing, peak] : sparc_peaks) {
    const double estimate = estimate_resources(scenario(triaxial(spacing))).memory_bytes;
    EXPECT_GE(estimate, peak) << spacing;
    EXPECT_LE(estimate, 1.35 * peak) << spacing;
  }
}

TEST(Resources, ACloudBeyondTheOrderingOfPointsIsRefusedEvenWhenAllowed) {
  const std::string why = refusal(scenario(oedometer("spacing = 0.025\nheight = 1e300", "[60]", "strain_increment = 1e-3")),
                                  kLarge, true);
  EXPECT_NE(why.find("geometry.height over geometry.spacing = 0.025 m gives 4e+301 points along the sample"),
            std::string::npos)
      << why;
}

}  // namespace
}  // namespace mfsoil::scenario
