// The triaxial test between rough end plates (no slip), on the coarsest cloud of the study in
// docs/sparc.md: the sample must bulge, the stress along the plates must stay an extension of the
// interior's (no oscillation between plate points, which have no equation of their own), and the end
// restraint must stiffen the response by a plausible amount, not by the several times that the plate
// points' own one-sided stretching gave.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "../lab_reference.hpp"
#include "../sanitizer_scale.hpp"
#include "element/lab_tests.hpp"
#include "io/config.hpp"
#include "scenario/scenario.hpp"
#include "scenario/observers.hpp"
#include "scenario/simulation.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;
using namespace mfsoil::scenario;

// The plain build takes 2.5e-4 per step (120 steps), the sanitizers 5e-4 (60 steps); the figures below
// are the plain build's, with the default (staggered) balance.
const std::string kConfig = fmt::format(R"(
test = "triaxial"
[geometry]
height = 0.1
diameter = 0.1
spacing = 0.025
[material]
name = "hostun"
[initial]
e0 = 0.67
[loading]
sigma_c = 100.0
eps1_max = 0.03
plate_velocity = 1e-4
plates = "rough"
[time]
strain_increment = {}
[output]
field_interval = 0
checkpoint_interval = 0
progress = false
)",
                                        test::plain_or_sanitize(2.5e-4, 5e-4));

// The run of kConfig, once for the tests below.
struct RoughRun {
  std::unique_ptr<Simulation> sim;
  RunResult result;
};
const RoughRun& rough_run() {
  static const RoughRun run = [] {
    const io::Config cfg = io::Config::parse(kConfig, "rough.toml");
    Scenario s = read_scenario(cfg);
    cfg.check_all_keys_used();
    auto material = s.make_material();
    auto scheme = std::make_unique<sparc::Sparc>(*material);
    RoughRun r;
    r.sim = std::make_unique<Simulation>(RunInput{"rough.toml", kConfig, {}}, s, std::move(material), std::move(scheme),
                                         test::scratch("sparc-rough"));
    RunOptions options;
    options.quiet = true;
    r.result = r.sim->run(options);
    return r;
  }();
  return run;
}

TEST(SparcRoughPlates, TheSampleBulgesAndThePlateStressIsTheInteriorsExtension) {
  const Simulation& sim = *rough_run().sim;
  const RunResult& r = rough_run().result;
  ASSERT_EQ(r.status, RunStatus::complete) << r.message;
  const cloud::PointCloud& c = sim.cloud();
  namespace sf = cloud::surface;

  // Barrelling: the membrane's radius at mid-height over the rim's (measured 1.0048 at eps1 = 0.03; most
  // of the barrel forms past the peak, near eps1 = 0.05: docs/sparc.md).
  const double height = sim.measurement().height;
  double r_mid = 0, r_end = 0, mid_distance = 1e9;
  int n_mid = 0, n_end = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.surfaces[i] & sf::membrane) mid_distance = std::min(mid_distance, std::abs(c.position[i][0] - height / 2));
  double plate_min = 1e30, plate_max = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double radius = std::hypot(c.position[i][1], c.position[i][2]);
    if (c.surfaces[i] & sf::membrane) {
      if (c.surfaces[i] & (sf::top | sf::bottom)) {
        r_end += radius;
        ++n_end;
      } else if (std::abs(c.position[i][0] - height / 2) <= mid_distance + 1e-9) {
        r_mid += radius;
        ++n_mid;
      }
    }
    if (c.surfaces[i] & sf::top) {
      plate_min = std::min(plate_min, -c.stress[i](0, 0));
      plate_max = std::max(plate_max, -c.stress[i](0, 0));
    }
  }
  ASSERT_GT(n_mid, 0);
  ASSERT_GT(n_end, 0);
  const double bulge = (r_mid / n_mid) / (r_end / n_end);

  // The lubricated sample at the same strain: the drained element test.
  const test::Reference smooth(element::triaxial_test(0.67, 100.0, 0.031));
  double q_smooth = 0;
  for (std::size_t k = 0; k + 1 < smooth.eps1.size(); ++k)
    if (smooth.eps1[k] <= 0.03 && smooth.eps1[k + 1] > 0.03) q_smooth = smooth.q[k];
  const double stiffening = sim.measurement().q / q_smooth;
  std::printf("rough plates, 100 points, eps1 = 0.03: r_mid / r_end %.4f, -T11 on the top plate %.1f to %.1f kPa, "
              "q %.1f kPa = %.3f x the lubricated sample's\n",
              bulge, plate_min, plate_max, sim.measurement().q, stiffening);
  EXPECT_GT(bulge, 1.002);
  // Measured 611 to 685 kPa (the mean of each plate point's edges into the sample; 641 to 843 with the
  // extension of the points' stresses); the plate points' own stretching gave -27 kPa next to 6.7 MPa
  // at the rim.
  EXPECT_LT(plate_max / plate_min, 1.5);
  EXPECT_GT(plate_min, 0.0);
  // Measured 1.363; the finite elements of bench/fe_reference give 1.315 (q 508 kPa, docs/refinement.md),
  // the collocated balance 1.115, the extension of the staggered balance's point stresses 1.595. The
  // restraint stiffens, but a rough-ended sample of slenderness 1 is not several times stronger than a
  // lubricated one (the plate points' own stretching gave 9x).
  EXPECT_GT(stiffening, 1.0);
  EXPECT_LT(stiffening, 1.5);
  std::filesystem::remove_all(sim.out_dir());
}

