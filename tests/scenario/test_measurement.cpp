// What measure() reports on clouds moved analytically, where the answer is known: a homogeneous
// deformation, on which every measure agrees with it, and a barrel between fixed plate rims (the shape
// rough plates give), on which the volume by mass balance and by the boundary surface both stay within
// 1e-3 of the analytic volume strain while the membrane-slice estimate used before erred by 3.4e-3.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "io/config.hpp"
#include "scenario/measurement.hpp"
#include "scenario/scenario.hpp"

namespace mfsoil::scenario {
namespace {

// The 273-point cylinder of examples/triaxial.toml (7 layers), dense sand.
const char* const kTriaxial = R"(test = "triaxial"
[geometry]
spacing = 0.0167
[initial]
e0 = 0.67
[loading]
sigma_c = 100
eps1_max = 0.1
)";

struct Sample {
  Scenario scenario;
  Apparatus apparatus;
  cloud::PointCloud cloud;
  ReferenceSample reference;
  std::unique_ptr<Material> material;
};

Sample sample(const char* text) {
  Sample s;
  s.scenario = read_scenario(io::Config::parse(text, "test.toml"));
  s.apparatus = Apparatus::of(s.scenario);
  s.cloud = make_initial_cloud(s.scenario);
  assign_solid_volumes(s.cloud, s.apparatus);
  s.reference = ReferenceSample::of(s.cloud, s.apparatus);
  s.material = s.scenario.make_material();
  return s;
}

// Moves every point by x -> (x1 (1 - eps1), (1 + stretch(x1)) x2, (1 + stretch(x1)) x3) and gives it the
// void ratio of that motion's volume ratio J = (1 - eps1) (1 + stretch)^2 (1 + e) = J (1 + e0); every
// point carries the uniform stress -diag(s1, s3, s3).
template <class Stretch>
void deform(Sample& s, double eps1, Stretch stretch, double s1, double s3) {
  const double e0 = s.scenario.initial.e0;
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    Vector3& x = s.cloud.position[i];
    const double f = 1 + stretch(x[0]);
    x = Vector3(x[0] * (1 - eps1), x[1] * f, x[2] * f);
    s.cloud.void_ratio[i] = (1 - eps1) * f * f * (1 + e0) - 1;
    s.cloud.stress[i] = Vector3(-s1, -s3, -s3).asDiagonal();
  }
}

TEST(Measurement, AllMeasuresAgreeOnAHomogeneousDeformation) {
  Sample s = sample(kTriaxial);
  const double eps1 = 0.04, lateral = 0.025, s1 = 400, s3 = 100;
  deform(s, eps1, [&](double) { return lateral; }, s1, s3);
  const Measurement m = measure(s.cloud, s.apparatus, s.reference, *s.material);
  const double eps_v = 1 - (1 - eps1) * (1 + lateral) * (1 + lateral);
  EXPECT_NEAR(m.eps1, eps1, 1e-14);
  EXPECT_NEAR(m.eps_v, eps_v, 1e-14);
  EXPECT_NEAR(m.eps_v_geometry, eps_v, 1e-14);  // an affine map scales the polyhedron's volume by J exactly
  EXPECT_NEAR(m.sigma1, s1, 1e-11 * s1);
  EXPECT_NEAR(m.sigma1_mean, s1, 1e-11 * s1);
  EXPECT_NEAR(m.sigma1_virial, s1, 1e-11 * s1);  // the membrane stays a prism: its n1 is 0
  EXPECT_NEAR(m.sigma3, s3, 1e-11 * s3);
  EXPECT_NEAR(m.q, s1 - s3, 1e-11 * s1);
  // The plate force is the stress over the current plate, pi R^2 (1 + lateral)^2.
  const double radius = s.apparatus.radius0 * (1 + lateral);
  EXPECT_NEAR(m.plate_force, s1 * std::numbers::pi * radius * radius, 1e-11 * m.plate_force);
}

