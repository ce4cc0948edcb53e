// Properties of barodesy (Sect. 3) that follow from its equations, checked on the implementation.
#include <gtest/gtest.h>

#include <cmath>

#include "material/barodesy.hpp"
#include "material/linear_elastic.hpp"
#include "tensors.hpp"

namespace mfsoil {
namespace {

using test::diag;
using test::random_symmetric;

const Barodesy& hostun() {
  static const Barodesy b(BarodesyParameters::hostun());
  return b;
}

// A compressive stress with shear, as at a point of an inhomogeneous sample.
Tensor some_stress(unsigned seed) { return -150.0 * Tensor::Identity() + 30.0 * random_symmetric(seed); }

// The constants of Sect. 3 give these values by hand (worked out once from the paper's formulas);
// 1e-4 is the rounding of the published figures, not a tolerance on the code.
TEST(Barodesy, OedometricDirectionGivesK0) {
  const Tensor R0 = hostun().stress_direction(diag(-1, 0, 0));
  EXPECT_NEAR(R0(1, 1) / R0(0, 0), 0.4672, 1e-4);
  EXPECT_NEAR(R0(2, 2), R0(1, 1), 1e-15);
}

TEST(Barodesy, IsochoricTriaxialDirectionGivesCriticalStressRatio) {
  const Tensor R0 = hostun().stress_direction(diag(-2, 1, 1) / std::sqrt(6.0));
  const double ratio = R0(0, 0) / R0(1, 1);
  EXPECT_NEAR(ratio, 3.5087, 1e-4);
  const double phi_c = std::asin((ratio - 1) / (ratio + 1)) * 180 / M_PI;
  EXPECT_NEAR(phi_c, 33.81, 0.005);
}

TEST(Barodesy, CriticalVoidRatioAt100kPa) {
  EXPECT_NEAR(hostun().critical_void_ratio(100.0), 0.8425, 1e-4);
  EXPECT_NEAR(hostun().critical_void_ratio(0.0), 0.8703, 1e-15);  // e_c0 at zero stress
  EXPECT_LT(hostun().critical_void_ratio(1000.0), hostun().critical_void_ratio(100.0));
}

TEST(Barodesy, RateIsHomogeneousOfDegreeOneInStretching) {
  const Tensor T = some_stress(1), D = random_symmetric(2);
  const Tensor H = hostun().stress_rate(T, D, 0.7);
  for (double lambda : {1e-6, 0.3, 7.0, 1e5}) {
    EXPECT_LT((hostun().stress_rate(T, lambda * D, 0.7) - lambda * H).norm(), 1e-13 * lambda * H.norm()) << lambda;
  }
  // ... and not odd: reversing D does not reverse the rate (the law is incrementally nonlinear).
  EXPECT_GT((hostun().stress_rate(T, -D, 0.7) + H).norm(), 0.1 * H.norm());
}

TEST(Barodesy, RateIsIsotropic) {
  // H(Q T Q^T, Q D Q^T, e) = Q H(T, D, e) Q^T: the frame indifference the Jaumann rate relies on.
  const Tensor T = some_stress(3), D = random_symmetric(4);
  const Tensor Q = rotation(Vector3(0.3, -1, 2), 1.1);
  const Tensor H = hostun().stress_rate(T, D, 0.75);
  const Tensor HQ = hostun().stress_rate(Q * T * Q.transpose(), Q * D * Q.transpose(), 0.75);
  EXPECT_LT((HQ - Q * H * Q.transpose()).norm(), 1e-12 * H.norm());
}

TEST(Barodesy, ProportionalStressStateIsStationaryAtCriticalState) {
  // At e = e_c and T0 = R0 of an isochoric direction, f = c6 = -g, so H = 0.
  const Tensor D = diag(-2, 1, 1) / std::sqrt(6.0);
  const Tensor Tc = 200.0 * hostun().stress_direction(D);  // R0 is compressive for compressive D
  const double ec = hostun().critical_void_ratio(norm(Tc));
  const Tensor H = hostun().stress_rate(Tc, D, ec);
  EXPECT_LT(H.norm(), 1e-10 * std::pow(200.0, 0.5517) * 2218);
  // Away from e_c the same state is not stationary.
  EXPECT_GT(hostun().stress_rate(Tc, D, ec + 0.01).norm(), 1.0);
}

TEST(Barodesy, SingularStatesGiveZeroRateNotNaN) {
  const Tensor T = some_stress(5);
  EXPECT_EQ(hostun().stress_rate(T, Tensor::Zero(), 0.7), Tensor::Zero());
  EXPECT_EQ(hostun().stress_rate(Tensor::Zero(), random_symmetric(6), 0.7), Tensor::Zero());
  Tensor H;
  const Jacobian6 J0 = hostun().stress_rate_tangent(T, Tensor::Zero(), 0.7, &H);
  EXPECT_TRUE(J0.allFinite());
  EXPECT_EQ(H, Tensor::Zero());
  // At D = 0 the documented tangent is the one of isotropic compression.
  const Jacobian6 Jiso = hostun().stress_rate_tangent(T, -Tensor::Identity(), 0.7);
  EXPECT_LT((J0 - Jiso).norm(), 1e-12 * Jiso.norm());
  EXPECT_EQ(hostun().stress_rate_tangent(Tensor::Zero(), random_symmetric(7), 0.7), Jacobian6::Zero());
  // Approaching sigma -> 0 the rate vanishes continuously (h = sigma^c3).
  const Tensor tiny = 1e-12 * T / norm(T);
  EXPECT_LT(hostun().stress_rate(tiny, random_symmetric(8), 0.7).norm(), 1e-2);
}

// dH/dD against central differences. The step 1e-6 |D| gives a truncation error near 1e-12 |J| and a
// rounding error near 1e-10 |J| (|H| ~ 1e4 kPa/s, eps 1e-16, /1e-6): 1e-7 relative leaves a margin.
TEST(Barodesy, TangentMatchesFiniteDifferences) {
  const Tensor cases[] = {random_symmetric(9), diag(-1, 0, 0), diag(-1, 0.5, 0.5), diag(-2, 1, 1 + 1e-10),
                          -Tensor::Identity(), diag(1, -0.2, -0.2)};
  for (unsigned k = 0; k < 6; ++k) {
    const Tensor T = k % 2 ? some_stress(10 + k) : Tensor(diag(-100, -50, -50));
    const Tensor& D = cases[k];
    const double e = 0.6 + 0.05 * k;
    Tensor H;
    const Jacobian6 J = hostun().stress_rate_tangent(T, D, e, &H);
    EXPECT_LT((H - hostun().stress_rate(T, D, e)).norm(), 1e-13 * H.norm());
    Jacobian6 fd;
    const double step = 1e-6 * norm(D);
    for (int j = 0; j < 6; ++j) {
      const Tensor dD = unit_component(j) * step;
      fd.col(j) = to_components(hostun().stress_rate(T, D + dD, e) - hostun().stress_rate(T, D - dD, e)) / (2 * step);
    }
    EXPECT_LT((J - fd).norm(), 1e-7 * J.norm()) << "case " << k << "\nJ =\n" << J << "\nfd =\n" << fd;
  }
}

TEST(Barodesy, TangentIsHomogeneousOfDegreeZero) {
  const Tensor T = some_stress(20), D = random_symmetric(21);
  const Jacobian6 J = hostun().stress_rate_tangent(T, D, 0.7);
  EXPECT_LT((hostun().stress_rate_tangent(T, 1e3 * D, 0.7) - J).norm(), 1e-12 * J.norm());
  // Euler's theorem for a degree-one function: J d = H.
  EXPECT_LT((J * to_components(D) - to_components(hostun().stress_rate(T, D, 0.7))).norm(),
            1e-12 * J.norm() * norm(D));
}

TEST(Barodesy, RejectsParameterSetsWithoutPhysicalSense) {
  auto rejects = [](const char* key, double value, const char* word) {
    try {
      Barodesy b(BarodesyParameters::with(BarodesyParameters::hostun(), {{key, value}}));
      ADD_FAILURE() << key << " = " << value << " was accepted";
    } catch (const MaterialError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  rejects("c3", 1.0, "(0, 1)");
  rejects("c3", 1.2, "(0, 1)");
  rejects("c3", 0.0, "(0, 1)");
  rejects("c4", 0.0, "e_c falls");
  rejects("c4", 10.0, "e_c falls");
  rejects("c1", 1.0, "compression");
  rejects("c2", 0.5, "K0");
  rejects("c5", 1.0, "dilate");
  rejects("c6", -1.0, "> 0");
  rejects("e_c0", 0.0, "> 0");
  rejects("c1", std::nan(""), "finite");
  EXPECT_THROW(BarodesyParameters::with(BarodesyParameters::hostun(), {{"c7", 1.0}}), MaterialError);
}

// The admissible states: a void ratio in (0, ...) and finite values for every law; compression only
// for barodesy, up to its tolerance of mfsoil::kTensionTolerance |T| (checked on both sides of it).
TEST(Admissibility, BarodesyAdmitsCompressionOnlyAndEveryLawAPositiveVoidRatio) {
  const LinearElastic elastic({1e4, 0.25});
  for (const Material* m : {static_cast<const Material*>(&hostun()), static_cast<const Material*>(&elastic)}) {
    EXPECT_FALSE(m->inadmissible(some_stress(3), 0.8, {})) << m->name();
    EXPECT_FALSE(m->inadmissible(Tensor::Zero(), 0.8, {})) << m->name();  // stress-free: a fixed point of the law
    const auto e_zero = m->inadmissible(some_stress(3), 0.0, {});
    ASSERT_TRUE(e_zero) << m->name();
    EXPECT_NE(std::string(e_zero->what()).find("void ratio e = 0 is not positive"), std::string::npos) << e_zero->what();
    EXPECT_TRUE(m->inadmissible(some_stress(3), -0.01, {})) << m->name();
    EXPECT_TRUE(m->inadmissible(some_stress(3), std::nan(""), {})) << m->name();
    Tensor T = some_stress(3);
    T(0, 1) = T(1, 0) = INFINITY;
    EXPECT_TRUE(m->inadmissible(T, 0.8, {})) << m->name();
  }
  // A stress with one tensile principal direction, rotated out of the axes so that only the
  // eigenvalues can tell: principal stresses (-100, -50, t) kPa.
  const Tensor Q = rotation(Vector3(1, 2, 3).normalized(), 0.7);
  const auto stress_with = [&](double t) { return Tensor(Q * diag(-100, -50, t) * Q.transpose()); };
  const double n = norm(diag(-100, -50, 0));
  EXPECT_FALSE(hostun().inadmissible(stress_with(0.0), 0.8, {}));
  EXPECT_FALSE(hostun().inadmissible(stress_with(0.5 * kTensionTolerance * n), 0.8, {}));
  const auto tension = hostun().inadmissible(stress_with(2 * kTensionTolerance * n), 0.8, {});
  ASSERT_TRUE(tension);
  EXPECT_NE(std::string(tension->what()).find("tension"), std::string::npos) << tension->what();
  EXPECT_TRUE(hostun().inadmissible(stress_with(30.9), 0.8, {}));
  EXPECT_FALSE(elastic.inadmissible(stress_with(30.9), 0.8, {}));  // Hooke's law is defined in tension
}

TEST(MaterialFactory, BuildsByNameAndRejectsUnknowns) {
  EXPECT_EQ(make_material("hostun")->name(), "barodesy");
  EXPECT_EQ(std::get<double>(make_material("hostun", {{"c5", -4000.0}})->parameters().at("c5")), -4000);
  EXPECT_THROW(make_material("barodesy", {{"c1", -1.7}}), MaterialError);  // the others are missing
  EXPECT_THROW(make_material("granite"), MaterialError);
  EXPECT_EQ(std::get<double>(make_material("linear-elastic", {{"E", 2e4}})->parameters().at("E")), 2e4);
  EXPECT_THROW(make_material("linear-elastic", {{"nu", 0.5}}), MaterialError);
}

TEST(LinearElastic, RateAndTangentAreHookes) {
  const LinearElastic m({1e4, 0.2});
  const double lambda = 1e4 * 0.2 / (1.2 * 0.6), G = 1e4 / 2.4;
  const Tensor D = random_symmetric(30);
  const Tensor expected = lambda * D.trace() * Tensor::Identity() + 2 * G * D;
  EXPECT_LT((m.stress_rate(Tensor::Zero(), D, 0.7) - expected).norm(), 1e-12 * expected.norm());
  EXPECT_LT((m.stress_rate_tangent(Tensor::Zero(), D, 0.7) * to_components(D) - to_components(expected)).norm(),
            1e-12 * expected.norm());
}

TEST(JaumannRate, SuperposedRigidRotationRotatesTheStress) {
  // Objectivity of T' = H + W T - T W: a homogeneous deformation seen from a frame rotating at a
  // constant rate w about axis a has L* = Q D Q^T + Omega (Omega = Q' Q^T, the frame spin) if the
  // original motion is irrotational. Integrating both (RK4, 4000 steps of a 0.4 s path, error
  // ~1e-13 relative) must give T*(t) = Q(t) T(t) Q(t)^T to that accuracy.
  const Tensor D = 0.01 * Tensor(Vector3(-1.0, 0.3, 0.2).asDiagonal()) + 0.004 * (random_symmetric(40));
  const Vector3 axis = Vector3(1, 2, -1).normalized();
  const double w = 2.0;  // rad/s
  Tensor Omega;
  Omega << 0, -axis.z(), axis.y(), axis.z(), 0, -axis.x(), -axis.y(), axis.x(), 0;
  Omega *= w;
  const Material& m = hostun();
  auto Q = [&](double t) { return rotation(axis, w * t); };
  Tensor T = -100.0 * Tensor::Identity() + 10 * random_symmetric(41), Ts = T;
  double e = 0.7, es = 0.7;
  const int steps = 4000;
  const double dt = 0.4 / steps;
  auto f = [&](const Tensor& S, double ee, double t, bool rotated) {
    if (!rotated) return material_stress_rate(m, S, D, ee, {}, true);
    return material_stress_rate(m, S, Q(t) * D * Q(t).transpose() + Omega, ee, {}, true);
  };
  for (int n = 0; n < steps; ++n) {
    const double t = n * dt;
    for (bool rotated : {false, true}) {
      Tensor& S = rotated ? Ts : T;
      double& ee = rotated ? es : e;
      const Tensor k1 = f(S, ee, t, rotated), k2 = f(S + 0.5 * dt * k1, ee, t + dt / 2, rotated);
      const Tensor k3 = f(S + 0.5 * dt * k2, ee, t + dt / 2, rotated), k4 = f(S + dt * k3, ee, t + dt, rotated);
      S += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      ee += dt * void_ratio_rate(D, ee);  // tr D is frame independent
    }
  }
  const Tensor expected = Q(0.4) * T * Q(0.4).transpose();
  EXPECT_LT((Ts - expected).norm(), 1e-10 * T.norm());
  // Without the Jaumann terms the rotated stress is wrong by far more: the test can fail.
  Tensor Tn = -100.0 * Tensor::Identity() + 10 * random_symmetric(41);
  for (int n = 0; n < steps; ++n) {
    const Tensor L = Q(n * dt) * D * Q(n * dt).transpose() + Omega;
    Tn += dt * material_stress_rate(m, Tn, L, 0.7, {}, /*jaumann=*/false);
  }
  EXPECT_GT((Tn - expected).norm(), 1e-3 * T.norm());
}

}  // namespace
}  // namespace mfsoil
