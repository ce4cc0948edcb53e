// What a laboratory measures on the sample, compression positive (the columns of curves.csv): the axial
// strain from the plate, the volume strain by mass balance and, as a check, from the boundary surface,
// the axial stress as the lab takes it (plate force over the area corrected for the volume) and as the
// field's mean, the lateral stresses, the void ratio. docs/scenarios.md, "Measurements", says how each
// is computed and when they differ.
#pragma once

#include <optional>
#include <vector>

#include "cloud/point_cloud.hpp"
#include "cloud/point_volumes.hpp"
#include "cloud/surface_mesh.hpp"
#include "material/material.hpp"
#include "scenario/apparatus.hpp"
#include "scenario/membrane.hpp"

namespace mfsoil::scenario {

// The scalar field of every point's solid volume V_s, m^3.
inline constexpr const char* kSolidVolume = "solid_volume";

// The initial sample's shape (the cuboid or the cylinder of the apparatus).
cloud::SampleShape sample_shape(const Apparatus& apparatus);

// V_s,i = V_i / (1 + e_i) on the initial cloud, V_i the point's share of the sample's volume
// (cloud::point_volumes, a discrete Voronoi partition): the field solid_volume. The grains do not change
// volume, so V_s stays fixed and V = sum V_s,i (1 + e_i) is the sample's volume at any time by mass
// balance; a checkpoint carries it with the cloud.
void assign_solid_volumes(cloud::PointCloud& cloud, const Apparatus& apparatus);
// The field solid_volume; std::logic_error if the cloud has none.
const std::vector<double>& solid_volumes(const cloud::PointCloud& cloud);

// What the measurements refer to, fixed on the initial cloud (after assign_solid_volumes).
struct ReferenceSample {
  double volume0 = 0;  // sum V_s (1 + e0): the shape's volume, m^3
  // The boundary surface (membrane and plates, or the cuboid's faces), Lagrangian, and the volume it
  // enclosed at the start: eps_v_geometry is relative to that volume, so that the polygon of the
  // membrane (inscribed in the circle) cancels.
  cloud::SurfaceMesh surface;
  double surface_volume0 = 0;
  // The plate's exact area over its triangulated area at the start (the circle over the rim's polygon;
  // 1 for the cuboid): the plate force is integrated over the triangles and scaled by it.
  double plate_area_scale = 1;

