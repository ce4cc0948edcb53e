// The one place where FPM and SPARC differ: their time step. Everything else (the cloud, its neighbours
// and gradient stencils, the apparatus, the loading program, the outputs) is the framework's, shared by
// both. A scheme keeps whatever it needs between steps in the cloud's named fields, so that a checkpoint
// of the cloud is a checkpoint of the scheme.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "cloud/neighbour_search.hpp"
#include "cloud/point_cloud.hpp"
#include "wmls/fit_settings.hpp"
#include "wmls/stencil.hpp"

namespace mfsoil::scenario {

// End plates of the triaxial apparatus: lubricated (tangential slip) or rough (no tangential velocity).
// The oedometer's plates and walls always slip (Sect. 5.2.1, 6.2.1).
enum class Plates { smooth, rough };

// What the apparatus imposes during one step (Sect. 5.2, 6.2). The bottom plate (x = 0) is fixed.
struct BoundaryConditions {
  // Velocity of the top plate along e1 (m/s): negative moves it down, compressing the sample.
  double plate_velocity = 0.0;
  Plates plates = Plates::smooth;
  // Cell pressure sigma_c (kPa, compression positive) acting on the membrane; unused by the cuboid.
  double confining_pressure = 0.0;
  // The rubber membrane's own load at each point (scenario/membrane.hpp), from the positions at the
  // step's start; empty without a rubber membrane. The normal pressure adds to the cell pressure, the
  // tangential traction acts on the soil: T n = -(sigma_c + p_m) n + t_m.
  std::vector<double> membrane_pressure;
  std::vector<Eigen::Vector3d> membrane_traction;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  // m/s^2, e.g. (-9.81, 0, 0) with e1 vertical
};

// The WMLS operators of the current configuration, rebuilt by the framework before every step.
struct Discretisation {
  // Of every point whose stencil was built (OperatorBuilder::build: every point, or a rank's share),
  // within its smoothing length, itself included; empty at the others, as their stencils.
  cloud::NeighbourLists neighbours;
  // Unconstrained stencils at every point with the rows d/dx, d/dy, d/dz (gradient_rows) and the value of
  // the fit (row 3), on the degree and weight of the scenario's WMLS settings. Boundary points have
  // one-sided neighbourhoods; their gradient rows carry wmls::correct_boundary_gradient.
  std::vector<wmls::Stencil> stencils;
  static constexpr std::array<int, 3> gradient_rows{0, 1, 2};
  // Second-derivative stencils on the same neighbours, rows d2/dx2, d2/dy2, d2/dz2, d2/dxdy, d2/dxdz,
  // d2/dydz (kComponent order, scenario/kinematics.hpp): the compact operator of SPARC's preconditioner.
  std::vector<wmls::Stencil> second_derivatives;
  // The scenario's [wmls] settings: every other stencil of a step (a scheme's second derivatives, the
  // rough-plate fit) is made by fit.builder(...), so it follows the same degree, weight and gamma.
  wmls::FitSettings fit;
  // Of the gradient stencils: the largest and the 99th-percentile condition number kappa_1(R), and how
  // many were built on a grown smoothing length (ill-conditioned or degenerate at first).
  double condition_max = 0, condition_p99 = 0;
  std::size_t grown = 0;
  // The neighbours of a stencil over every point: fewest, most and mean.
  std::size_t neighbours_min = 0, neighbours_max = 0;
  double neighbours_mean = 0;
};

// What a step reports, for the progress line and the benchmarks.
struct StepReport {
  int iterations = 0;          // Newton iterations (SPARC), membrane Newton / linear iterations (FPM)
  int linear_iterations = 0;   // of an iterative linear solver, 0 for a direct one
  int inner_iterations = 0;    // of an inner solve in the preconditioner (SPARC's gmres-amg), 0 otherwise
  double residual = 0.0;       // final residual norm of the step's (non)linear system
  std::map<std::string, double> seconds;  // wall time by part, e.g. "assembly", "linear solve"
};

// A step that did not converge or produced a non-finite value. point: the point to blame, or -1.
class StepFailure : public std::runtime_error {
 public:
  StepFailure(wmls::PointIndex point, const std::string& what) : std::runtime_error(what), point_(point) {}
  wmls::PointIndex point() const { return point_; }

 private:
  wmls::PointIndex point_;
};

class Scheme {
 public:
  virtual ~Scheme() = default;
  virtual std::string_view name() const = 0;
  // Advances velocity, stress, void ratio and density of every point from t to t + dt under bc, on the
  // configuration at t (positions unchanged: the framework then moves every point by dt * velocity, the
  // same x^{n+1} = x^n + dt v^{n+1} in both methods). Must leave the cloud unchanged when it throws
  // StepFailure, so that the framework can retry with a smaller dt or stop with the last good state.
  virtual StepReport step(cloud::PointCloud& cloud, const Discretisation& operators, const BoundaryConditions& bc,
                          double dt) = 0;
  // Whether a step on a cloud of this many points reads the operators of every point on every rank;
  // otherwise on several ranks only the stencils of OwnedPoints::states and the second derivatives of
  // OwnedPoints::equations (scenario/step_jacobian.hpp: each rank computing the rows it owns), and the
  // framework builds no others (OperatorBuilder::build).
  virtual bool reads_every_operator(std::size_t points) const {
    (void)points;
    return true;
  }
  // Told when point management ([points]) has added or merged points between steps: whatever a scheme
  // keeps from step to step outside the cloud (FPM's factors of A) belongs to points that are gone.
  virtual void points_changed() {}
  // The linear solve of a step on a cloud of this many points, as the progress line and the resource
  // estimate name it ("preonly + lu (superlu)", "gmres + gamg"); empty for a scheme without one.
  virtual std::string linear_solver(std::size_t points) const {
    (void)points;
    return {};
  }
  // Peak resident memory of the process during a step on a cloud of this many points, as measured
  // (StepMemory in scenario/resources.hpp, docs/scenarios.md "Resources"): a run too large is refused
  // before it starts.
  virtual double step_memory(double points) const = 0;
};

}  // namespace mfsoil::scenario
