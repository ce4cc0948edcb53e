// SPARC's step on its own, driven by a minimal loop (neighbours, stencils, step, move): the homogeneous
// oedometric test must follow the element test, and its error must fall at first order in dt.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "../sanitizer_scale.hpp"
#include "cloud/generators.hpp"
#include "cloud/neighbour_search.hpp"
#include "element/element_test.hpp"
#include "element/lab_tests.hpp"
#include "material/material.hpp"
#include "sparc/sparc.hpp"
#include "wmls/stencil.hpp"

namespace {

using namespace mfsoil;

constexpr double kHeight = 0.1;

// A uniform sample at isotropic stress sigma0 (kPa) and void ratio e0, already moving with the
// homogeneous field of the plate velocity (so that no start-up transient of inertia enters).
cloud::PointCloud oedometer_sample(double spacing, double jitter, double e0, double sigma0, double plate_velocity) {
  cloud::CuboidSpec spec;
  spec.height = spec.width_y = spec.width_z = kHeight;
  spec.spacing = spacing;
  spec.jitter = jitter;
  spec.smoothing_ratio = 2.2;
  cloud::PointCloud c = cloud::make_cuboid(spec);
  for (std::size_t i = 0; i < c.size(); ++i) {
    c.stress[i] = -sigma0 * Tensor::Identity();
    c.void_ratio[i] = e0;
    c.density[i] = 2.65 / (1.0 + e0);
    c.velocity[i] = Vector3(plate_velocity * c.position[i][0] / kHeight, 0, 0);
  }
  return c;
}

struct Sampled {
  std::vector<double> eps1, sigma1;  // compression positive, from the mean top-plate stress
  double worst_point_spread = 0;     // largest |T11_i - mean T11| / |mean T11| over points and steps
};

// Compresses (plate_velocity < 0) for `steps` steps of dt on the cloud's own configuration.
Sampled run(cloud::PointCloud& c, const Material& m, double plate_velocity, double dt, int steps) {
  sparc::Sparc scheme(m);
  scenario::BoundaryConditions bc;
  bc.plate_velocity = plate_velocity;
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2),
                               {wmls::DifferentialOperator::first(0), wmls::DifferentialOperator::first(1),
                                wmls::DifferentialOperator::first(2)});
  cloud::NeighbourSearch search(c.position);
  Sampled out;
  double height = kHeight;
  for (int n = 0; n < steps; ++n) {
    search.rebuild();
    scenario::Discretisation ops;
    std::vector<double> h = c.smoothing_length;
    ops.stencils = cloud::build_all_stencils(search, c.position, h, builder);
    scheme.step(c, ops, bc, dt);
    for (std::size_t i = 0; i < c.size(); ++i) c.position[i] += dt * c.velocity[i];
    height += dt * plate_velocity;
    double sum = 0;
    int count = 0;
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c.tag[i] == cloud::BoundaryTag::top_plate) {
        sum += c.stress[i](0, 0);
        ++count;
      }
    const double t11 = sum / count;
    for (std::size_t i = 0; i < c.size(); ++i)
      out.worst_point_spread = std::max(out.worst_point_spread, std::abs(c.stress[i](0, 0) - t11) / std::abs(t11));
    out.eps1.push_back(1.0 - height / kHeight);
    out.sigma1.push_back(-t11);
  }
  return out;
}

// sigma1(eps1) of the element test, sampled finely enough that linear interpolation errs by < 1e-7.
struct Reference {
  std::vector<double> eps1, sigma1;
  Reference(const Material& m, double e0, double sigma0, double eps1_max) {
    element::IntegrationSettings s;
    s.tolerance = 1e-10;
    s.output_interval = 1e-5;
    const auto test = element::oedometer_test(e0, sigma0, 1.0, {element::StrainTarget{eps1_max}});
    const auto r = element::run_element_test(m, test.initial, test.phases, s);
    for (const auto& st : r.states) {
      const auto row = element::observe(st);
      eps1.push_back(row.eps1);
      sigma1.push_back(row.sigma[0]);
    }
  }
  double at(double e) const {
    const auto it = std::upper_bound(eps1.begin(), eps1.end(), e);
    const auto k = static_cast<std::size_t>(std::clamp<long>(it - eps1.begin(), 1, static_cast<long>(eps1.size()) - 1));
    const double w = (e - eps1[k - 1]) / (eps1[k] - eps1[k - 1]);
    return (1 - w) * sigma1[k - 1] + w * sigma1[k];
  }
};

