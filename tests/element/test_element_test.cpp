// The element-test driver and the named laboratory tests, against the physics of barodesy and an
// independent integration of the same equations (reference_integration.hpp).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "element/lab_tests.hpp"
#include "material/barodesy.hpp"
#include "material/linear_elastic.hpp"
#include "reference_integration.hpp"

namespace mfsoil::element {
namespace {

const Barodesy& hostun() {
  static const Barodesy b(BarodesyParameters::hostun());
  return b;
}

ElementResult run(const LabTest& t, const IntegrationSettings& s = {}) {
  ElementResult r = run_element_test(hostun(), t.initial, t.phases, s);
  EXPECT_TRUE(r.ok()) << r.failure;
  return r;
}

double critical_void_ratio(const ElementState& s) {
  return hostun().critical_void_ratio(s.stress).value();
}

TEST(ElementTest, LongOedometricLoadingTendsToK0) {
  // From an isotropic state the stress direction is attracted to R0 of D0 = diag(-1, 0, 0):
  // K0 = R22/R11 = 0.467227 (test_barodesy). The distance to it must shrink with every decade of load.
  const double k0 = hostun().stress_direction(Tensor(Vector3(-1, 0, 0).asDiagonal()))(1, 1) /
                    hostun().stress_direction(Tensor(Vector3(-1, 0, 0).asDiagonal()))(0, 0);
  double previous = 1.0;
  for (double target : {1e2, 1e3, 1e4, 1e5}) {
    const ElementResult r = run(oedometer_test(0.8, 10, 1.0, {StressTarget{target}}));
    const ElementRow o = observe(r.states.back());
    EXPECT_NEAR(o.sigma[0], target, 1e-9 * target);  // the phase ends on its target
    EXPECT_NEAR(o.sigma[1], o.sigma[2], 1e-12 * target);
    const double distance = std::abs(o.sigma[2] / o.sigma[0] - k0);
    EXPECT_LT(distance, previous) << target;
    previous = distance;
  }
  EXPECT_LT(previous, 2e-4);  // after four decades of load K0 = 0.4672 to the published digits
  EXPECT_NEAR(k0, 0.4672, 1e-4);
}

TEST(ElementTest, DrainedTriaxialTendsToCriticalState) {
  // At large strain the stress ratio tends to R11/R22 of the isochoric direction (3.5087,
  // phi_c = 33.81 deg) and e to e_c: from both sides, dense and loose. Values at eps1 = 0.9 (log
  // strain 2.3): the approach is exponential in strain, and 0.2 % on the ratio, 0.002 on e, is
  // where both samples are after that strain.
  for (double e0 : {0.67, 0.9}) {
    const ElementResult r = run(triaxial_test(e0, 100, 0.9));
    const ElementState& s = r.states.back();
    const ElementRow o = observe(s);
    EXPECT_NEAR(o.sigma[0] / o.sigma[2], 3.5087, 0.002 * 3.5087) << e0;
    EXPECT_NEAR(s.void_ratio, critical_void_ratio(s), 2e-3) << e0;
    // The lateral stress control holds: Newton leaves at most 1e-12 of the terms of H (~4e4 kPa/s
    // here) unbalanced per evaluation, so over a pseudo-time of 2.3 s the drift stays below 1e-7 kPa.
    EXPECT_NEAR(o.sigma[2], 100.0, 1e-7);
  }
}

TEST(ElementTest, UndrainedTriaxialTendsToCriticalState) {
  // Isochoric: e stays e0, the stress drifts until e_c(sigma) = e0, at the critical stress ratio.
  for (double e0 : {0.7, 0.85}) {
    const ElementResult r = run(undrained_triaxial_test(e0, 100, 0.9));
    const ElementState& s = r.states.back();
    const ElementRow o = observe(s);
    EXPECT_NEAR(s.void_ratio, e0, 1e-12);
    EXPECT_NEAR(o.eps_v, 0.0, 1e-12);
    EXPECT_NEAR(o.sigma[0] / o.sigma[2], 3.5087, 0.002 * 3.5087) << e0;
    EXPECT_NEAR(critical_void_ratio(s), e0, 2e-3) << e0;
  }
}

TEST(ElementTest, LooseContractsWithoutPeakDensepeaksAndDilates) {
  const ElementResult loose = run(triaxial_test(0.9, 100, 0.3));
  const ElementResult dense = run(triaxial_test(0.67, 100, 0.3));
  // Loose: q rises monotonically, the volume only decreases.
  for (std::size_t i = 1; i < loose.states.size(); ++i) {
    EXPECT_GE(observe(loose.states[i]).q, observe(loose.states[i - 1]).q) << i;
    EXPECT_GE(observe(loose.states[i]).eps_v, observe(loose.states[i - 1]).eps_v) << i;
  }
  // Dense: an interior peak of q well above the final value, and net dilation (eps_v < 0).
  double q_peak = 0, eps_peak = 0;
  for (const auto& s : dense.states) {
    const ElementRow o = observe(s);
    if (o.q > q_peak) q_peak = o.q, eps_peak = o.eps1;
  }
  const ElementRow end = observe(dense.states.back());
  EXPECT_GT(eps_peak, 0.01);
  EXPECT_LT(eps_peak, 0.1);
  EXPECT_GT(q_peak, 1.2 * end.q);
  EXPECT_LT(end.eps_v, -0.02);
  // ... after a small initial contraction.
  double eps_v_max = 0;
  for (const auto& s : dense.states) eps_v_max = std::max(eps_v_max, observe(s).eps_v);
  EXPECT_GT(eps_v_max, 0.0);
}

TEST(ElementTest, VoidRatioFollowsTheVolumeExactly) {
  // e' = (1 + e) tr D integrates to (1 + e)/(1 + e0) = V/V0: an invariant of the integration.
  const ElementResult r = run(oedometer_test(0.8, 10, 1.0, parse_program("400/100/800")));
  for (const auto& s : r.states)
    EXPECT_NEAR((1 + s.void_ratio) / 1.8, 1 - observe(s).eps_v, 1e-9) << s.time;
}

TEST(ElementTest, CurvesAreRateIndependent) {
  // Scaling every prescribed stretching by 1000 scales the rates and leaves the curves unchanged.
  LabTest slow = triaxial_test(0.67, 100, 0.2), fast = slow;
  for (auto& c : fast.phases[0].control) c.value *= 1000;
  const ElementResult a = run(slow), b = run(fast);
  ASSERT_EQ(a.states.size(), b.states.size());
  for (std::size_t i = 0; i < a.states.size(); ++i) {
    EXPECT_NEAR(b.states[i].time * 1000, a.states[i].time, 1e-12 * (1 + a.states[i].time));
    EXPECT_LT((b.states[i].stress - a.states[i].stress).norm(), 1e-9 * a.states[i].stress.norm());
  }
}

// Error of the dense triaxial test at eps1_max against a run at tolerance 1e-13.
double triaxial_error(const IntegrationSettings& s, double eps1_max) {
  IntegrationSettings tight;
  tight.tolerance = 1e-13;
  const ElementState reference = run(triaxial_test(0.67, 100, eps1_max), tight).states.back();
  const ElementState end = run(triaxial_test(0.67, 100, eps1_max), s).states.back();
  return (end.stress - reference.stress).norm() / reference.stress.norm();
}

TEST(ElementTest, FixedStepsConvergeAtFifthOrder) {
  // Dormand-Prince's fifth-order solution: halving the step divides the error by about 2^5. Barodesy
  // relaxes the stress direction over a strain of about sigma^(1-c3)/c6 ~ 0.005 at 100 kPa, so the
  // asymptotic range needs steps well below that, and the decay of that transient damps the error made
  // early on: measured orders there lie between 5 and 6 (5.95, 6.01, 5.82 for these steps). Below 4.5
  // would mean a lower-order method, above 6.5 a meaningless measurement.
  std::vector<double> errors;
  for (double h : {0.005, 0.0025, 0.00125, 0.000625}) {
    IntegrationSettings s;
    s.fixed_step = h;
    errors.push_back(triaxial_error(s, 0.02));
  }
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double order = std::log2(errors[i - 1] / errors[i]);
    EXPECT_GT(order, 4.5) << errors[i - 1] << " -> " << errors[i];
    EXPECT_LT(order, 6.5) << errors[i - 1] << " -> " << errors[i];
  }
}

TEST(ElementTest, AdaptiveErrorFallsWithTolerance) {
  // With local error per step control (and local extrapolation) the global error is proportional to
  // the tolerance: slopes near 1 per decade (measured 0.92, 0.99 on this curve), error below 10 tol.
  // The strain cap on steps would hide the effect, so it is lifted.
  std::vector<double> errors;
  for (double tol : {1e-5, 1e-7, 1e-9}) {
    IntegrationSettings s;
    s.tolerance = tol;
    s.max_strain_increment = 1.0;
    errors.push_back(triaxial_error(s, 0.3));
    EXPECT_LT(errors.back(), 10 * tol) << tol;
  }
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double slope = std::log10(errors[i - 1] / errors[i]) / 2;  // per decade of tolerance
    EXPECT_GT(slope, 0.7);
    EXPECT_LT(slope, 1.3);
  }
}

