// scenario::Centring: the rigid motions the apparatus leaves free, and the constraint that holds them
// (docs/scenarios.md, "Centring"); and that a step, and a run, on an irregular cloud between smooth
// plates keep the sample on its plates with either method.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "../general_state.hpp"
#include "../sample_profile.hpp"
#include "fpm/fpm.hpp"
#include "material/barodesy.hpp"
#include "scenario/centring.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil {
namespace {

std::vector<scenario::PointConditions> conditions_of(const cloud::PointCloud& c, const scenario::BoundaryConditions& bc) {
  std::vector<scenario::PointConditions> out;
  for (std::size_t i = 0; i < c.size(); ++i) out.push_back(scenario::point_conditions(c, i, bc));
  return out;
}

// Between smooth plates the lateral translations and the spin about the axis (x is the axis) are free;
// rough plates hold every rigid motion.
TEST(Centring, SmoothPlatesLeaveThreeRigidMotionsFreeAndRoughPlatesNone) {
  auto smooth = test_support::general_state(0.02, scenario::Plates::smooth);
  const auto conditions = conditions_of(smooth.cloud, smooth.bc);
  const scenario::Centring centring(smooth.cloud, conditions);
  ASSERT_EQ(centring.size(), 3);
  // Only plate points carry the constraint, and each mode has no component along a prescribed direction.
  for (const std::size_t i : centring.points()) {
    EXPECT_GT(conditions[i].kinematic, 0) << "point " << i;
    for (int k = 0; k < centring.size(); ++k)
      for (int m = 0; m < conditions[i].kinematic; ++m)
        EXPECT_NEAR(centring.mode(k, i).dot(conditions[i].direction[static_cast<std::size_t>(m)]), 0.0, 1e-12);
  }
  // Orthonormal over the plate points.
  Eigen::Matrix3d gram = Eigen::Matrix3d::Zero();
  for (const std::size_t i : centring.points())
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) gram(a, b) += centring.mode(a, i).dot(centring.mode(b, i));
  EXPECT_LT((gram - Eigen::Matrix3d::Identity()).norm(), 1e-12) << gram;
  // The free motions are the rigid ones: a lateral translation and the spin about the axis are spanned.
  const auto n = static_cast<Eigen::Index>(smooth.cloud.size());
  for (const Vector3& motion : {Vector3(0, 1, 0), Vector3(0, 0, 1)}) {
    Eigen::VectorXd v(3 * n);
    for (Eigen::Index i = 0; i < n; ++i) v.segment<3>(3 * i) = motion;
    EXPECT_GT(centring.constraint(v, 3).norm(), 0.1);
    centring.remove_modes(v, 3);
    EXPECT_LT(centring.constraint(v, 3).norm(), 1e-12);
    for (const std::size_t i : centring.points()) EXPECT_LT(v.segment<3>(3 * static_cast<Eigen::Index>(i)).norm(), 1e-12);
  }

  auto rough = test_support::general_state(0.02, scenario::Plates::rough);
  EXPECT_EQ(scenario::Centring(rough.cloud, conditions_of(rough.cloud, rough.bc)).size(), 0);
}

// The drift this removes: on a cloud jittered by 0.2 spacings, dense sand moving with the top plate, a
// step of either method leaves the mean lateral velocity and the mean spin of the plate points at zero
// (to the Newton tolerance), where without the centring they took the sample off its plates.
template <class Scheme, class Settings>
void expect_the_plates_keep_the_sample(const char* name) {
  auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
  test_support::moving_with_the_plate(s);
  const Barodesy law(BarodesyParameters::hostun());
  Scheme scheme(law, Settings{});
  scenario::StepReport report;
  const cloud::PointCloud after = test_support::stepped(s, scheme, 0.5, report);
  const scenario::Centring centring(s.cloud, conditions_of(s.cloud, s.bc));
  ASSERT_EQ(centring.size(), 3);
  const auto n = static_cast<Eigen::Index>(after.size());
  Eigen::VectorXd v(3 * n);
  double largest = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    v.segment<3>(3 * i) = after.velocity[static_cast<std::size_t>(i)];
    largest = std::max(largest, v.segment<3>(3 * i).norm());
  }
  // 1e-9 of the largest velocity: the Newton tolerance's order, 1e5 below the drift that was measured.
  EXPECT_LT(centring.constraint(v, 3).norm(), 1e-9 * largest) << name;
}