double worst_relative_error(const Sampled& s, const Reference& ref) {
  double worst = 0;
  for (std::size_t n = 0; n < s.eps1.size(); ++n)
    worst = std::max(worst, std::abs(s.sigma1[n] - ref.at(s.eps1[n])) / ref.at(s.eps1[n]));
  return worst;
}

// The plates and walls impose a homogeneous field; SPARC must keep it (every point alike, to Newton's
// tolerance) and follow the element test to first order in the strain increment per step.
TEST(SparcOedometer, HomogeneousLoadingFollowsTheElementTestAtFirstOrderInDt) {
  const auto m = make_material("hostun");
  const double e0 = 0.8, sigma0 = 10.0, v = -1e-4, eps_end = 0.012;
  const Reference ref(*m, e0, sigma0, eps_end + 0.001);
  std::vector<double> errors;
  for (const int steps : {12, 24, 48}) {
    auto c = oedometer_sample(0.025, 0.0, e0, sigma0, v);
    const double dt = eps_end * kHeight / (-v) / steps;
    const Sampled s = run(c, *m, v, dt, steps);
    EXPECT_LT(s.worst_point_spread, 1e-7) << steps << " steps";
    errors.push_back(worst_relative_error(s, ref));
    std::printf("%d steps: worst sigma1 error %.3e, spread %.3e\n", steps, errors.back(), s.worst_point_spread);
  }
  // Explicit stress update: error ~ C dt. Each halving must cut it by 2 within 15 % (the pre-asymptotic
  // part of a first-order method on a smooth solution).
  for (std::size_t k = 1; k < errors.size(); ++k) {
    const double ratio = errors[k - 1] / errors[k];
    EXPECT_GT(ratio, 1.7) << "errors " << errors[k - 1] << " -> " << errors[k];
    EXPECT_LT(ratio, 2.3) << "errors " << errors[k - 1] << " -> " << errors[k];
  }
  // The first-order constant: about 80 x the strain increment per step at this stress level (7.4 % at
  // 1e-3, measured); the finest run (2.5e-4 per step) must stay below 2.5 %.
  EXPECT_LT(errors.back(), 0.025);
}

}  // namespace

namespace {

// The triaxial cylinder (0.1 m x 0.1 m) at isotropic stress sigma_c, moving with the homogeneous field of
// the plate velocity, the lateral part from the element test's initial lateral stretching ratio.
cloud::PointCloud triaxial_sample(double spacing, double e0, double sigma_c, double plate_velocity, double lateral) {
  cloud::CylinderSpec spec;
  spec.height = spec.diameter = kHeight;
  spec.spacing = spacing;
  spec.smoothing_ratio = 2.2;
  cloud::PointCloud c = cloud::make_cylinder(spec);
  const double d1 = plate_velocity / kHeight;
  for (std::size_t i = 0; i < c.size(); ++i) {
    c.stress[i] = -sigma_c * Tensor::Identity();
    c.void_ratio[i] = e0;
    c.density[i] = 2.65 / (1.0 + e0);
    const Vector3& x = c.position[i];
    c.velocity[i] = Vector3(d1 * x[0], lateral * d1 * x[1], lateral * d1 * x[2]);
  }
  return c;
}

struct TriaxialCurve {
  std::vector<double> eps1, q, eps_v;
  double worst_point_spread = 0;  // of T11 among all points, relative
  double newton_per_step = 0;
};

TriaxialCurve run_triaxial(cloud::PointCloud& c, const Material& m, double sigma_c, double plate_velocity, double dt,
                           int steps, scenario::Plates plates) {
  sparc::Sparc scheme(m);
  scenario::BoundaryConditions bc;
  bc.plate_velocity = plate_velocity;
  bc.confining_pressure = sigma_c;
  bc.plates = plates;
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2),
                               {wmls::DifferentialOperator::first(0), wmls::DifferentialOperator::first(1),
                                wmls::DifferentialOperator::first(2)});
  cloud::NeighbourSearch search(c.position);
  TriaxialCurve out;
  double height = kHeight;
  int newton = 0;
  const double v0 = M_PI * 0.25 * kHeight * kHeight * kHeight;
  for (int n = 0; n < steps; ++n) {
    search.rebuild();
    scenario::Discretisation ops;
    std::vector<double> h = c.smoothing_length;
    ops.stencils = cloud::build_all_stencils(search, c.position, h, builder);
    newton += scheme.step(c, ops, bc, dt).iterations;
    for (std::size_t i = 0; i < c.size(); ++i) c.position[i] += dt * c.velocity[i];
    height += dt * plate_velocity;
    // A homogeneous sample stays a cylinder: the membrane normal stays radial.
    double sum = 0, radius = 0;
    int count = 0, rim = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Vector3 radial = Vector3(0, c.position[i][1], c.position[i][2]).normalized();
      if (c.tag[i] == cloud::BoundaryTag::membrane) c.normal[i] = radial;
      if (c.surfaces[i] & cloud::surface::membrane) {
        if (c.tag[i] != cloud::BoundaryTag::membrane) c.secondary_normal[i] = radial;
        radius += std::hypot(c.position[i][1], c.position[i][2]);
        ++rim;
      }
      if (c.tag[i] == cloud::BoundaryTag::top_plate) {
        sum += c.stress[i](0, 0);
        ++count;
      }
    }
    radius /= rim;
    const double t11 = sum / count;
    for (std::size_t i = 0; i < c.size(); ++i)
      out.worst_point_spread = std::max(out.worst_point_spread, std::abs(c.stress[i](0, 0) - t11) / std::abs(t11));
    out.eps1.push_back(1.0 - height / kHeight);
    out.q.push_back(-t11 - sigma_c);
    out.eps_v.push_back(1.0 - M_PI * radius * radius * height / v0);
  }
  out.newton_per_step = static_cast<double>(newton) / steps;
  return out;
}