// Relative agreement with the independent RK4 integration at every row of the driver's curve. The
// requirement is 0.1 %; at its default tolerance (1e-7) the driver's global error is of the order of
// the tolerance (measured: 1.6e-8 to 5.7e-8), so 1e-6, ten times the tolerance, is asserted.
constexpr double kAgreement = 1e-6;

TEST(ElementTest, TriaxialCurvesAgreeWithIndependentIntegration) {
  for (double e0 : {0.67, 0.9}) {
    const ElementResult r = run(triaxial_test(e0, 100, 0.3));
    reference::State ref{100, 100, 0, 0, e0};
    double q_max = 0, eps_v_max = 0;
    for (const auto& s : r.states) q_max = std::max(q_max, observe(s).q), eps_v_max = std::max(eps_v_max, std::abs(observe(s).eps_v));
    double worst_q = 0, worst_v = 0;
    for (const auto& s : r.states) {
      const ElementRow o = observe(s);
      ref = reference::integrate(hostun(), ref, o.eps1_log, reference::Path::DrainedTriaxial);
      const double q_ref = ref.sigma1 - ref.sigma3;
      const double eps_v_ref = -std::expm1(-(ref.eps1_log + 2 * ref.eps3_log));
      worst_q = std::max(worst_q, std::abs(o.q - q_ref) / std::max(q_ref, 1e-3 * q_max));
      worst_v = std::max(worst_v, std::abs(o.eps_v - eps_v_ref) / eps_v_max);
      EXPECT_NEAR(s.void_ratio, ref.e, kAgreement * ref.e);
    }
    EXPECT_LT(worst_q, kAgreement) << e0;
    EXPECT_LT(worst_v, kAgreement) << e0;
    RecordProperty("worst_q_e0_" + std::to_string(e0), std::to_string(worst_q));
  }
}