TEST(Centring, ASparcStepKeepsTheSampleOnItsPlates) {
  expect_the_plates_keep_the_sample<sparc::Sparc, sparc::SparcSettings>("SPARC");
}
TEST(Centring, AnFpmStepKeepsTheSampleOnItsPlates) {
  expect_the_plates_keep_the_sample<fpm::Fpm, fpm::FpmSettings>("FPM");
}

// Over a run: the shipped example's sample (273 points, dense sand, smooth plates) on a cloud jittered
// by 0.2 spacings (seed 1), to eps1 = 0.045 in 45 steps (10 under the sanitizers). The jittered cloud's
// centroids start off the axis (the plate points' by 1.3e-3 H, the centre of mass by 7.9e-5 H: the
// jitter's own asymmetry); what must not happen is that they move, so the bars are on how far they
// move from where they started, at every step, over H = 0.1 m.
//   The plate points' centroid is what the centring holds: it moves at most 1.2e-16 H (rounding), with
// either method; without the centring 4e-6 H after 10 steps, by eps1 = 0.045 1.8e-5 H (SPARC) and
// 1.9e-4 H (FPM).
//   The centre of mass moves 4.7e-5 H by eps1 = 0.045, with either method. That is deformation, not
// drift: the points do not move alike (the layers next to the plates slide on them by 3e-4 H in
// opposite directions, their mean held), the figure is the same at a fifth and a tenth of this step
// (4.676e-5 and 4.678e-5 H at increments 2e-4 and 1e-4, FPM), and it falls to 1.8e-5 H on 576 points:
// the irregular cloud's discretisation error, an asymmetric shear of the sample between its plates,
// shrinking with refinement (FPM, increment 2e-4). Its bar, 1e-4 H, is twice the measured figure; a
// drift of the whole sample would move the plate points' centroid as well, which the first bar catches
// (without the centring FPM's centre of mass moves 1.5e-4 H here).
void expect_the_sample_stays_centred_over_a_run(const std::string& method) {
#ifdef MFSOIL_SANITIZE
  const std::string eps1_max = "0.01";
#else
  const std::string eps1_max = "0.045";
#endif
  const double h0 = 0.1;
  cloud::PointCloud initial;
  double plates = 0, mass = 0;
  const scenario::RunResult r = test_support::run_example_in_process(
      method, "triaxial.toml",
      {{"geometry.jitter", "0.2"}, {"loading.eps1_max", eps1_max}, {"time.strain_increment", "1e-3"}},
      [&](const scenario::Simulation& s) {
        if (s.state().step == 0) initial = s.cloud();
        const auto moved = [&](const std::vector<double>& w) {
          return test_support::lateral_shift(initial, s.cloud(), w) / h0;
        };
        plates = std::max(plates, moved(test_support::plate_points(initial)));
        mass = std::max(mass, moved(test_support::solid_mass(initial)));
      });
  ASSERT_EQ(r.status, scenario::RunStatus::complete) << r.message;
  std::printf("%s, 273 points jittered by 0.2, to eps1 = %s: the plate points' centroid moved at most %.2e H, the "
              "centre of mass %.2e H\n",
              method.c_str(), eps1_max.c_str(), plates, mass);
  EXPECT_LT(plates, 1e-6);
  EXPECT_LT(mass, 1e-4);
}

TEST(Centring, OverASparcRunThePlatePointsStayCentred) { expect_the_sample_stays_centred_over_a_run("sparc"); }
TEST(Centring, OverAnFpmRunThePlatePointsStayCentred) { expect_the_sample_stays_centred_over_a_run("fpm"); }

}  // namespace
}  // namespace mfsoil