  static ReferenceSample of(const cloud::PointCloud& initial, const Apparatus& apparatus);
  // The surface triangulated again through the boundary points of `current` (a cloud whose points
  // management changed, or only moved), its initial volume and the plate's area scale multiplied by
  // what the new triangulation changes in the current configuration, so that eps_v_geometry and the
  // plate's area continue without a jump: `before` is the current configuration on the old points.
  void follow(const cloud::PointCloud& before, const cloud::PointCloud& current, const Apparatus& apparatus);
  // The surface through the boundary points of `current` with the figures follow() gave (a restart).
  void triangulate_on(const cloud::PointCloud& current, const Apparatus& apparatus, double surface_volume,
                      double plate_scale);
};

struct Measurement {
  double height = 0;          // current sample height h (the top plate's x1), m
  double volume = 0;          // V by mass balance, m^3
  double surface_volume = 0;  // enclosed by the boundary surface, m^3
  double eps1 = 0;            // (h0 - h) / h0
  double eps1_log = 0;        // -ln(h / h0)
  double eps_v = 0;           // (V0 - V) / V0, mass balance
  double eps_v_geometry = 0;  // the same of the surface's volume, relative to its initial volume
  double plate_force = 0;     // F on the top plate, kN (kPa m^2), compression positive
  double sigma1 = 0;          // F / A with A = V / h: the lab's axial stress, kPa
  // The same plate force from the field's volume integral (the virial of the axial stress), spread over
  // the same area V / h, kPa: a converging estimate of sigma1 where the plate's points are not (below).
  double sigma1_virial = 0;
  double sigma1_mean = 0;     // volume-weighted mean of -T11 over the points, kPa
  double sigma2 = 0, sigma3 = 0;  // kPa
  double q = 0, p = 0;            // sigma1 - sigma3, (sigma1 + sigma2 + sigma3) / 3
  double e = 0;                   // mean void ratio over the points
  std::optional<double> e_c;      // critical void ratio at the mean stress, if the law has one
};

// F = plate_area_scale x sum over the top plate's triangles of area x the mean of -T11 at its three
// points (the traction integrated over the plate, linear between points); sigma1 = F h / V (the area
// correction of triaxial practice, A = V / h). sigma2, sigma3: oedometer, the mean normal stress -n.T.n
// on the y walls and on the z walls (the wall reactions); triaxial, the mean radial stress -n.T.n on the
// membrane's own points (both), where the membrane condition holds: not on the rims, which belong to the
// plates (between rough plates their stress is the interior's extended to the plate, and on the
// 100-point cylinder the rims are 40 % of the membrane's points).
//
// sigma1_virial: in equilibrium, div T + rho b = 0 with x1 times it integrated over the sample (the
// virial), int T11 dV = oint t1 x1 dA + int rho b1 x1 dV. The bottom plate (x1 = 0) drops out, the top
// plate (x1 = h) gives -h F, the membrane under the cell pressure (t = -sigma_c n) gives -sigma_c M with
// M = int n1 x1 dA over it, and gravity b1 = -g; so
//   F_virial = (sum V_i (-T11_i) - sigma_c M - g sum rho_i V_i x1_i) / h,  sigma1_virial = F_virial h / V,
// M exact over the membrane's flat triangles (area n1 times the centroid's x1). With a rubber membrane
// (membrane: its load at these positions) the membrane's traction t = -(sigma_c + p_m) n + t_m gives
// int t1 x1 dA instead, over each triangle its area vector, the mean of its points' p_m and t_m and the
// centroid's x1. The oedometer's walls are frictionless (t1 = 0): only gravity is left. Throws
// std::logic_error if the cloud has no solid_volume field.
Measurement measure(const cloud::PointCloud& cloud, const Apparatus& apparatus, const ReferenceSample& reference,
                    const Material& material, const MembraneLoad* membrane = nullptr);

// eps_v and eps_v_geometry differing by more than this are reported (progress line, summary.json).
inline constexpr double kVolumeStrainMismatch = 1e-3;

// The triaxial sample's barrel layer by layer: on a cylinder lattice the membrane's points (the mantle,
// rims included: surface::membrane) lie on layers of one axial position x1 each. The layers are found
// on the current positions: the membrane points' x1 sorted, a gap wider than half the widest gap between
// consecutive values starts a new layer. On a lattice the widest gap is one layer's distance to the
// next and the gaps within a layer are zero, so a layer keeps its points while their x1 spread by less
// than about half that distance (a layer that tilts or bends a little, a point moved off it). The
// layers are kept only when they are clearly apart, every gap between two layers wider than every
// layer's own spread in x1; on a jittered or blue-noise cloud, which has no layers, they are not.
struct MembraneLayer {
  double x = 0;       // the mean x1 of its membrane points, m
  double radius = 0;  // their mean sqrt(x2^2 + x3^2), m
  int points = 0;
};
// The zig-zag: a quadratic r(x1) fitted by least squares to the inner layers (all but the first and
// the last, the rims on the plates, which a rough plate holds at the initial radius), residual the
// largest |r - fit| over them, bulge the largest inner layer's radius minus the mean of the two rims'
// radii (between rough plates the largest radius minus R0). A smooth barrel leaves the fit's own error
// in the residual, an odd-even mode of the layers its amplitude; zig_zag = residual / bulge. It is not
// computed (empty) where it would mean nothing: a straight membrane (smooth plates), whose bulge is no
// more than kLeastBulge of the layers' mean distance, is the fit's error over rounding; and fewer than
// four inner layers, through which a quadratic passes exactly.
struct BarrelProfile {
  std::vector<MembraneLayer> layers;  // bottom to top; empty where the membrane has no layers (above)
  double layer_distance = 0;          // (x of the last layer - x of the first) / (layers - 1), m
  double residual = 0, bulge = 0;     // m
  std::optional<double> zig_zag;
};
inline constexpr double kLeastBulge = 0.01;
BarrelProfile barrel_profile(const cloud::PointCloud& cloud);

}  // namespace mfsoil::scenario