TEST(Measurement, TheOedometersVolumeStrainIsItsAxialStrain) {
  Sample s = sample(R"(test = "oedometer"
[geometry]
spacing = 0.025
jitter = 0.2
[initial]
e0 = 0.8
[loading]
program = [100]
)");
  deform(s, 0.03, [](double) { return 0.0; }, 200, 80);
  const Measurement m = measure(s.cloud, s.apparatus, s.reference, *s.material);
  EXPECT_NEAR(m.eps_v, 0.03, 1e-14);
  EXPECT_NEAR(m.eps_v_geometry, 0.03, 1e-14);
  EXPECT_NEAR(m.sigma1, 200, 1e-11 * 200);
  EXPECT_NEAR(m.sigma1_virial, 200, 1e-11 * 200);
  EXPECT_NEAR(m.sigma2, 80, 1e-11 * 80);
}

// r -> r (1 + a sin(pi x1 / H)): V / V0 = 1 + 4 a / pi + a^2 / 2. Both measures see the profile only at
// the 7 layers: the mass balance integrates J(x1) with the layers' volumes (the trapezoidal rule over 6
// intervals), the surface takes the chords between layers; either misses 2 a (2 / pi) (pi / 12)^2 / 3
// = 8.7e-4 of the volume (measured 8.8e-4 and 9.0e-4), within the 1e-3 asked of them. The slice
// estimate used before (6 slices of the membrane, the top rim in the last one) gave -0.03525 against
// the exact -0.03865: 3.4e-3 off.
TEST(Measurement, ABarrelBetweenFixedRimsHasItsAnalyticVolumeStrain) {
  Sample s = sample(kTriaxial);
  const double a = 0.03, h = s.apparatus.height0, s1 = 450, s3 = 100;
  deform(s, 0.0, [&](double x1) { return a * std::sin(std::numbers::pi * x1 / h); }, s1, s3);
  const Measurement m = measure(s.cloud, s.apparatus, s.reference, *s.material);
  const double eps_v = -(4 * a / std::numbers::pi + a * a / 2);
  std::printf("barrel a = %.2f: eps_v exact %.5f, mass balance %.5f, boundary surface %.5f; sigma1 %.2f, mean %.2f kPa\n", a,
              eps_v, m.eps_v, m.eps_v_geometry, m.sigma1, m.sigma1_mean);
  EXPECT_NEAR(m.eps_v, eps_v, 1e-3);
  EXPECT_NEAR(m.eps_v_geometry, eps_v, 1e-3);
  // The lab's area correction: the plate (unchanged: the rims are fixed) carries s1 over pi R^2, which
  // sigma1 spreads over the mean cross-section V / h; the field's mean is s1 itself.
  EXPECT_NEAR(m.sigma1, s1 / (1 - m.eps_v), 1e-11 * s1);
  EXPECT_NEAR(m.sigma1_mean, s1, 1e-11 * s1);
}

// The cell pressure all round (T = -sigma_c I) is in equilibrium with the membrane's condition on any
// shape, so the virial must give the plate's force whatever the barrel. On the triangulated surface
// M = int n1 x1 dA over the membrane is exactly V_T - h A_top (the divergence theorem of x1 e1 on the
// closed polyhedron, the bottom plate at x1 = 0), so F_virial = sigma_c A_top + sigma_c (V - V_T) / h to
// rounding: the force on the triangulated plate plus sigma_c (V - V_T) / h, which is that on the rest of
// the exact circle (V by mass balance is the exact cylinder's, V_T the inscribed polyhedron's). A membrane term of the wrong sign or size, or none, misses by sigma_c M / V, 4 % of sigma1.
TEST(Measurement, TheVirialOfTheCellPressureOnABarrelIsThePlateForce) {
  Sample s = sample(kTriaxial);
  const double a = 0.03, h = s.apparatus.height0, sc = s.apparatus.sigma_c;
  ASSERT_EQ(sc, 100);
  deform(s, 0.0, [&](double x1) { return a * std::sin(std::numbers::pi * x1 / h); }, sc, sc);
  const Measurement m = measure(s.cloud, s.apparatus, s.reference, *s.material);
  const double top_area = m.plate_force / (s.reference.plate_area_scale * sc);  // the plate's triangles
  const double virial_force = m.sigma1_virial * m.volume / m.height;
  EXPECT_NEAR(virial_force, sc * top_area + sc * (m.volume - m.surface_volume) / h, 1e-12 * virial_force);
  // And so, V_T being the inscribed polyhedron's, the force on the plate's exact area: sigma1.
  EXPECT_NEAR(m.sigma1_virial, m.sigma1, 2e-3 * sc);
  EXPECT_GT(std::abs(m.sigma1_mean - m.sigma1_virial), 0.03 * sc);  // the membrane term matters here
}