TEST(ElementTest, OedometerCurveAgreesWithIndependentIntegration) {
  const LabTest t = oedometer_test(0.8, 10, 1.0, parse_program("400/100/800/200/1600"));
  const ElementResult r = run(t);
  reference::State ref{10, 10, 0, 0, 0.8};
  double worst = 0;
  for (const auto& s : r.states) {
    const ElementRow o = observe(s);
    ref = reference::integrate(hostun(), ref, o.eps1_log, reference::Path::Oedometric);
    worst = std::max({worst, std::abs(o.sigma[0] - ref.sigma1) / ref.sigma1, std::abs(o.sigma[2] - ref.sigma3) / ref.sigma3});
    EXPECT_NEAR(s.void_ratio, ref.e, kAgreement * ref.e);
  }
  EXPECT_LT(worst, kAgreement);
  // Every phase ended on its target, in program order.
  const double targets[] = {400, 100, 800, 200, 1600};
  int phase = 0;
  for (std::size_t i = 1; i < r.states.size(); ++i) {
    if (i + 1 == r.states.size() || r.states[i + 1].phase != r.states[i].phase) {
      EXPECT_NEAR(observe(r.states[i]).sigma[0], targets[phase], 1e-9 * targets[phase]);
      ++phase;
    }
  }
  EXPECT_EQ(phase, 5);
}

