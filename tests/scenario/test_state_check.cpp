// The check of the cloud's state after every step and move (scenario/state_check.hpp): the first point
// whose values are not finite, or whose state the material does not admit, is found and named.
#include <gtest/gtest.h>

#include <cmath>

#include "io/config.hpp"
#include "material/linear_elastic.hpp"
#include "scenario/scenario.hpp"
#include "scenario/scheme.hpp"
#include "scenario/state_check.hpp"

namespace mfsoil::scenario {
namespace {

cloud::PointCloud small_cloud() {
  const io::Config cfg = io::Config::parse(R"(test = "oedometer"
[geometry]
spacing = 0.025
[initial]
e0 = 0.8
sigma0 = 50
[loading]
program = [100]
)",
                                           "test.toml");
  return make_initial_cloud(read_scenario(cfg));
}

TEST(StateCheck, FindsTheFirstPointOutsideTheLawsStates) {
  const auto hostun = make_material("hostun");
  cloud::PointCloud c = small_cloud();
  EXPECT_FALSE(first_defect(c, *hostun));
  EXPECT_NO_THROW(check_state(c, *hostun, "after the test step"));

  c.stress[17](1, 1) = 5.0;  // tension in e2 at point 17 (and later at 40)
  c.stress[40](1, 1) = 5.0;
  auto d = first_defect(c, *hostun);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->point, 17);
  EXPECT_TRUE(d->finite);
  EXPECT_NE(d->what.find("principal stresses (50, 50, -5) kPa and e = 0.8: barodesy: tension"), std::string::npos) << d->what;
  try {
    check_state(c, *hostun, "after the test step");
    ADD_FAILURE() << "no StepFailure";
  } catch (const StepFailure& f) {
    EXPECT_EQ(f.point(), 17);
    EXPECT_EQ(std::string(f.what()).rfind("impossible state after the test step: principal stresses", 0), 0u) << f.what();
  }
  // Linear elasticity admits the tension, not a void ratio at zero.
  const LinearElastic elastic({1e4, 0.25});
  EXPECT_FALSE(first_defect(c, elastic));
  c.void_ratio[60] = 0.0;
  d = first_defect(c, elastic);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->point, 60);
  EXPECT_NE(d->what.find("void ratio e = 0 is not positive"), std::string::npos) << d->what;
}

TEST(StateCheck, NamesTheFirstValueThatIsNotFinite) {
  const auto hostun = make_material("hostun");
  cloud::PointCloud c = small_cloud();
  c.add_tensor_field("stretching")[3](0, 2) = NAN;
  c.velocity[9][1] = INFINITY;
  auto d = first_defect(c, *hostun);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->point, 9);  // the built-in fields are checked before the named ones
  EXPECT_FALSE(d->finite);
  try {
    check_state(c, *hostun, "after the move");
    ADD_FAILURE() << "no StepFailure";
  } catch (const StepFailure& f) {
    EXPECT_STREQ(f.what(), "velocity is not finite after the move");
  }
  c.velocity[9][1] = 0;
  d = first_defect(c, *hostun);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->point, 3);
  EXPECT_EQ(d->what, "stretching is not finite");
}

}  // namespace
}  // namespace mfsoil::scenario