// A rubber membrane's load enters the virial's membrane term: a uniform pressure p_m on the membrane
// alone and the uniform stress -(sigma_c + p_m) I are in equilibrium with the plate force (sigma_c + p_m)
// times the plate's area, and the virial gives that force as with the cell pressure alone (within the two
// volumes' difference, to rounding); without the membrane's load it misses by 0.74 %. A tangential load along
// e1 of tau on the membrane's points adds tau int x1 dA to the moment (checked against the triangles).
TEST(Measurement, TheVirialTakesTheRubberMembranesLoad) {
  Sample s = sample(kTriaxial);
  const double a = 0.03, h = s.apparatus.height0, sc = s.apparatus.sigma_c, pm = 25;
  deform(s, 0.0, [&](double x1) { return a * std::sin(std::numbers::pi * x1 / h); }, sc + pm, sc + pm);
  MembraneLoad load;
  load.pressure.assign(s.cloud.size(), 0.0);
  load.traction.assign(s.cloud.size(), Vector3::Zero());
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    if (s.cloud.surfaces[i] & cloud::surface::membrane) load.pressure[i] = pm;
  const Measurement m = measure(s.cloud, s.apparatus, s.reference, *s.material, &load);
  const double top_area = m.plate_force / (s.reference.plate_area_scale * (sc + pm));
  const double virial_force = m.sigma1_virial * m.volume / m.height;
  EXPECT_NEAR(virial_force, (sc + pm) * (top_area + (m.volume - m.surface_volume) / h), 1e-12 * virial_force);
  const Measurement without = measure(s.cloud, s.apparatus, s.reference, *s.material);
  EXPECT_GT(std::abs(without.sigma1_virial - m.sigma1_virial), 0.005 * m.sigma1);
  // tau e1 at every membrane point: the moment grows by tau times int x1 dA over the membrane.
  double x1_area = 0;
  for (std::size_t k = 0; k < s.reference.surface.triangles.size(); ++k) {
    if (s.reference.surface.face[k] != cloud::surface::membrane) continue;
    const auto& t = s.reference.surface.triangles[k];
    const Vector3 &p0 = s.cloud.position[t[0]], &p1 = s.cloud.position[t[1]], &p2 = s.cloud.position[t[2]];
    x1_area += 0.5 * (p1 - p0).cross(p2 - p0).norm() * (p0[0] + p1[0] + p2[0]) / 3;
  }
  const double tau = 2;
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    if (s.cloud.surfaces[i] & cloud::surface::membrane) load.traction[i] = tau * Vector3::UnitX();
  const Measurement sheared = measure(s.cloud, s.apparatus, s.reference, *s.material, &load);
  EXPECT_NEAR((sheared.sigma1_virial - m.sigma1_virial) * m.volume, tau * x1_area, 1e-12 * tau * x1_area);
}