TEST(ElementTest, IsotropicCompressionStaysIsotropic) {
  const ElementResult r = run(isotropic_test(0.8, 10, parse_program("500/50/1000")));
  const ElementRow o = observe(r.states.back());
  EXPECT_NEAR(o.p, 1000, 1e-9 * 1000);
  EXPECT_NEAR(o.sigma[0], o.sigma[2], 1e-10 * o.p);
  // Reloading past the previous maximum: the void ratio is below that at the first pass of 500 kPa.
  EXPECT_LT(r.states.back().void_ratio, 0.8);
}

TEST(ElementTest, OutputIntervalPutsRowsOnAStrainGrid) {
  IntegrationSettings s;
  s.output_interval = 0.01;
  const ElementResult r = run(triaxial_test(0.9, 100, 0.1), s);
  ASSERT_EQ(r.states.size(), 11u);  // eps1 = 0, 0.01, ..., 0.1
  for (std::size_t i = 0; i < r.states.size(); ++i) EXPECT_NEAR(observe(r.states[i]).eps1, 0.01 * i, 1e-12);
}

TEST(ElementTest, LinearElasticOedometerHasConstrainedModulus) {
  // For Hooke's law (hypoelastic, log strain) sigma1 - sigma0 = M eps1_log with M = lambda + 2G.
  const LinearElastic m({1e4, 0.25});
  const LabTest t = oedometer_test(0.8, 10, 1.0, {StrainTarget{0.01}});
  const ElementResult r = run_element_test(m, t.initial, t.phases);
  ASSERT_TRUE(r.ok()) << r.failure;
  const ElementRow o = observe(r.states.back());
  const double M = 1e4 * 0.75 / (1.25 * 0.5);
  EXPECT_NEAR(o.sigma[0] - 10, M * o.eps1_log, 1e-9 * M * o.eps1_log);
  EXPECT_NEAR(o.sigma[2] - 10, 0.25 / 0.75 * M * o.eps1_log, 1e-9 * M * o.eps1_log);
}

TEST(ElementTest, UnreachableTargetFailsWithAMessage) {
  // Unloading cannot reach a target above the current stress by extension... here: a triaxial-like
  // phase with stress control whose target the path never reaches (q is bounded at critical state).
  LabTest t = triaxial_test(0.9, 100, 0.1);
  t.phases[0].end = {PhaseEnd::Quantity::AxialStress, 5000};
  t.phases[0].max_strain = 0.5;
  const ElementResult r = run_element_test(hostun(), t.initial, t.phases);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.failure.find("phase 1"), std::string::npos) << r.failure;
  EXPECT_NE(r.failure.find("5000"), std::string::npos) << r.failure;
  EXPECT_GT(r.states.size(), 10u);  // the good states are kept
  for (const auto& s : r.states) EXPECT_TRUE(s.stress.allFinite());
}

