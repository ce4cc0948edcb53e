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

#include "../general_state.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;

struct Case {
  scenario::Plates plates;
  bool jaumann;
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
                                           Case{scenario::Plates::smooth, false}),
                         [](const auto& param_info) {
                           return std::string(param_info.param.plates == scenario::Plates::smooth ? "Smooth" : "Rough") +
                                  (param_info.param.jaumann ? "Jaumann" : "NoJaumann");
                         });

}  // namespace