// With gravity the plate carries s1 and the stress grows downwards by rho g (h - x1), in equilibrium
// (the oedometer's frictionless walls take no t1): the self-weight term of the virial takes the weight
// out of the field's mean again. Exact to rounding on the cuboid lattice, whose point volumes are exact
// Voronoi cells (so sum V_i x1_i = V h / 2); the mean carries half the weight, rho g h / 2.
TEST(Measurement, TheVirialTakesTheSelfWeightOut) {
  Sample s = sample(R"(test = "oedometer"
[geometry]
spacing = 0.025
[initial]
e0 = 0.8
gravity = true
[loading]
program = [100]
)");
  ASSERT_GT(s.apparatus.gravity, 0);
  const double s1 = 400, s3 = 160, h = s.apparatus.height0, g = s.apparatus.gravity, rho = s.cloud.density[0];
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    s.cloud.stress[i] = Vector3(-(s1 + rho * g * (h - s.cloud.position[i][0])), -s3, -s3).asDiagonal();
  const Measurement m = measure(s.cloud, s.apparatus, s.reference, *s.material);
  EXPECT_NEAR(m.sigma1_virial, s1, 1e-12 * s1);
  EXPECT_NEAR(m.sigma1_mean, s1 + rho * g * h / 2, 1e-12 * s1);
  EXPECT_NEAR(m.sigma1, s1, 1e-12 * s1);
}

// sigma3 is the membrane's own radial stress: the rim points (plate and membrane at once) carry the
// plates' stress, which between rough plates is the interior's extended to the plate and not held to the
// cell pressure; on this cloud they are two of the membrane's seven layers.
TEST(Measurement, TheLateralStressIsTheMembranesNotTheRims) {
  Sample s = sample(kTriaxial);
  const double s1 = 450, s3 = 100;
  deform(s, 0.0, [](double) { return 0.0; }, s1, s3);
  int rims = 0;
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    if ((s.cloud.surfaces[i] & cloud::surface::membrane) && s.cloud.tag[i] != cloud::BoundaryTag::membrane) {
      s.cloud.stress[i] = Vector3(-s1, -1.3 * s3, -1.3 * s3).asDiagonal();
      ++rims;
    }
  ASSERT_GT(rims, 0);
  const Measurement m = measure(s.cloud, s.apparatus, s.reference, *s.material);
  EXPECT_NEAR(m.sigma3, s3, 1e-11 * s3);
  EXPECT_NEAR(m.sigma2, s3, 1e-11 * s3);
}

// ---- The barrel's layer profile ----

// The 273-point cylinder's membrane has 7 layers of 19 points (the rims among them), dx = 0.1 / 6 apart.
constexpr std::size_t kLayers = 7;

// r -> r (1 + a 4 s (1 - s)), s = x1 / h: a parabola in x1 through the rims, which stay at R0; its
// bulge is a R0 at mid-height (a layer). Its layers' radii lie on a quadratic, so the fit's residual is
// rounding: the zig-zag is 0 (1e-12 of the bulge allowed).
TEST(BarrelProfile, AParabolicBarrelHasNoZigZag) {
  Sample s = sample(kTriaxial);
  const double a = 0.03, h = s.apparatus.height0, r0 = s.apparatus.radius0;
  deform(s, 0.04, [&](double x1) { return a * 4 * (x1 / h) * (1 - x1 / h); }, 400, 100);
  const BarrelProfile b = barrel_profile(s.cloud);
  ASSERT_EQ(b.layers.size(), kLayers);
  for (const MembraneLayer& l : b.layers) EXPECT_EQ(l.points, 19);
  EXPECT_NEAR(b.layer_distance, h * (1 - 0.04) / 6, 1e-15);
  EXPECT_NEAR(b.bulge, a * r0, 1e-15);
  ASSERT_TRUE(b.zig_zag);
  EXPECT_LT(*b.zig_zag, 1e-12);
}