// Impossible states end the test where they are reached, the states before kept, all of them admissible.
void expect_stops_before_an_impossible_state(const Material& m, const LabTest& t, const std::string& why) {
  const ElementResult r = run_element_test(m, t.initial, t.phases);
  ASSERT_FALSE(r.ok()) << "completed: sigma1 = " << -r.states.back().stress(0, 0) << " kPa, e = " << r.states.back().void_ratio;
  EXPECT_NE(r.failure.find(why), std::string::npos) << r.failure;
  EXPECT_NE(r.failure.find(fmt::format("step {} would reach sigma = (", r.accepted_steps + 1)), std::string::npos)
      << r.failure;
  EXPECT_EQ(r.states.size(), static_cast<std::size_t>(r.accepted_steps) + 1);  // every good state is kept
  for (const ElementState& s : r.states) EXPECT_FALSE(m.inadmissible(s.stress, s.void_ratio, s.state));
}

TEST(ElementTest, StrainControlledUnloadingStopsWhereTheSandWouldCarryTension) {
  // Oedometric unloading by strain to nearly the initial height: the axial stress reaches zero at
  // eps1 = 0.0068 and the law would carry on into tension (-31 kPa at eps1 = 0.001).
  expect_stops_before_an_impossible_state(
      hostun(), oedometer_test(0.8, 10, 1.0, {StrainTarget{0.02}, StrainTarget{0.001}}), "tension");
}

TEST(ElementTest, LooseSampleCollapsesIntoTensionAndStops) {
  // e0 = 2 lies far above e_c: barodesy relaxes the axial stress through zero within a few steps.
  expect_stops_before_an_impossible_state(hostun(), triaxial_test(2.0, 100, 0.3), "tension");
}

TEST(ElementTest, VoidRatioStopsAboveZero) {
  // Isotropic compression to 1e7 kPa: e passes 0 near 2.4e5 kPa (e_c < 0 beyond 4e5 kPa).
  expect_stops_before_an_impossible_state(hostun(), isotropic_test(0.8, 10, {StressTarget{1e7}}), "is not positive");
}

TEST(ElementTest, LinearElasticityMayEnterTension) {
  // Hooke's law admits tension: unloading past the initial height completes, ending in tension
  // (sigma1 = 10 kPa - M 0.01 = -110 kPa).
  const LinearElastic m({1e4, 0.25});
  const LabTest t = oedometer_test(0.8, 10, 1.0, {StrainTarget{0.02}, StrainTarget{-0.01}});
  const ElementResult r = run_element_test(m, t.initial, t.phases);
  ASSERT_TRUE(r.ok()) << r.failure;
  EXPECT_LT(observe(r.states.back()).sigma[0], 0.0);
}

TEST(LabTests, RejectBadInputNamingIt) {
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message([] { triaxial_test(0.67, -100, 0.3); }).find("sigma_c"), std::string::npos);
  EXPECT_NE(message([] { triaxial_test(0.0, 100, 0.3); }).find("e0"), std::string::npos);
  EXPECT_NE(message([] { triaxial_test(0.67, 100, 1.5); }).find("eps1_max"), std::string::npos);
  EXPECT_NE(message([] { parse_program(""); }).find("empty"), std::string::npos);
  EXPECT_NE(message([] { parse_program("400/abc/800"); }).find("entry 2 'abc'"), std::string::npos);
  EXPECT_NE(message([] { parse_program("400//800"); }).find("entry 2"), std::string::npos);
  EXPECT_NE(message([] { oedometer_test(0.8, 10, 1, parse_program("400/400")); }).find("entry 2"), std::string::npos);
  EXPECT_NE(message([] { oedometer_test(0.8, 10, 1, parse_program("400/-100")); }).find("entry 2"), std::string::npos);
  EXPECT_NE(message([] { oedometer_test(0.8, 10, 0, parse_program("400")); }).find("k0"), std::string::npos);
  const auto program = parse_program("400/eps1=0.05/100");
  ASSERT_EQ(program.size(), 3u);
  EXPECT_DOUBLE_EQ(std::get<StrainTarget>(program[1]).value, 0.05);
}

}  // namespace
}  // namespace mfsoil::element
