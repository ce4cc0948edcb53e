// The apparatus around the point cloud: the WMLS operators of the current configuration and the
// Lagrangian update that keeps boundary points on the plates and walls (the measurements a laboratory
// takes are in scenario/measurement.hpp).
#pragma once

#include <functional>
#include <optional>

#include <string>

#include "cloud/point_cloud.hpp"
#include "material/material.hpp"
#include "scenario/scenario.hpp"
#include "scenario/scheme.hpp"
#include "wmls/stencil.hpp"

namespace mfsoil::scenario {

// The fixed geometry of the apparatus and the reference sample.
struct Apparatus {
  TestKind test = TestKind::oedometer;
  double height0 = 0.1;    // initial sample height h0, m
  double width_y = 0.1;    // cuboid: the walls stay at y = 0, width_y and z = 0, width_z
  double width_z = 0.1;
  double radius0 = 0.05;   // cylinder: initial radius
  double sigma_c = 0;      // triaxial: the cell pressure on the membrane, kPa (compression positive)
  double gravity = 0;      // g along -e1 in the momentum balance, m/s^2 (0 without gravity)

  static Apparatus of(const Scenario& s);
};

// Neighbours, smoothing lengths and gradient stencils of the current configuration (Discretisation).
class OperatorBuilder {
 public:
  explicit OperatorBuilder(const WmlsSettings& settings);
  // Smoothing length h_i = margin x distance to the settings' neighbours-th nearest point, grown by
  // cloud::build_all_stencils where a stencil is degenerate or above the settings' condition bound;
  // written to cloud.smoothing_length. The neighbour lists are those of the stencils (within each h_i,
  // nearest first); the condition figures and the count of grown stencils go with them. The gradient
  // stencils of boundary points get wmls::correct_boundary_gradient with the settings'
  // boundary_correction, along the outward normal (at an edge the bisector of its two normals). Throws
  // StepFailure naming the point whose stencil cannot be built even with a grown h.
  // every_point false: on several ranks the stencils and second derivatives of this rank's
  // equation_points, and the stencils of their neighbours (OwnedPoints::states), alone, what a step
  // whose rows each rank computes reads (Scheme::reads_every_operator); the smoothing lengths and the
  // quality figures of every point all the same (each rank's share sent to all). Collective.
  Discretisation build(cloud::PointCloud& cloud, bool every_point = true);
  // The operators of the cloud as it is: those of the last call if no point has moved since (positions,
  // normals and surface tags the same: the initial state's for the first step, the state before a
  // failed step for its retry) and it asked for the same points, else build(cloud, every_point), the
  // last ones released first (one Discretisation at a time, the largest object beside a step's matrix).
  // Valid until the next call. Collective where build is.
  const Discretisation& current(cloud::PointCloud& cloud, bool every_point = true);