// The same barrel with the inner layers moved out and in by d = 0.01 R0 alternately (-d on layers 1, 3,
// 5; +d on 2, 4): the odd-even mode. About the least-squares quadratic over five equally spaced
// layers, the pattern (-1, 1, -1, 1, -1) d leaves the residuals (-0.23, 0.91, -1.37, 0.91, -0.23) d, the
// largest 48/35 d at mid-height; the bulge is the second layer's, (8/9 a + 0.01) R0. So the zig-zag is
// (48/35) 0.01 / (8/9 0.03 + 0.01) = 0.374, exactly (1e-9 for the rounding of the positions).
TEST(BarrelProfile, AnOddEvenModeOfTheLayersIsAZigZag) {
  Sample s = sample(kTriaxial);
  const double a = 0.03, d = 0.01, h = s.apparatus.height0, r0 = s.apparatus.radius0, dx = h / 6;
  deform(s, 0.0, [&](double x1) {
    const long layer = std::lround(x1 / dx);
    const double mode = layer == 0 || layer == 6 ? 0.0 : layer % 2 ? -d : d;
    return a * 4 * (x1 / h) * (1 - x1 / h) + mode;
  }, 400, 100);
  const BarrelProfile b = barrel_profile(s.cloud);
  ASSERT_EQ(b.layers.size(), kLayers);
  EXPECT_NEAR(b.residual, 48.0 / 35.0 * d * r0, 1e-9 * r0);
  EXPECT_NEAR(b.bulge, (8.0 / 9.0 * a + d) * r0, 1e-12 * r0);
  ASSERT_TRUE(b.zig_zag);
  EXPECT_NEAR(*b.zig_zag, (48.0 / 35.0 * d) / (8.0 / 9.0 * a + d), 1e-9);
}

// One membrane point of some inner layers moved along x1 (a layer that bends a little): on layers 1 and
// 2 by 0.2 dx towards each other, on layer 4 by 0.4 dx up, on the sample compressed by 5 %. Each still
// falls into its own layer, which keeps its 19 points. (The rule joins two points less than half a
// layer distance apart: two layers' points moved towards each other by 0.25 dx each would join.)
TEST(BarrelProfile, PointsMovedOffTheirLayerStayInIt) {
  Sample s = sample(kTriaxial);
  const double h = s.apparatus.height0, dx = h / 6;
  const double by_layer[kLayers] = {0, 0.2, -0.2, 0, 0.4, 0, 0};
  std::vector<bool> moved(kLayers, false);
  std::vector<double> shift(s.cloud.size(), 0.0);
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    const auto layer = static_cast<std::size_t>(std::lround(s.cloud.position[i][0] / dx));
    if (s.cloud.tag[i] != cloud::BoundaryTag::membrane || moved[layer]) continue;
    moved[layer] = true;
    shift[i] = by_layer[layer] * dx * (1 - 0.05);
  }
  deform(s, 0.05, [&](double x1) { return 0.03 * 4 * (x1 / h) * (1 - x1 / h); }, 400, 100);
  for (std::size_t i = 0; i < s.cloud.size(); ++i) s.cloud.position[i][0] += shift[i];
  const BarrelProfile b = barrel_profile(s.cloud);
  ASSERT_EQ(b.layers.size(), kLayers);
  for (const MembraneLayer& l : b.layers) EXPECT_EQ(l.points, 19);
}

// A straight membrane (the homogeneous deformation of smooth plates: every layer at 1.025 R0) has no
// bulge, and its zig-zag is not computed; a cloud without layers (jittered by 0.35 dx, blue noise) has
// no profile.
TEST(BarrelProfile, NoZigZagOfAStraightMembraneNorOfACloudWithoutLayers) {
  Sample s = sample(kTriaxial);
  deform(s, 0.04, [](double) { return 0.025; }, 400, 100);
  const BarrelProfile b = barrel_profile(s.cloud);
  ASSERT_EQ(b.layers.size(), kLayers);
  EXPECT_NEAR(b.bulge, 0, 1e-15);
  EXPECT_FALSE(b.zig_zag);
  for (const char* cloud : {"jitter = 0.35", "cloud = \"blue-noise\""}) {
    std::string text = kTriaxial;
    text.insert(text.find("[initial]"), std::string(cloud) + "\n");
    EXPECT_TRUE(barrel_profile(sample(text.c_str()).cloud).layers.empty()) << cloud;
  }
}

}  // namespace
}  // namespace mfsoil::scenario