// The first step of a run starts from rest (v^n = 0) and Newton from the homogeneous sample's velocity,
// lateral expansion included (scenario::step_start): no more iterations than a later step, which starts
// from the step before's velocity. From the plate's axial velocity alone it took 3 against 2 (the
// membrane rows out of balance), from v = 0 five.
TEST(SparcTriaxial, TheFirstStepFromRestTakesNoMoreNewtonIterationsThanALaterOne) {
  const auto m = make_material("hostun");
  const double v = -1e-4, dt = 0.2;
  auto c = triaxial_sample(0.025, 0.67, 100.0, v, 0.0);
  for (Vector3& vi : c.velocity) vi.setZero();
  sparc::Sparc scheme(*m);
  scenario::BoundaryConditions bc;
  bc.plate_velocity = v;
  bc.confining_pressure = 100.0;
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2),
                               {wmls::DifferentialOperator::first(0), wmls::DifferentialOperator::first(1),
                                wmls::DifferentialOperator::first(2)});
  cloud::NeighbourSearch search(c.position);
  std::vector<int> newton;
  for (int n = 0; n < 3; ++n) {
    search.rebuild();
    scenario::Discretisation ops;
    std::vector<double> h = c.smoothing_length;
    ops.stencils = cloud::build_all_stencils(search, c.position, h, builder);
    newton.push_back(scheme.step(c, ops, bc, dt).iterations);
    for (std::size_t i = 0; i < c.size(); ++i) c.position[i] += dt * c.velocity[i];
  }
  std::printf("%zu points: Newton iterations of steps 1-3: %d %d %d\n", c.size(), newton[0], newton[1], newton[2]);
  EXPECT_LE(newton[0], newton[1]);
  EXPECT_LE(newton[0], newton[2]);
}

