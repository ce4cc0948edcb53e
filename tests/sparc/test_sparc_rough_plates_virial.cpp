// The axial force between rough end plates on a linear-elastic sample (the law adds no softening of its
// own): the plate's force (its points' stress summed over its triangles) must be the force the field's
// volume integral gives (sigma1_virial, docs/scenarios.md, "Measurements"), which it is only if the
// plate stress the interior's momentum balance sees within the step is the one the plate keeps; and the
// answer must not depend on the step (docs/refinement.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "../lab_reference.hpp"
#include "io/config.hpp"
#include "scenario/observers.hpp"
#include "scenario/scenario.hpp"
#include "scenario/simulation.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;
using namespace mfsoil::scenario;

// To eps1 = 0.002 in steps of `increment`, the rough-plate triaxial test of examples/triaxial.toml,
// linear-elastic, on the cloud of `spacing`.
std::string config(const std::string& spacing, const std::string& increment) {
  return R"(
test = "triaxial"
[geometry]
spacing = )" + spacing + R"(
[material]
name = "linear-elastic"
[initial]
e0 = 0.67
[loading]
sigma_c = 100.0
eps1_max = 0.002
plate_velocity = 1e-4
plates = "rough"
[time]
strain_increment = )" + increment + R"(
[output]
field_interval = 0
checkpoint_interval = 0
progress = false
)";
}

struct Final {
  std::size_t points = 0;
  double q_virial = 0, q_plate = 0, q_mean = 0;
};

Final run(const std::string& spacing, const std::string& increment) {
  const std::string text = config(spacing, increment);
  const io::Config cfg = io::Config::parse(text, "virial.toml");
  Scenario s = read_scenario(cfg);
  cfg.check_all_keys_used();
  auto material = s.make_material();
  auto scheme = std::make_unique<sparc::Sparc>(*material);
  Simulation sim(RunInput{"virial.toml", text, {}}, s, std::move(material), std::move(scheme),
                 test::scratch("sparc-virial-" + spacing + "-" + increment));
  RunOptions options;
  options.quiet = true;
  const RunResult r = sim.run(options);
  EXPECT_EQ(r.status, RunStatus::complete) << r.message;
  const Measurement& m = sim.measurement();
  return {sim.cloud().size(), m.sigma1_virial - m.sigma3, m.q, m.sigma1_mean - m.sigma3};
}

// On 312 points (10 and 20 steps) q from the plate 212.97 and from the virial 212.64 kPa (0.16 %
// apart: the two quadratures, of the traction over the plate's triangles and of the field over the
// points' volumes); the virial's q 212.638 and 212.648 kPa with steps of 2e-4 and 1e-4 (0.005 %). With the
// plate points' own one-sided update inside the step, replaced only after it, they were 211.89 and
// 205.58 kPa (3.0 % apart) and 205.58 and 206.39 (0.39 %). Asked: within 0.5 % and 0.05 %.
TEST(SparcRoughPlates, ThePlateForceIsTheVirialsAndDoesNotDependOnTheStep) {
  const Final full = run("0.015", "2e-4"), half = run("0.015", "1e-4");
  ASSERT_EQ(full.points, 312u);
  for (const Final& f : {full, half})
    std::printf("[ measured ] q virial %.3f, plate %.3f, mean %.3f kPa\n", f.q_virial, f.q_plate, f.q_mean);
  EXPECT_NEAR(full.q_plate, full.q_virial, 0.005 * full.q_virial);
  EXPECT_NEAR(half.q_virial, full.q_virial, 0.0005 * full.q_virial);
}

}  // namespace
