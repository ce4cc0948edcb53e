// The Jacobian SPARC's Newton uses is the exact derivative of its residual: checked column by column
// against central finite differences on a jittered cylinder in a general state (shear stresses, a
// velocity field with spin, every kind of boundary point).
#include <gtest/gtest.h>

// GCC 12 reports a null dereference inside Eigen's sparse product after inlining (a false positive, as
// in src/solve/linear_solver.cpp).
#pragma GCC diagnostic ignored "-Wnull-dereference"

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "../general_state.hpp"
#include "material/material.hpp"
#include "scenario/point_conditions.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;

struct Case {
  scenario::Plates plates;
  bool jaumann;
  bool staggered = false;  // the interior rows from the stress points (scenario::StaggeredBalance)
};

class SparcJacobian : public ::testing::TestWithParam<Case> {};

TEST_P(SparcJacobian, AgreesWithCentralFiniteDifferences) {
  const auto s = test_support::general_state(0.025, GetParam().plates);
  const cloud::PointCloud& c = s.cloud;
  const scenario::Discretisation& ops = s.ops;
  const scenario::BoundaryConditions& bc = s.bc;
  const auto m = make_material("hostun");
  sparc::SparcSettings settings;
  settings.jaumann = GetParam().jaumann;
  settings.staggered = GetParam().staggered;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double dt = 0.5;

  Eigen::VectorXd v(3 * static_cast<Eigen::Index>(c.size()));
  for (std::size_t i = 0; i < c.size(); ++i)
    v.segment<3>(3 * static_cast<Eigen::Index>(i)) = c.velocity[i] + Vector3(2e-4 * u(rng), 2e-4 * u(rng), 2e-4 * u(rng));
  const auto sys = sparc::step_system(*m, settings, c, ops, bc, dt, v);
  const Eigen::MatrixXd jac(sys.jacobian);
  // Central differences err by O(eps^2 |H'''|) + rounding O(1e-16 |r| / eps): with eps = 1e-9 m/s
  // (1e-5 of the velocities) both stay below 1e-6 of the column's largest entry.
  const double eps = 1e-9;
  double worst = 0;
  for (Eigen::Index col = 0; col < v.size(); col += 7) {
    Eigen::VectorXd vp = v, vm = v;
    vp[col] += eps;
    vm[col] -= eps;
    const Eigen::VectorXd fd = (sparc::step_system(*m, settings, c, ops, bc, dt, vp).residual -
                                sparc::step_system(*m, settings, c, ops, bc, dt, vm).residual) / (2 * eps);
    const double scale = std::max(jac.col(col).cwiseAbs().maxCoeff(), 1e-300);
    worst = std::max(worst, (fd - jac.col(col)).cwiseAbs().maxCoeff() / scale);
  }
  std::printf("worst relative column difference %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);
}

// The matrix-free action that the iterative Newton uses is the assembled Jacobian: the same sums in
// another order, so they agree to rounding (1e-12 of |J x|, about 1e4 times the unit roundoff).
TEST_P(SparcJacobian, ActionEqualsTheAssembledJacobian) {
  const auto s = test_support::general_state(0.025, GetParam().plates);
  const auto m = make_material("hostun");
  sparc::SparcSettings settings;
  settings.jaumann = GetParam().jaumann;
  settings.staggered = GetParam().staggered;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd v(3 * static_cast<Eigen::Index>(s.cloud.size()));
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    v.segment<3>(3 * static_cast<Eigen::Index>(i)) = s.cloud.velocity[i] + Vector3(2e-4 * u(rng), 2e-4 * u(rng), 2e-4 * u(rng));
  const auto sys = sparc::step_system(*m, settings, s.cloud, s.ops, s.bc, 0.5, v);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd x(v.size());
    for (Eigen::Index k = 0; k < x.size(); ++k) x[k] = u(rng);
    Eigen::VectorXd y;
    sys.action(x, y);
    const Eigen::VectorXd jx = sys.jacobian * x;
    const double difference = (y - jx).norm() / jx.norm();
    std::printf("relative difference of the action %.2e\n", difference);
    EXPECT_LT(difference, 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(Conditions, SparcJacobian,
                         ::testing::Values(Case{scenario::Plates::smooth, true}, Case{scenario::Plates::rough, true},
                                           Case{scenario::Plates::smooth, false}, Case{scenario::Plates::smooth, true, true},
                                           Case{scenario::Plates::rough, true, true}),
                         [](const auto& param_info) {
                           return std::string(param_info.param.plates == scenario::Plates::smooth ? "Smooth" : "Rough") +
                                  (param_info.param.jaumann ? "Jaumann" : "NoJaumann") +
                                  (param_info.param.staggered ? "Staggered" : "");
                         });

// scenario::rigid_body_modes are the near-null space that the AMG preconditioner deflates: between
// smooth plates, at the isotropic state under sigma_c (where the Jaumann terms and the membrane's n'
// term vanish for a rotation), the Jacobian maps the lateral translations and the rotation about the
// axis to their inertia h rho / dt alone (WMLS reproduces linear fields exactly, so their stretching is
// zero to rounding), and the other three, which the plates hold, to far more.
TEST(SparcJacobianModes, RigidBodyModesAreResistedOnlyByInertiaBetweenSmoothPlates) {
  auto s = test_support::general_state(0.025, scenario::Plates::smooth);
  test_support::moving_with_the_plate(s);
  const auto m = make_material("hostun");
  const double dt = 0.1;
  const auto n = static_cast<Eigen::Index>(s.cloud.size());
  Eigen::VectorXd v(3 * n);
  std::vector<scenario::PointConditions> conditions;
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    v.segment<3>(3 * static_cast<Eigen::Index>(i)) = s.cloud.velocity[i];
    conditions.push_back(scenario::point_conditions(s.cloud, i, s.bc));
  }
  const auto sys = sparc::step_system(*m, sparc::SparcSettings{}, s.cloud, s.ops, s.bc, dt, v);
  const Eigen::MatrixXd modes = scenario::rigid_body_modes(s.cloud, conditions);
  ASSERT_EQ(modes.rows(), 3 * n);
  ASSERT_EQ(modes.cols(), 6);
  // The stiffness scale: |J| on a field that deforms (a random one).
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd random(3 * n);
  for (Eigen::Index k = 0; k < random.size(); ++k) random[k] = u(rng);
  const double stiffness = (sys.jacobian * random).norm() / random.norm();
  for (int k = 0; k < 6; ++k) {
    const Eigen::VectorXd dv = sys.rotation * modes.col(k);
    Eigen::VectorXd inertia = Eigen::VectorXd::Zero(3 * n);
    for (std::size_t i = 0; i < s.cloud.size(); ++i) {
      const scenario::PointConditions& pc = conditions[i];
      if (pc.balance != scenario::PointConditions::Balance::momentum) continue;
      for (int r = pc.kinematic; r < 3; ++r) {
        const auto row = static_cast<Eigen::Index>(3 * i) + r;
        inertia[row] = s.cloud.smoothing_length[i] * s.cloud.density[i] / dt *
                       pc.direction[static_cast<std::size_t>(r)].dot(dv.segment<3>(static_cast<Eigen::Index>(3 * i)));
      }
    }
    const Eigen::VectorXd jz = sys.jacobian * dv;
    const double beyond_inertia = (jz - inertia).norm() / (stiffness * dv.norm());
    std::printf("mode %d: |J z - inertia| / (stiffness |z|) = %.2e, |inertia| / (stiffness |z|) = %.2e\n", k,
                beyond_inertia, inertia.norm() / (stiffness * dv.norm()));
    if (k == 1 || k == 2 || k == 3) {
      EXPECT_LT(beyond_inertia, 1e-10) << "mode " << k;  // only inertia resists it
    } else {
      EXPECT_GT(beyond_inertia, 1e-3) << "mode " << k;  // the plates hold it
    }
  }
}

}  // namespace
