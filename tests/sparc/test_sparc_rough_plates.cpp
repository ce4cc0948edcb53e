// The triaxial test between rough end plates (no slip), on the coarsest cloud of the study in
// docs/sparc.md: the sample must bulge, the stress along the plates must stay an extension of the
// interior's (no oscillation between plate points, which have no equation of their own), and the end
// restraint must stiffen the response by a plausible amount, not by the several times that the plate
// points' own one-sided stretching gave.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "../lab_reference.hpp"
#include "element/lab_tests.hpp"
#include "io/config.hpp"
#include "scenario/scenario.hpp"
#include "scenario/simulation.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;
using namespace mfsoil::scenario;

const char* const kConfig = R"(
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
strain_increment = 2.5e-4
[output]
field_interval = 0
checkpoint_interval = 0
progress = false
)";

TEST(SparcRoughPlates, TheSampleBulgesAndThePlateStressIsTheInteriorsExtension) {
  const io::Config cfg = io::Config::parse(kConfig, "rough.toml");
  Scenario s = read_scenario(cfg);
  cfg.check_all_keys_used();
  auto material = s.make_material();
  auto scheme = std::make_unique<sparc::Sparc>(*material);
  Simulation sim(RunInput{"rough.toml", kConfig, {}}, s, std::move(material), std::move(scheme),
                 test::scratch("sparc-rough"));
  RunOptions options;
  options.quiet = true;
  const RunResult r = sim.run(options);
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
  // Measured 506 to 567 kPa; the plate points' own stretching gave -27 kPa next to 6.7 MPa at the rim.
  EXPECT_LT(plate_max / plate_min, 1.5);
  EXPECT_GT(plate_min, 0.0);
  // Measured 1.18. The restraint stiffens, but a rough-ended sample of slenderness 1 is not several
  // times stronger than a lubricated one (the plate points' own stretching gave 9x).
  EXPECT_GT(stiffening, 1.0);
  EXPECT_LT(stiffening, 1.5);
  std::filesystem::remove_all(sim.out_dir());
}

}  // namespace
