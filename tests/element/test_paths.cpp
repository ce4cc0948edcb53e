// The element-test paths beyond the monotonic tests: cyclic programs, drained and undrained cyclic
// triaxial, simple shear (with its spin), general mixed control, and the incremental driver of a UMAT,
// each against what its kinematics or an exact solution says.
#include <gtest/gtest.h>

#include <cmath>

#include "element/lab_tests.hpp"
#include "material/barodesy.hpp"
#include "material/hypoplasticity.hpp"
#include "material/linear_elastic.hpp"
#include "material/umat.hpp"

namespace mfsoil::element {
namespace {

const Barodesy& hostun() {
  static const Barodesy b(BarodesyParameters::hostun());
  return b;
}

std::string library(const std::string& name) { return std::string(MFSOIL_UMAT_DIR) + "/lib" + name + ".so"; }

// The states that end each phase.
std::vector<ElementState> phase_ends(const ElementResult& r) {
  std::vector<ElementState> ends;
  for (std::size_t i = 1; i < r.states.size(); ++i)
    if (i + 1 == r.states.size() || r.states[i + 1].phase != r.states[i].phase) ends.push_back(r.states[i]);
  return ends;
}

TEST(CyclicPrograms, RepeatTheTargetsAndEndEveryPhaseOnIts) {
  const auto program = repeat(parse_program("q=60/q=-30", "q", "eps1"), 5);
  ASSERT_EQ(program.size(), 10u);
  for (const bool drained : {true, false}) {
    const LabTest t = triaxial_program_test(0.7, 100, program, drained);
    const ElementResult r = run_element_test(hostun(), t.initial, t.phases);
    ASSERT_TRUE(r.ok()) << r.failure;
    const auto ends = phase_ends(r);
    ASSERT_EQ(ends.size(), 10u);
    for (std::size_t k = 0; k < ends.size(); ++k) {
      const ElementRow o = observe(ends[k]);
      EXPECT_NEAR(o.q, k % 2 == 0 ? 60.0 : -30.0, 1e-9 * 60) << k;
      if (drained) {
        EXPECT_NEAR(o.sigma[2], 100.0, 1e-7);  // the cell pressure held
      } else {
        EXPECT_NEAR(ends[k].void_ratio, 0.7, 1e-12);  // isochoric
      }
    }
  }
  // Targets that do not move are refused, as in a monotonic program.
  EXPECT_THROW(oedometer_test(0.8, 10, 1, repeat(parse_program("400"), 2)), std::invalid_argument);
  EXPECT_THROW(repeat(parse_program("400"), 0), std::invalid_argument);
}

TEST(CyclicPrograms, UndrainedCyclesAccumulatePorePressureInLooseSand) {
  // The hallmark of the undrained cyclic test on loose sand: the mean effective stress falls cycle by
  // cycle (the volume held, the skeleton tends to contract).
  const Hypoplasticity m(HypoplasticityParameters::hostun());
  const LabTest t = triaxial_program_test(0.85, 100, repeat(parse_program("q=20/q=-20", "q", "eps1"), 4), false);
  const ElementResult r = run_element_test(m, t.initial, t.phases);
  ASSERT_TRUE(r.ok()) << r.failure;
  std::vector<double> p;
  for (const auto& s : phase_ends(r)) p.push_back(observe(s).p);
  for (std::size_t k = 2; k < p.size(); k += 2) EXPECT_LT(p[k], p[k - 2]) << k;
  EXPECT_LT(p.back(), 0.5 * 100);  // towards liquefaction: 22 kPa left after 4 cycles
}

TEST(SimpleShear, HypoelasticShearWithTheJaumannRateGivesTheSineSolution) {
  // Zaremba-Jaumann hypoelasticity in simple shear at constant volume: tau = G sin(gamma) and
  // sigma11 - sigma0 = G (1 - cos gamma) exactly. Without the spin of the shearing tau would be G gamma
  // (4 % more at gamma = 0.5): the test sees the spin.
  const LinearElastic m(LinearElasticParameters::with({{"E", 1e4}, {"nu", 0.25}}));
  const double G = 1e4 / 2.5;
  IntegrationSettings s;
  s.tolerance = 1e-11;
  const LabTest t = simple_shear_test(0.7, 100, 1.0, {StrainTarget{0.5}}, true);
  const ElementResult r = run_element_test(m, t.initial, t.phases, s);
  ASSERT_TRUE(r.ok()) << r.failure;
  double worst = 0;
  for (const auto& st : r.states) {
    const ElementRow o = observe(st);
    worst = std::max({worst, std::abs(o.tau - G * std::sin(o.gamma)) / G, std::abs(o.sigma[0] - 100 - G * (1 - std::cos(o.gamma))) / G});
  }
  std::printf("simple shear of Hooke's law to gamma = 0.5: largest error against the sine solution %.1e G\n", worst);
  EXPECT_NEAR(observe(r.states.back()).gamma, 0.5, 1e-12);
  EXPECT_LT(worst, 1e-8);
}

TEST(SimpleShear, TheNormalStressIsHeldAndDenseSandDilates) {
  const Hypoplasticity m(HypoplasticityParameters::hostun());
  const LabTest t = simple_shear_test(0.65, 100, 0.5, {StrainTarget{0.15}}, false);
  const ElementResult r = run_element_test(m, t.initial, t.phases);
  ASSERT_TRUE(r.ok()) << r.failure;
  double tau_max = 0;
  for (const auto& st : r.states) {
    const ElementRow o = observe(st);
    EXPECT_NEAR(o.sigma[0], 100.0, 1e-7);
    EXPECT_NEAR(st.log_strain(1, 1), 0.0, 1e-15);  // no lateral strain
    tau_max = std::max(tau_max, o.tau);
  }
  const ElementRow end = observe(r.states.back());
  EXPECT_LT(end.eps_v, -0.01);  // dilated
  EXPECT_GT(tau_max, 0.5 * 100);
  EXPECT_LT(end.tau, tau_max);  // softening after the peak
}

TEST(SimpleShear, CyclicProgramOfShearStrainTargets) {
  const LabTest t = simple_shear_test(0.8, 100, 1, repeat(parse_program("gamma=0.005/gamma=-0.005", "tau", "gamma"), 3),
                                      false);
  const ElementResult r = run_element_test(hostun(), t.initial, t.phases);
  ASSERT_TRUE(r.ok()) << r.failure;
  const auto ends = phase_ends(r);
  ASSERT_EQ(ends.size(), 6u);
  for (std::size_t k = 0; k < ends.size(); ++k) EXPECT_NEAR(observe(ends[k]).gamma, k % 2 ? -0.005 : 0.005, 1e-12);
}

TEST(MixedControl, ReproducesTheDrainedTriaxialTest) {
  // eps11 driven at a constant rate, sigma22 and sigma33 held at sigma_c, shear strains held: the drained
  // triaxial test, so the two must agree to the integration's tolerance.
  MixedPhase p = parse_mixed_phase("deps11=0.2,dsigma22=0,dsigma33=0,duration=1");
  const LabTest mixed = mixed_test(0.67, {100, 100, 100, 0, 0, 0}, {p});
  const LabTest triaxial = triaxial_test(0.67, 100, 1 - std::exp(-0.2));
  IntegrationSettings s;
  s.tolerance = 1e-10;
  const ElementResult a = run_element_test(hostun(), mixed.initial, mixed.phases, s),
                      b = run_element_test(hostun(), triaxial.initial, triaxial.phases, s);
  ASSERT_TRUE(a.ok() && b.ok()) << a.failure << b.failure;
  EXPECT_NEAR(a.states.back().log_strain(0, 0), -0.2, 1e-12);
  std::printf("mixed control against the triaxial test: %.1e relative\n",
              norm(a.states.back().stress - b.states.back().stress) / norm(b.states.back().stress));
  EXPECT_LT(norm(a.states.back().stress - b.states.back().stress), 1e-7 * norm(b.states.back().stress));
}

TEST(MixedControl, StressAndStrainTargetsOfEveryComponentAreReached) {
  // Linear elasticity: sigma12 = 2 G eps12 exactly; every target met at the end of its phase.
  const LinearElastic m(LinearElasticParameters::with({{"E", 1e4}, {"nu", 0.25}}));
  const LabTest t = mixed_test(0.7, {100, 100, 100, 0, 0, 0},
                               {parse_mixed_phase("sigma12=10,eps22=0.001,sigma33=120,duration=2"),
                                parse_mixed_phase("sigma12=-5,deps22=0,dsigma33=0,eps13=0.0005")});
  const ElementResult r = run_element_test(m, t.initial, t.phases);
  ASSERT_TRUE(r.ok()) << r.failure;
  const auto ends = phase_ends(r);
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_NEAR(ends[0].time, 2.0, 1e-12);
  EXPECT_NEAR(-ends[0].stress(0, 1), 10, 1e-9);
  EXPECT_NEAR(-ends[0].log_strain(1, 1), 0.001, 1e-12);
  EXPECT_NEAR(-ends[0].stress(2, 2), 120, 1e-9);
  EXPECT_NEAR(-ends[1].stress(0, 1), -5, 1e-9);
  EXPECT_NEAR(-ends[1].log_strain(0, 2), 0.0005, 1e-12);
  EXPECT_NEAR(ends[1].stress(0, 1), 2 * 4000 * ends[1].log_strain(0, 1), 1e-9);  // no spin: exact
}

TEST(MixedControl, BadPhasesAreRefusedNamingTheKey) {
  const auto message = [](const std::string& text) {
    try {
      parse_mixed_phase(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("eps44=1").find("unknown key 'eps44'"), std::string::npos);
  EXPECT_NE(message("eps11=1,sigma11=2").find("component 11 is controlled twice"), std::string::npos);
  EXPECT_NE(message("duration=-1").find("duration = -1"), std::string::npos);
  EXPECT_NE(message("eps11").find("not KEY=VALUE"), std::string::npos);
}

// ---- the incremental driver of a UMAT ----

UmatSettings barodesy_umat() {
  UmatSettings s;
  s.library = library("barodesy_f");
  s.umat_name = "BARODESY-2012";
  for (const auto& [k, v] : BarodesyParameters::hostun().as_map()) s.props.push_back(v);
  s.statev = {0.0};
  s.void_ratio_statev = 1;
  return s;
}

// The largest difference of q (triaxial) or sigma1 (oedometer) between two runs of the same test at the
// states of the first, relative to the largest value of that quantity.
double difference(const ElementResult& a, const ElementResult& b, bool triaxial) {
  const auto value = [&](const ElementState& s) { return triaxial ? observe(s).q : observe(s).sigma[0]; };
  const auto strain = [&](const ElementState& s) { return observe(s).eps1; };
  double worst = 0, size = 0;
  for (const ElementState& s : a.states) {
    // b at the same phase and eps1, linearly between its states
    for (std::size_t i = 1; i < b.states.size(); ++i) {
      const ElementState &lo = b.states[i - 1], &hi = b.states[i];
      if (hi.phase != s.phase) continue;
      const double x0 = strain(lo), x1 = strain(hi), x = strain(s);
      if ((x - x0) * (x - x1) > 0 || x0 == x1) continue;
      const double w = (x - x0) / (x1 - x0);
      worst = std::max(worst, std::abs(value(s) - ((1 - w) * value(lo) + w * value(hi))));
      break;
    }
    size = std::max(size, std::abs(value(s)));
  }
  return worst / size;
}

TEST(IncrementalDriver, TheBarodesyUmatConvergesToTheBuiltInLawAsTheToleranceFalls) {
  // Its increments' error, measured by step doubling, is kept below the tolerance and the two halves are
  // extrapolated (Richardson), so the curves converge with the increments: to the UMAT's own solution of
  // its rate law, which is barodesy's. Against the built-in law integrated at 1e-10 the difference must
  // fall by more than 5 over two decades of tolerance (measured: 21, about tol^(2/3)) and be small at
  // 1e-7.
  const Umat umat(barodesy_umat());
  IntegrationSettings tight;
  tight.tolerance = 1e-10;
  tight.output_interval = 1e-5;  // rows close enough for linear interpolation between them (1e-7 of q)
  const LabTest t = triaxial_test(0.7, 100, 0.2);
  const ElementResult reference = run_element_test(hostun(), t.initial, t.phases, tight);
  ASSERT_TRUE(reference.ok()) << reference.failure;
  std::vector<double> errors;
  for (const double tol : {1e-5, 1e-6, 1e-7}) {
    IntegrationSettings s;
    s.tolerance = tol;
    const ElementResult r = run_element_test(umat, t.initial, t.phases, s);
    ASSERT_TRUE(r.ok()) << r.failure;
    errors.push_back(difference(r, reference, true));
    std::printf("tolerance %.0e: %d increments (%d rejected), largest difference in q %.2e of q_max\n", tol,
                r.accepted_steps, r.rejected_steps, errors.back());
  }
  EXPECT_LT(errors[2], 1e-4);
  EXPECT_LT(errors[2], errors[0] / 5);  // two decades of tolerance: at least a factor 5 (sqrt 100 / 2)
}

TEST(IncrementalDriver, LinearElasticUmatsReproduceTheBuiltInLawOnEveryPath) {
  // Exact increments of a linear law: the incremental driver must reproduce the rate-law driver on
  // every path, through the shear conventions (simple shear with spin; a mixed path with a
  // stress-controlled shear, which goes through DDSDDE's shear columns).
  const LinearElastic builtin(LinearElasticParameters::with({{"E", 1e4}, {"nu", 0.3}}));
  const std::vector<LabTest> tests{
      triaxial_program_test(0.7, 100, repeat(parse_program("q=200/q=-50", "q", "eps1"), 2), true),
      simple_shear_test(0.7, 100, 0.5, {StrainTarget{0.3}}, false),
      mixed_test(0.7, {100, 80, 80, 0, 0, 0}, {parse_mixed_phase("sigma12=20,dsigma11=10,eps22=0.002,sigma23=-4")})};
  for (const std::string lib : {"linear_elastic_f", "linear_elastic_c"}) {
    UmatSettings s;
    s.library = library(lib);
    s.props = {1e4, 0.3};
    const Umat umat(s);
    for (const LabTest& t : tests) {
      const ElementResult a = run_element_test(umat, t.initial, t.phases), b = run_element_test(builtin, t.initial, t.phases);
      ASSERT_TRUE(a.ok() && b.ok()) << a.failure << b.failure;
      std::printf("%s, %s: stress %.1e, strain %.1e relative\n", lib.c_str(), t.kind.c_str(),
                  norm(a.states.back().stress - b.states.back().stress) / norm(b.states.back().stress),
                  norm(a.states.back().log_strain - b.states.back().log_strain) / norm(b.states.back().log_strain));
      EXPECT_LT(norm(a.states.back().stress - b.states.back().stress), 1e-7 * norm(b.states.back().stress)) << lib << " " << t.kind;
      EXPECT_LT(norm(a.states.back().log_strain - b.states.back().log_strain), 1e-7 * norm(b.states.back().log_strain))
          << lib << " " << t.kind;
    }
  }
}

TEST(IncrementalDriver, RefusedIncrementsAreCutAndAFailureNamesTheLibraryPointAndStep) {
  // PNEWDT < 1 on every increment, NaN from the third call: cut, again and again, then the failure.
  for (const auto& [lib, why] : std::vector<std::pair<std::string, std::string>>{
           {"pnewdt_c", "asks for a shorter increment (PNEWDT = 0.5)"}, {"nan_c", "non-finite STRESS"}}) {
    UmatSettings s;
    s.library = library(lib);
    const Umat umat(s);
    const LabTest t = oedometer_test(0.7, 10, 1, parse_program("100"));
    const ElementResult r = run_element_test(umat, t.initial, t.phases);
    EXPECT_FALSE(r.ok());
    EXPECT_NE(r.failure.find("refused 25 increments in a row"), std::string::npos) << r.failure;
    EXPECT_NE(r.failure.find(why), std::string::npos) << r.failure;
    EXPECT_NE(r.failure.find(library(lib)), std::string::npos) << r.failure;
    EXPECT_NE(r.failure.find("at point 0 (NOEL 1), step 1"), std::string::npos) << r.failure;
  }
}

}  // namespace
}  // namespace mfsoil::element
