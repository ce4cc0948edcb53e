// Von Wolffersdorff's hypoplasticity (1996) with the intergranular strain of Niemunis & Herle (1997),
// checked by the invariants its equations imply: the critical state, the limit void ratios, the shape
// of the response envelope, rate independence, the small-strain stiffness of the intergranular strain
// and its recovery (docs/materials.md, "Verification").
#include <gtest/gtest.h>

#include <cmath>

#include "element/envelope.hpp"
#include "element/lab_tests.hpp"
#include "material/barodesy.hpp"
#include "material/hypoplasticity.hpp"
#include "tensors.hpp"

namespace mfsoil {
namespace {

using test::diag;
using test::random_symmetric;

constexpr double kPi = 3.14159265358979323846;

HypoplasticityParameters hostun(bool intergranular_strain = true) {
  HypoplasticityParameters p = HypoplasticityParameters::hostun();
  p.intergranular_strain = intergranular_strain;
  return p;
}

std::vector<double> components_of(const Tensor& delta) {
  const Sym6 c = to_components(delta);
  return {c.data(), c.data() + 6};
}

// The terms that cancel in H at a stationary state: |L| |D|, the scale of H's rounding.
double scale(const Hypoplasticity& m, const Tensor& T, double e) { return m.parts(T, e).L.norm(); }

TEST(Hypoplasticity, CriticalStateIsStationaryUnderIsochoricShearingInCompressionAndExtension) {
  // T° = 0 at e = e_c(p) for D = -T^*/|T^*| exactly when |T^*| = F/a: the stress ratio of phi_c,
  // sigma1/sigma3 = (1 + sin phi_c)/(1 - sin phi_c) in compression and its inverse in extension (the
  // Matsuoka-Nakai surface through both). Any error in a, F or the Lode angle's sign breaks this.
  const Hypoplasticity m(hostun(false));
  const double s = std::sin(31.0 * kPi / 180);
  for (const bool compression : {true, false}) {
    const double ratio = compression ? (1 + s) / (1 - s) : (1 - s) / (1 + s);  // sigma1 / sigma3
    const Tensor T = -diag(ratio, 1, 1) * 200.0;
    const double e_c = *m.critical_void_ratio(T);
    const Tensor t_star = T / T.trace() - Tensor::Identity() / 3.0;
    const Tensor D = -t_star / norm(t_star);
    EXPECT_NEAR(D.trace(), 0.0, 1e-15);
    const Tensor H = m.stress_rate(T, D, e_c);
    std::printf("%s: |H| / |L| = %.1e at sigma1/sigma3 = %.5f, e_c = %.5f\n", compression ? "compression" : "extension",
                norm(H) / scale(m, T, e_c), ratio, e_c);
    EXPECT_LT(norm(H), 1e-12 * scale(m, T, e_c)) << (compression ? "compression" : "extension") << " |H| " << norm(H);
    // Not stationary when looser than critical, nor at another stress ratio: the check can fail.
    EXPECT_GT(norm(m.stress_rate(T, D, e_c + 0.02)), 1e-3 * scale(m, T, e_c));
    EXPECT_GT(norm(m.stress_rate(-diag(compression ? 1.05 * ratio : 0.95 * ratio, 1, 1) * 200.0, D, e_c)),
              1e-3 * scale(m, T, e_c));
  }
}

TEST(Hypoplasticity, IsotropicCompressionFromTheLoosestStateStaysOnIt) {
  // f_b is what makes e_i(p) = e_i0 exp(-(3p/h_s)^n) (Bauer) the isotropic compression curve of the
  // loosest state: from e = e_i(p0) the test must follow it. With the intergranular strain fully
  // mobilised in that direction the law is hypoplasticity itself, so both variants must.
  for (const bool igs : {false, true}) {
    const Hypoplasticity m(hostun(igs));
    const Tensor T0 = -10.0 * Tensor::Identity();
    const double e0 = m.limit_void_ratio(1.09, T0);
    element::IntegrationSettings s;
    s.tolerance = 1e-10;
    const element::LabTest t = element::isotropic_test(e0, 10, {element::StressTarget{1000}, element::StressTarget{5000}});
    const element::ElementResult r = element::run_element_test(m, t.initial, t.phases, s);
    ASSERT_TRUE(r.ok()) << r.failure;
    double worst = 0;
    for (const auto& st : r.states) worst = std::max(worst, std::abs(st.void_ratio - m.limit_void_ratio(1.09, st.stress)));
    std::printf("intergranular strain %d: |e - e_i(p)| at most %.2e over %zu states to 5000 kPa (e from %.4f to %.4f)\n",
                igs, worst, r.states.size(), e0, r.states.back().void_ratio);
    EXPECT_LT(worst, 1e-8);
    EXPECT_LT(r.states.back().void_ratio, e0 - 0.05);  // it did compress
  }
}

TEST(Hypoplasticity, DrainedTriaxialTendsToTheCriticalState) {
  // At large strain both a dense and a loose sample reach sigma1/sigma3 of phi_c and e = e_c(p).
  const Hypoplasticity m(hostun(false));
  const double s = std::sin(31.0 * kPi / 180), ratio = (1 + s) / (1 - s);
  for (const double e0 : {0.65, 0.9}) {
    const element::LabTest t = element::triaxial_test(e0, 100, 0.9);
    const element::ElementResult r = element::run_element_test(m, t.initial, t.phases);
    ASSERT_TRUE(r.ok()) << r.failure;
    const element::ElementState& end = r.states.back();
    const double got = end.stress(0, 0) / end.stress(2, 2), e_c = *m.critical_void_ratio(end.stress);
    std::printf("e0 = %.2f: sigma1/sigma3 %.5f (critical %.5f), e - e_c %.2e\n", e0, got, ratio, end.void_ratio - e_c);
    EXPECT_NEAR(got, ratio, 2e-3 * ratio) << e0;
    EXPECT_NEAR(end.void_ratio, e_c, 2e-3) << e0;
  }
}

TEST(Hypoplasticity, CyclicShearingDensifiesTowardsButNeverBelowTheDensestState) {
  // e_d(p) is the lower bound of hypoplasticity's void ratio, approached under cyclic shearing of
  // small amplitude: drained cycles of q between +-20 kPa at 100 kPa make a medium-dense sample denser
  // every cycle, never below e_d.
  const Hypoplasticity m(hostun(false));
  const element::LabTest t = element::triaxial_program_test(
      0.75, 100, element::repeat({element::StressTarget{20}, element::StressTarget{-20}}, 30), true);
  const element::ElementResult r = element::run_element_test(m, t.initial, t.phases);
  ASSERT_TRUE(r.ok()) << r.failure;
  std::vector<double> at_cycle_end;
  double closest = 1e9;
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    const auto& st = r.states[i];
    const double e_d = m.limit_void_ratio(0.61, st.stress);
    closest = std::min(closest, st.void_ratio - e_d);
    const bool end_of_phase = i + 1 == r.states.size() || r.states[i + 1].phase != st.phase;
    if (end_of_phase && st.phase % 2 == 1) at_cycle_end.push_back(st.void_ratio);
  }
  ASSERT_EQ(at_cycle_end.size(), 30u);
  for (std::size_t c = 1; c < at_cycle_end.size(); ++c) EXPECT_LT(at_cycle_end[c], at_cycle_end[c - 1]) << c;
  std::printf("e after cycles 1, 10, 30: %.5f %.5f %.5f; closest to e_d: %.5f\n", at_cycle_end[0], at_cycle_end[9],
              at_cycle_end[29], closest);
  EXPECT_GT(closest, 0.0);
}

TEST(Hypoplasticity, ResponseEnvelopeIsAnEllipseCentredOnN) {
  // L:D + N|D| on the unit circle of the Rendulic plane: opposite responses average to N (for every
  // direction) and R - N is a linear image of the circle. Barodesy is not of this form: the same
  // check must fail there.
  const Hypoplasticity m(hostun(false));
  element::ElementState state;
  state.stress = -diag(250, 100, 100);
  state.void_ratio = 0.75;
  const auto envelope = element::response_envelope(m, state, 72);
  const Tensor N = m.parts(state.stress, state.void_ratio).N;
  double centre = 0, fit = 0, size = 0;
  // R(a) - N = A (cos a, sin a) with A fitted from a = 0 and a = 90°.
  const Tensor A0 = envelope[0].response - N, A1 = envelope[18].response - N;
  for (std::size_t k = 0; k < 36; ++k) {
    centre = std::max(centre, norm(0.5 * (envelope[k].response + envelope[k + 36].response) - N));
    size = std::max(size, norm(envelope[k].response));
  }
  for (const auto& p : envelope) fit = std::max(fit, norm(p.response - N - std::cos(p.angle) * A0 - std::sin(p.angle) * A1));
  std::printf("ellipse: centre off N by %.1e, fit residual %.1e of the largest response\n", centre / size, fit / size);
  EXPECT_LT(centre, 1e-12 * size);
  EXPECT_LT(fit, 1e-12 * size);
  // Barodesy's envelope is not centrally symmetric.
  const Barodesy b(BarodesyParameters::hostun());
  const auto other = element::response_envelope(b, state, 72);
  double spread = 0, other_size = 0;
  for (std::size_t k = 0; k < 36; ++k) {
    const Tensor mid = 0.5 * (other[k].response + other[k + 36].response);
    spread = std::max(spread, norm(mid - 0.5 * (other[0].response + other[36].response)));
    other_size = std::max(other_size, norm(other[k].response));
  }
  std::printf("barodesy: midpoints of opposite responses spread by %.2f of the largest\n", spread / other_size);
  EXPECT_GT(spread, 1e-2 * other_size);
  // With the intergranular strain at zero the envelope is m_R L:D: an ellipse centred on the origin.
  const Hypoplasticity igs(hostun(true));
  element::ElementState fresh = state;
  fresh.state.assign(6, 0.0);
  const auto stiff = element::response_envelope(igs, fresh, 72);
  for (std::size_t k = 0; k < 36; ++k) EXPECT_LT(norm(stiff[k].response + stiff[k + 36].response), 1e-12 * size);
}

TEST(Hypoplasticity, RatesAreHomogeneousOfDegreeOneInStretching) {
  const Hypoplasticity m(hostun(true));
  const Tensor T = -150.0 * Tensor::Identity() + 30.0 * random_symmetric(3);
  const Tensor D = random_symmetric(4);
  for (const Tensor& delta : {Tensor(Tensor::Zero()), Tensor(0.6e-4 * random_symmetric(5) / norm(random_symmetric(5))),
                              Tensor(1e-4 * D / norm(D)), Tensor(-1e-4 * D / norm(D))}) {
    const std::vector<double> q = components_of(delta);
    const PointState s{q};
    const Tensor H = m.stress_rate(T, D, 0.75, s);
    std::vector<double> r1(6), r2(6);
    m.state_rate(T, D, 0.75, s, r1);
    for (double lambda : {1e-6, 0.3, 1e4}) {
      EXPECT_LT(norm(m.stress_rate(T, lambda * D, 0.75, s) - lambda * H), 1e-13 * lambda * norm(H)) << lambda;
      m.state_rate(T, lambda * D, 0.75, s, r2);
      for (int k = 0; k < 6; ++k) EXPECT_NEAR(r2[k], lambda * r1[k], 1e-13 * lambda * norm(D));
    }
  }
}

TEST(Hypoplasticity, CurvesOfTheElementTestAreRateIndependent) {
  // Every prescribed rate times 1000: the same curves. Compared where the phases end (on their eps1
  // targets), at a tolerance of 1e-11 so that the steps' own errors (which may differ where one run
  // rejects a step the other accepts) stay far below the comparison's 1e-8.
  const Hypoplasticity m(hostun(true));
  element::LabTest slow = element::triaxial_program_test(0.7, 100, {element::StrainTarget{0.01}, element::StrainTarget{0.005}},
                                                         true),
                   fast = slow;
  for (auto& p : fast.phases)
    for (auto& c : p.control) c.value *= 1000;
  element::IntegrationSettings s;
  s.tolerance = 1e-11;
  const element::ElementResult a = element::run_element_test(m, slow.initial, slow.phases, s),
                               b = element::run_element_test(m, fast.initial, fast.phases, s);
  ASSERT_TRUE(a.ok() && b.ok()) << a.failure << b.failure;
  const auto end_of = [](const element::ElementResult& r, int phase) {
    element::ElementState last;
    for (const auto& st : r.states)
      if (st.phase == phase) last = st;
    return last;
  };
  for (const int phase : {0, 1}) {
    const auto x = end_of(a, phase), y = end_of(b, phase);
    EXPECT_NEAR(y.time * 1000, x.time, 1e-9 * x.time);
    EXPECT_LT(norm(y.stress - x.stress), 1e-8 * norm(x.stress)) << phase;
  }
}

TEST(Hypoplasticity, TangentIsTheDerivativeOfTheRate) {
  // Central differences of H in each independent component of D, for the law alone and on each branch
  // of the intergranular strain (D with d:D > 0 and < 0).
  for (const bool igs : {false, true}) {
    const Hypoplasticity m(hostun(igs));
    const Tensor T = -150.0 * Tensor::Identity() + 30.0 * random_symmetric(6);
    const Tensor D = random_symmetric(7);
    for (const double sense : {1.0, -1.0}) {
      const std::vector<double> q = igs ? components_of(sense * 0.7e-4 * D / norm(D)) : std::vector<double>{};
      const PointState s{q};
      const Jacobian6 J = m.stress_rate_tangent(T, D, 0.75, s);
      for (int k = 0; k < 6; ++k) {
        const double h = 1e-6;
        const Tensor dD = unit_component(k) * h;
        const Sym6 fd = to_components(m.stress_rate(T, D + dD, 0.75, s) - m.stress_rate(T, D - dD, 0.75, s)) / (2 * h);
        EXPECT_LT((J.col(k) - fd).norm(), 1e-7 * J.norm()) << igs << " " << sense << " " << k;
      }
    }
  }
}

TEST(IntergranularStrain, StiffnessAtZeroAfterReversalAndAfterATurn) {
  // Niemunis & Herle (1997): at delta = 0 the stiffness is m_R L; fully mobilised (|delta| = R) along
  // d, a reversal (D = -d) sees m_R L, a 90° turn (D:d = 0) m_T L, and continued loading (D = d) the
  // hypoplastic L:D + N|D|.
  const Hypoplasticity m(hostun(true)), plain(hostun(false));
  const Tensor T = -diag(220, 100, 100);
  const double e = 0.75;
  const auto P = m.parts(T, e);
  const auto L = [&](const Tensor& D) { return from_components(P.L * to_components(D)); };
  const Tensor d = diag(-1, 0.5, 0.5) / std::sqrt(1.5);
  const Tensor turn = Tensor(Tensor::Zero()) + (unit_component(3) / std::sqrt(2.0));  // shear: d:turn = 0
  ASSERT_NEAR(double_contraction(d, turn), 0.0, 1e-15);
  const std::vector<double> zero(6, 0.0), mobilised = components_of(1e-4 * d);
  const double size = norm(L(d));
  EXPECT_LT(norm(m.stress_rate(T, d, e, {zero}) - 5.0 * L(d)), 1e-12 * size);
  EXPECT_LT(norm(m.stress_rate(T, -d, e, {mobilised}) - 5.0 * L(-d)), 1e-12 * size);
  EXPECT_LT(norm(m.stress_rate(T, turn, e, {mobilised}) - 2.0 * L(turn)), 1e-12 * size);
  EXPECT_LT(norm(m.stress_rate(T, d, e, {mobilised}) - plain.stress_rate(T, d, e)), 1e-12 * size);
}

TEST(IntergranularStrain, StiffnessRecoversTheHypoplasticOneAfterAReversal) {
  // After a reversal the response is m_R times stiffer and falls back to hypoplasticity's as delta
  // swings over to the new direction: measured along the unloading path (the strain after the
  // reversal in units of R), the ratio of the stiffnesses along the path's direction rises towards m_R
  // while delta shrinks and falls back to 1 as it grows in the new direction.
  const Hypoplasticity m(hostun(true)), plain(hostun(false));
  // Oedometric: the stretching keeps its direction on each branch, so delta can align with it exactly.
  const element::LabTest t =
      element::oedometer_test(0.7, 100, 1.0, {element::StrainTarget{0.002}, element::StrainTarget{0.002 - 40e-4}});
  element::IntegrationSettings s;
  s.output_interval = 1e-5;
  const element::ElementResult r = element::run_element_test(m, t.initial, t.phases, s);
  ASSERT_TRUE(r.ok()) << r.failure;
  std::vector<std::pair<double, double>> ratio;  // (strain since the reversal / R, stiffness ratio)
  for (std::size_t i = 1; i < r.states.size(); ++i) {
    const auto& st = r.states[i];
    if (st.phase != 1 || r.states[i - 1].phase != 1) continue;
    const Tensor D = st.log_strain - r.states[i - 1].log_strain;  // the path's own direction there
    const double since = (0.002 - element::observe(st).eps1) / 1e-4;
    const double k_igs = double_contraction(m.stress_rate(st.stress, D, st.void_ratio, {st.state}), D);
    const double k_plain = double_contraction(plain.stress_rate(st.stress, D, st.void_ratio), D);
    ratio.emplace_back(since, k_igs / k_plain);
  }
  ASSERT_GT(ratio.size(), 100u);
  const auto at = [&](double x) {
    for (const auto& [since, value] : ratio)
      if (since >= x) return value;
    return ratio.back().second;
  };
  std::printf("stiffness ratio after the reversal at 0.1 R, 1 R, 5 R, 20 R, 40 R: %.3f %.3f %.3f %.4f %.5f\n", at(0.1),
              at(1), at(5), at(20), at(39.9));
  // While delta shrinks (d:D < 0) the stiffness rises towards m_R L at delta = 0; once delta grows in
  // the new direction it falls, monotonically, to the hypoplastic one.
  std::size_t peak = 0;
  for (std::size_t k = 0; k < ratio.size(); ++k)
    if (ratio[k].second > ratio[peak].second) peak = k;
  EXPECT_GT(at(0.1), 3.0);
  EXPECT_LT(ratio[peak].first, 3.0);  // delta passes 0 within a few R of strain after the reversal
  for (std::size_t k = peak + 1; k < ratio.size(); ++k)
    EXPECT_LE(ratio[k].second, ratio[k - 1].second * (1 + 1e-9)) << ratio[k].first;
  EXPECT_NEAR(at(39.9), 1.0, 1e-3);
}

TEST(IntergranularStrain, SmallStrainShearModulusIsMrTimesTheHypoelasticOne) {
  // Simple shear from delta = 0 at an isotropic state: at gamma -> 0 the secant shear modulus tau /
  // gamma is m_R times that of L (1.5 f_b f_e at an isotropic stress, L = 3 f_b f_e (F² I + a²/9 I x I)
  // with F = 1), and it degrades as the intergranular strain is mobilised.
  HypoplasticityParameters p = hostun(true);
  p.initial_intergranular_strain = "zero";
  const Hypoplasticity m(p);
  const Tensor T = -100.0 * Tensor::Identity();
  const double G_L = m.parts(T, 0.75).L(3, 3) / 2.0;  // component 12 moves D12 = D21 = 1: dT12 = 2 G
  const element::LabTest t = element::simple_shear_test(0.75, 100, 1.0, {element::StrainTarget{2e-3}}, false);
  element::IntegrationSettings s;
  s.tolerance = 1e-10;
  const element::ElementResult r = element::run_element_test(m, t.initial, t.phases, s);
  ASSERT_TRUE(r.ok()) << r.failure;
  const auto secant = [&](double gamma) {
    for (const auto& st : r.states) {
      const auto o = element::observe(st);
      if (o.gamma >= gamma) return o.tau / o.gamma;
    }
    return 0.0;
  };
  const double G0 = secant(1e-7);
  std::printf("G_L %.1f kPa, G(1e-7) %.1f = %.4f m_R G_L, G(1e-4)/G0 %.3f, G(1e-3)/G0 %.3f\n", G_L, G0, G0 / (5 * G_L),
              secant(1e-4) / G0, secant(1e-3) / G0);
  // 1e-3: the secant at gamma = 1e-7 = R/1000 is already degraded by about that much.
  EXPECT_NEAR(G0 / (5.0 * G_L), 1.0, 1e-3);
  double last = G0;
  for (const double gamma : {1e-6, 1e-5, 1e-4, 3e-4, 1e-3, 2e-3}) {
    EXPECT_LT(secant(gamma), last) << gamma;
    last = secant(gamma);
  }
  EXPECT_LT(secant(1e-3), 0.9 * secant(1e-4));
}

TEST(IntergranularStrain, SubsteppedAdvanceStaysWithinRAndMatchesFineSteps) {
  // A scheme's step of 2e-4 strain is twice R: one Euler step would leave |delta| = R far behind.
  const Hypoplasticity m(hostun(true));
  const Tensor T = -100.0 * Tensor::Identity(), D = diag(-1, 0.4, 0.4) + 0.3 * random_symmetric(8);
  const double dt = 2e-4 / norm(D);
  const std::vector<double> q = components_of(1e-4 * diag(1, 1, 1) / std::sqrt(3.0));  // a reversal
  std::vector<double> next(6);
  m.advance_state(T, D, Tensor::Zero(), 0.7, {q, dt}, next);
  std::vector<double> fine = q, f(6);
  for (int k = 0; k < 100000; ++k) {
    m.state_rate(T, D, 0.7, {fine}, f);
    for (int j = 0; j < 6; ++j) fine[j] += dt / 100000 * f[j];
  }
  Sym6 a, b;
  for (int j = 0; j < 6; ++j) a[j] = next[j], b[j] = fine[j];
  std::printf("|delta| / R %.12f, difference to 1e5 Euler steps %.2e R\n", norm(from_components(a)) / 1e-4,
              norm(from_components(a) - from_components(b)) / 1e-4);
  EXPECT_LE(norm(from_components(a)), 1e-4 * (1 + 1e-12));
  EXPECT_LT(norm(from_components(a) - from_components(b)), 2e-2 * 1e-4);  // first order in the substep R/20
}

TEST(Hypoplasticity, AdmitsOnlyStatesBetweenTheLimitVoidRatiosAndWithoutTension) {
  const Hypoplasticity m(hostun(true));
  const Tensor T = -100.0 * Tensor::Identity();
  const std::vector<double> q(6, 0.0);
  const double e_d = m.limit_void_ratio(0.61, T), e_i = m.limit_void_ratio(1.09, T);
  EXPECT_FALSE(m.inadmissible(T, 0.5 * (e_d + e_i), q));
  EXPECT_EQ(m.inadmissible(T, e_d - 0.01, q)->key(), "e");
  EXPECT_EQ(m.inadmissible(T, e_i + 0.01, q)->key(), "e");
  EXPECT_EQ(m.inadmissible(diag(-100, -100, 5), 0.8, q)->key(), "stress");
  EXPECT_EQ(m.inadmissible(T, 0.8, components_of(2e-4 * Tensor::Identity()))->key(), "intergranular_strain");
}

TEST(Hypoplasticity, RejectsParametersNamingThem) {
  const auto key_of = [](auto change) {
    HypoplasticityParameters p = HypoplasticityParameters::hostun();
    change(p);
    try {
      Hypoplasticity m(p);
    } catch (const MaterialError& e) {
      return e.key();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(key_of([](auto& p) { p.phi_c = 95; }), "phi_c");
  EXPECT_EQ(key_of([](auto& p) { p.n = 1.2; }), "n");
  EXPECT_EQ(key_of([](auto& p) { p.e_c0 = 0.5; }), "e_c0");
  EXPECT_EQ(key_of([](auto& p) { p.e_i0 = 0.9; }), "e_i0");
  EXPECT_EQ(key_of([](auto& p) { p.h_s = -1; }), "h_s");
  EXPECT_EQ(key_of([](auto& p) { p.m_R = 1.5; }), "m_R");
  EXPECT_EQ(key_of([](auto& p) { p.R = 0; }), "R");
  EXPECT_EQ(key_of([](auto& p) { p.initial_intergranular_strain = "full"; }), "initial_intergranular_strain");
  EXPECT_EQ(key_of([](auto&) {}), "accepted");
}

}  // namespace
}  // namespace mfsoil