 private:
  WmlsSettings settings_;
  wmls::StencilBuilder builder_;
  // What the operators depend on, as last_ was built on it, and the smoothing lengths it set.
  struct Configuration {
    std::vector<Vector3> position, normal, secondary_normal;
    std::vector<std::uint8_t> surfaces;
    std::vector<double> smoothing_length;
  };
  std::optional<Discretisation> last_;
  Configuration built_on_;
  bool built_every_point_ = true;
};

// Discretisation::second_derivatives at `points` for the neighbours of ops.stencils: a WMLS fit of each
// point's own neighbours on ops.fit (at least quadratic) with a support just beyond the farthest of
// them. Throws StepFailure naming a point whose fit is degenerate.
void build_second_derivatives(std::span<const Vector3> positions, std::span<const std::size_t> points,
                              Discretisation& ops);

// The velocity gradient of a homogeneous sample over a step of dt from the cloud's state, as the
// apparatus imposes it: L = diag(v_p / h, lambda, lambda), h the current height (the x1 of the top-plate
// points). Oedometer (no membrane points): lambda = 0. Triaxial (membrane points, axis on y = z = 0):
// lambda found by a scalar Newton on the law so that the lateral stress of the mean state ends the step
// at the cell pressure (plus the rubber membrane's mean pressure, if any): T22^{n+1} = -sigma_c with
// T^{n+1} = T^n + dt H(T^n, L, e^n), the condition the element-test driver imposes at a point. The
// homogeneous scheme's field, and Newton's start from rest (step_start). iterations and residual: of
// the scalar Newton, if asked. Throws StepFailure where the cloud has no top-plate points or no lateral
// stretching holds the lateral stress.
Tensor homogeneous_velocity_gradient(const Material& material, const cloud::PointCloud& cloud,
                                     const BoundaryConditions& bc, double dt, int* iterations = nullptr,
                                     double* residual = nullptr);

// x^{n+1} = x^n + dt v^{n+1} for every point (Sect. 5.1, 6.1); then plate points are put exactly on
// their plate (x1 = 0 and x1 = top), wall points exactly on their wall, and the membrane normals (and
// the rim's secondary normals, kept in the plate's plane) advanced as the normals of a material
// surface, n' = -L^T n + (n . L n) n, with L = grad v^{n+1} from the step's gradient stencils
// (advance_normal); tangents follow.
//
// Why not refit the normal to the moved membrane points: a fit through a neighbourhood that spans a
// good part of the sample turns a small inhomogeneity of the positions into a tilt of the normal, the
// membrane condition T n = -sigma_c n turns that tilt into a shear traction q n1, and that traction
// into more inhomogeneity: SPARC's lubricated triaxial test blew up within 30 steps that way. The
// material normal is exact for the continuum, is the n' that the membrane condition of Sect. 6.2
// itself uses, and keeps a homogeneous sample exactly cylindrical.
void lagrangian_update(cloud::PointCloud& cloud, const Apparatus& apparatus, double dt, double top,
                       const Discretisation& operators);

// Rough plates: the stress and void ratio of every plate point (rim included) replaced, after the move,
// by the degree-1 WMLS fit (with the [wmls] weight and gamma) of its neighbours off the plates evaluated
// at the point (density following the void ratio at the point's grain density). A rough plate point has all three velocity components
// prescribed and no equation of its own, so nothing ties its stress to its neighbours': integrated from
// its one-sided stretching it drifted into an oscillation along the plate that no refinement removed
// (at 576 points T11 = -6.7 MPa at the rim, +0.03 MPa one ring in, -0.6 to -0.8 MPa elsewhere, and the
// plate force 2 to 3 times the mid-height section's). The interior's stress extended to the plate is in
// equilibrium with it; docs/sparc.md has the study. The fit extrapolates (a plate point lies outside its
// neighbours off the plate), and at the rim, where the stress turns sharply under the membrane, it can
// overshoot into a state the law does not admit (tension in sand, at eps1 = 0.067 on the 273-point dense
// sample). Where `admissible` (if given) refuses the fit's state, the point takes the fit of degree 0
// instead, a weighted mean of its neighbours' states with positive weights: admissible whenever theirs
// are and the law's admissible states are a convex set, as compressive stresses and positive void ratios
// are. With stress points (a staggered balance's edges) a plate point with edges into the sample takes
// their mean instead, stress and void ratio: no extrapolation. Throws StepFailure naming a point without
// enough neighbours off the plates for the fit. Returns whether each point took the fit of degree 0.
using AdmissibleState = std::function<bool(std::size_t point, const Tensor& stress, double void_ratio)>;
std::vector<bool> extend_interior_to_rough_plates(cloud::PointCloud& cloud, const Discretisation& operators,
                                                  const AdmissibleState& admissible = {});

// The rate c of every rough plate point, a tensor field of the cloud: the rate of its extended stress
// over the last step less the rate of its own update in that step.
inline constexpr const char* kPlateRateCorrection = "plate_rate_correction";

// The stress of the rough plate points through a step. The step's equations give a plate point its own
// update T^n + dt H(L_p), from its one-sided stretching, and its neighbours' momentum balance is in
// equilibrium with that; after the step the framework replaces it by the interior's extension
// (extend_interior_to_rough_plates). The two differ by dt (rate of the extension - H), a lag of one
// step's difference of two rates in the stress the interior next to the plate balances: an error of the
// first order in the step, whose constant grew as the cloud was refined (at the rims above all, where the
// one-sided stretching and the extension part most), so that the study of docs/refinement.md could not
// converge at a fixed step. So the step starts each plate point from T^n + dt c, c the last step's rate
// of that difference: the stress in the step's equations is then the extension's to the first order in
// the step (the error is dt times the change of c from one step to the next), and the plate point keeps
// the stiffness of its own update (the Jacobian is unchanged). The extension within the step instead
// (T_p = the extension of the interior's T^{n+1}) gave the same limit but took the plate points'
// stiffness away. Used where loading.rough_plate_stress = "extension", not by default: without the
// lag a membrane point next to the rim falls into tension before the peak on the finer clouds (at
// eps1 = 0.032 on 1140 points, where the lagged run goes on past 0.04; docs/refinement.md).
class RoughPlateStress {
 public:
  // Before the scheme's step of length dt: T_p += dt c at every plate point where the law admits the
  // result (elsewhere T_p as it is).
  RoughPlateStress(cloud::PointCloud& cloud, double dt, const AdmissibleState& admissible);
  // After the step and the move: extend_interior_to_rough_plates, and c = (extension - own update + the
  // shift dt c taken at the start) / dt, 0 where the extension fell back to degree 0 (a change of the fit,
  // not a rate).
  void extend(cloud::PointCloud& cloud, const Discretisation& operators, const AdmissibleState& admissible) const;

 private:
  double dt_;
  std::vector<Tensor> shift_;  // dt c where taken, zero elsewhere
};

// n^{n+1} = normalise(n + dt (-L^T n + (n . L n) n)): one explicit step of the rate of the unit normal
// of a material surface under the velocity gradient L.
Vector3 advance_normal(const Vector3& n, const Tensor& velocity_gradient, double dt);

}  // namespace mfsoil::scenario