TEST(SparcTriaxial, SmoothPlatesStayHomogeneousAndFollowTheDrainedElementTest) {
  const auto m = make_material("hostun");
  const double e0 = 0.67, sigma_c = 100.0, v = -1e-4, eps_end = 0.01;
  element::IntegrationSettings s;
  s.tolerance = 1e-10;
  s.output_interval = 1e-5;
  const auto test = element::triaxial_test(e0, sigma_c, eps_end + 0.002);
  const auto r = element::run_element_test(*m, test.initial, test.phases, s);
  std::vector<double> ref_eps1, ref_q, ref_epsv;
  for (const auto& st : r.states) {
    const auto row = element::observe(st);
    ref_eps1.push_back(row.eps1);
    ref_q.push_back(row.q);
    ref_epsv.push_back(row.eps_v);
  }
  // The lateral stretching of the first element step gives the initial velocity field.
  const double lateral = (r.states[1].log_strain(1, 1) - r.states[0].log_strain(1, 1)) /
                         (r.states[1].log_strain(0, 0) - r.states[0].log_strain(0, 0));
  auto c = triaxial_sample(0.025, e0, sigma_c, v, lateral);
  // Under the sanitizers twice the step: q 1.21 % off, eps_v 6.1e-5, spread 4.3e-10 (measured).
  const int steps = test::plain_or_sanitize(100, 50);
  const double dt = eps_end * kHeight / (-v) / steps;
  const auto curve = run_triaxial(c, *m, sigma_c, v, dt, steps, scenario::Plates::smooth);
  double worst_q = 0, worst_epsv = 0;
  for (std::size_t n = 0; n < curve.eps1.size(); ++n) {
    const auto it = std::upper_bound(ref_eps1.begin(), ref_eps1.end(), curve.eps1[n]);
    const auto k = static_cast<std::size_t>(it - ref_eps1.begin());
    const double w = (curve.eps1[n] - ref_eps1[k - 1]) / (ref_eps1[k] - ref_eps1[k - 1]);
    const double q = (1 - w) * ref_q[k - 1] + w * ref_q[k], epsv = (1 - w) * ref_epsv[k - 1] + w * ref_epsv[k];
    worst_q = std::max(worst_q, std::abs(curve.q[n] - q) / q);
    worst_epsv = std::max(worst_epsv, std::abs(curve.eps_v[n] - epsv));
  }
  std::printf("triaxial: worst q error %.3e, eps_v error %.3e, spread %.3e, final q %.2f kPa, %.2f Newton/step\n",
              worst_q, worst_epsv, curve.worst_point_spread, curve.q.back(), curve.newton_per_step);
  EXPECT_LT(curve.worst_point_spread, 1e-8);
  EXPECT_LT(worst_q, 0.02);
  EXPECT_LT(worst_epsv, 1e-3);
}

}  // namespace

namespace {

TEST(SparcTriaxial, RoughPlatesMakeTheSampleBulge) {
  const auto m = make_material("hostun");
  const double sigma_c = 100.0, v = -1e-4;
  auto c = triaxial_sample(0.025, 0.67, sigma_c, v, -0.3);
  const int steps = 40;
  const double dt = 0.02 * kHeight / (-v) / steps;
  const auto curve = run_triaxial(c, *m, sigma_c, v, dt, steps, scenario::Plates::rough);
  std::printf("rough: %.2f Newton iterations per step\n", curve.newton_per_step);
  double r_mid = 0, r_end = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!(c.surfaces[i] & cloud::surface::membrane)) continue;
    const double r = std::hypot(c.position[i][1], c.position[i][2]);
    if (c.surfaces[i] & cloud::surface::plates) r_end = std::max(r_end, r);
    if (std::abs(c.position[i][0] - 0.5 * kHeight * 0.98) < 0.3 * 0.025) r_mid = std::max(r_mid, r);
  }
  std::printf("rough: mid radius %.6f, end radius %.6f\n", r_mid, r_end);
  EXPECT_NEAR(r_end, 0.05, 1e-12);  // no slip: the rim stays where it was
  EXPECT_GT(r_mid, r_end * 1.001);
}

}  // namespace

namespace {

// Inertia is the only way the time scale enters (barodesy is rate independent): with rho v_p^2 /
// (strain per step x sigma) ~ 1e-9 it must not show. Halving the plate velocity (and doubling dt, so
// the strain increments stay the same) changes q by less than 1e-6 relative, rough plates included,
// where the field is not homogeneous and inertia could matter.
TEST(SparcQuasiStatic, HalvingThePlateVelocityLeavesTheCurveUnchanged) {
  const auto m = make_material("hostun");
  const double sigma_c = 100.0, v = -1e-4;
  const int steps = 20;
  std::vector<double> q[2];
  for (int k = 0; k < 2; ++k) {
    const double vk = v / (1 + k);
    auto c = triaxial_sample(0.025, 0.67, sigma_c, vk, -0.3);
    const double dt = 0.005 * kHeight / (-vk) / steps;
    q[k] = run_triaxial(c, *m, sigma_c, vk, dt, steps, scenario::Plates::rough).q;
  }
  double worst = 0;
  for (int n = 0; n < steps; ++n) worst = std::max(worst, std::abs(q[0][n] - q[1][n]) / std::abs(q[1][n]));
  std::printf("quasi-static: largest relative change of q %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);
}

}  // namespace