// The volume strain between rough plates, where the sample does not stay a cylinder. eps_v (mass
// balance) has the sign of the mean void ratio's change wherever that change is clear (above 1e-3):
// dense sand dilates past eps1 = 0.015 here, which the membrane-slice estimate used before reported as
// contraction (+0.014 at eps1 = 0.03, against -0.0073 by mass balance and -0.0086 from the unweighted
// mean void ratio, which gives the boundary points' smaller cells full weight: measured 1.3e-3 apart at
// most). The boundary surface's eps_v_geometry does not follow the void ratios here (+0.0039 at eps1 =
// 0.03): the membrane points move in and out layer by layer, a motion whose volume the gradient
// stencils, and so the void ratios, do not see (docs/scenarios.md); the run says so in its warnings
// whenever the two differ by more than 1e-3, and only then.
TEST(SparcRoughPlates, TheVolumeStrainIsTheVoidRatiosAndAMismatchWithTheSurfaceIsReported) {
  const Simulation& sim = *rough_run().sim;
  ASSERT_EQ(rough_run().result.status, RunStatus::complete) << rough_run().result.message;
  const io::Table t = sim.curves();
  const auto& eps1 = t.column("eps1");
  const auto& eps_v = t.column("eps_v");
  const auto& geometry = t.column("eps_v_geometry");
  const auto& e = t.column("e");
  const double e0 = 0.67;
  double largest_mismatch = 0, largest_difference = 0;
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const double from_e = -(e[k] - e0) / (1 + e0);
    if (std::abs(from_e) > 1e-3) {
      EXPECT_EQ(eps_v[k] > 0, from_e > 0) << "eps1 = " << eps1[k];
    }
    largest_difference = std::max(largest_difference, std::abs(eps_v[k] - from_e));
    largest_mismatch = std::max(largest_mismatch, std::abs(eps_v[k] - geometry[k]));
  }
  const std::size_t last = t.rows() - 1;
  std::printf("rough plates, 100 points, eps1 = %.3f: eps_v %.5f (mass balance), %.5f (boundary surface), %.5f (mean "
              "void ratio); largest |eps_v - mean void ratio's| %.2e, |eps_v - eps_v_geometry| %.2e\n",
              eps1[last], eps_v[last], geometry[last], -(e[last] - e0) / (1 + e0), largest_difference, largest_mismatch);
  EXPECT_LT(eps_v[last], 0.0);
  EXPECT_LT(largest_difference, 2e-3);
  EXPECT_EQ(warnings(sim).empty(), largest_mismatch <= kVolumeStrainMismatch);
}

// q from the virial (the plate force from the field) at the end of the 100-point run of kConfig to
// eps1_max at strain_increment per step, with loading.rough_plate_stress = "extension" if extension_rate.
double q_virial_at(double eps1_max, double strain_increment, bool extension_rate) {
  std::string config = kConfig;
  const auto set = [&](const std::string& key, double value) {
    const auto at = config.find(key + " = ");
    const auto end = config.find('\n', at);
    config.replace(at, end - at, fmt::format("{} = {}", key, value));
  };
  set("eps1_max", eps1_max);
  set("strain_increment", strain_increment);
  if (extension_rate) config.replace(config.find("plates = \"rough\""), 16, "plates = \"rough\"\nrough_plate_stress = \"extension\"");
  const io::Config cfg = io::Config::parse(config, "rough.toml");
  Scenario s = read_scenario(cfg);
  auto material = s.make_material();
  auto scheme = std::make_unique<sparc::Sparc>(*material);
  Simulation sim(RunInput{"rough.toml", config, {}}, s, std::move(material), std::move(scheme),
                 test::scratch(fmt::format("sparc-rough-step-{}-{}", strain_increment, extension_rate)));
  RunOptions options;
  options.quiet = true;
  const RunResult r = sim.run(options);
  EXPECT_EQ(r.status, RunStatus::complete) << r.message;
  std::filesystem::remove_all(sim.out_dir());
  return sim.measurement().sigma1_virial - sim.measurement().sigma3;
}

// The step's error between rough plates with loading.rough_plate_stress = "extension": halving the
// strain increment changes q by little. A rough plate point has no equation of its own; the stress its
// neighbours' momentum balance sees in the step is its own update, the interior's extension replaces it
// after the step (scenario::RoughPlateStress corrects the first towards the second by the rate of their
// difference in the step before). Without that correction ("own") the balance next to the plate lags
// by a step's difference of the two rates, an error of the first order in the step with a constant that
// grew with refinement (docs/refinement.md): here q_virial at eps1 = 0.02 changed by 2.2 % from 4e-4 to
// 2e-4 per step (371.55 to 363.64 kPa), with it by 0.46 % (357.15 to 355.52 kPa). Under the sanitizers to eps1 = 0.012: 1.8 % without, 0.61 %
// with. 1 % (1.2 %): twice the corrected error, half the uncorrected.
TEST(SparcRoughPlates, WithTheExtensionsRateHalvingTheStepChangesQByLittle) {
  const double eps1 = test::plain_or_sanitize(0.02, 0.012);
  const double coarse = q_virial_at(eps1, 4e-4, true), fine = q_virial_at(eps1, 2e-4, true);
  std::printf("rough plates, 100 points, q_virial at eps1 = %.3f: %.2f kPa at 4e-4 per step, %.2f at 2e-4\n", eps1,
              coarse, fine);
  EXPECT_LT(std::abs(coarse / fine - 1), test::plain_or_sanitize(0.01, 0.012));
}

}  // namespace
