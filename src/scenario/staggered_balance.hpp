// The momentum balance on stress points (cloud/stress_points.hpp; docs/sparc.md, "The staggered
// balance"): the stress of the interior rows is kept at the midpoints of the edges between close points,
// each edge with its own stress, void ratio and law state, advanced by the law under the edge's velocity
// gradient, which contains the difference of its ends' velocities; an interior point's divergence is a
// WMLS fit over its own edges' midpoints. The composed divergence of the points' own stresses (each from
// a central gradient) is blind to a velocity alternating point by point, which let the odd-even modes of
// rough-plate barrels and the drift of scattered clouds grow; the edges see them. The boundary rows keep
// the points' own stresses (a traction is a point's), and after a step an interior point's stress is the
// mean of its edges' (the outputs, the measurements, the rough plates' extension). Everything here is
// the same for every scheme that updates its stress explicitly from a velocity gradient: the scheme
// hands its velocities and points' gradients in and takes divergences and their derivatives out.
#pragma once

#include <Eigen/Core>

#include <span>
#include <utility>
#include <vector>

#include "cloud/point_cloud.hpp"
#include "cloud/stress_points.hpp"
#include "io/config.hpp"
#include "material/material.hpp"
#include "scenario/kinematics.hpp"
#include "scenario/material_fields.hpp"
#include "scenario/point_conditions.hpp"
#include "scenario/scheme.hpp"
#include "scenario/step_jacobian.hpp"

namespace mfsoil::scenario {

// What a step computes at the stress points for one velocity iterate: of every edge it was asked for,
// the velocity gradient, T^{n+1} and (with derivatives) dT^{n+1}/dL; at every staggered row, the
// divergence of those stresses (NaN at the other points, whose rows keep their own).
struct EdgeIterate {
  std::vector<Tensor> velocity_gradient;
  std::vector<Tensor> stress;
  std::vector<StressByGradient> stress_by_gradient;
  std::vector<Vector3> divergence;
};

// How a scheme advances the void ratio and which one it hands the law, kept at the edges as at its points:
// SPARC e^{n+1} = e + dt (1 + e) tr L with the law at e^n, FPM (tr + e) / (1 - tr), tr = dt tr L, with
// the law at e^{n+1} (fpm/fpm.cpp).
struct VoidRatioRule {
  double (*next)(double e, double trace, double dt) = nullptr;  // e^{n+1} from e^n and tr L
  bool law_at_end = false;
};

// The `balance` key of a scheme's table: "staggered" (true) or "collocated"; fallback without it.
bool read_staggered_balance(const io::Config& table, bool fallback);

class StaggeredBalance {
 public:
  // At the step's start: the cloud's stress points (made when it has none, remade keeping the state of
  // every edge that stays when a point has fewer than cloud::make_stress_points's floor of edges, as
  // after point management), the edges' law state, and the divergence stencils of the staggered rows:
  // the interior points with a free velocity component among owned.equations. Nothing of the cloud
  // changes before accept(). Throws StepFailure naming the point whose divergence fit cannot be built.
  StaggeredBalance(const Material& material, const cloud::PointCloud& cloud, const Discretisation& ops,
                   std::span<const PointConditions> conditions, const MaterialStates& point_states,
                   const OwnedPoints& owned, double dt, bool jaumann, VoidRatioRule void_ratio);

  // Whether row i takes the divergence of the edges.
  bool staggered(std::size_t i) const { return !divergence_[i].neighbours.empty(); }
  // The points whose velocity gradients this rank's edges read (their ends), ascending: the ends of the
  // edges of its staggered rows and of those whose first end is one of its own points.
  const std::vector<std::size_t>& points_read() const { return points_read_; }

  // The edges' L, T^{n+1} (and dT/dL with derivatives) at velocities x (stride unknowns per point) and
  // the points' gradients L_j (at points_read()), and the divergence at the staggered rows. Throws
  // StepFailure at an edge whose stress is not finite, naming its first end.
  void evaluate(const Eigen::VectorXd& x, int stride, std::span<const Tensor> point_gradient, bool derivatives,
                EdgeIterate& it) const;
  // The divergence's change at the staggered rows for a velocity change x with point gradient changes
  // dL_j (at points_read()): the linear part of evaluate at the iterate (the Jacobian's action).
  std::vector<Vector3> divergence_change(const EdgeIterate& it, const Eigen::VectorXd& x, int stride,
                                         std::span<const Tensor> point_gradient_change) const;
  // Adds -scale d(div T)_i / dv_k to row.at(k) for every k that staggered row i reaches (its edges' ends
  // and their stencils' points): the assembled Jacobian of a direct solve.
  void add_divergence_derivative(std::size_t i, const EdgeIterate& it, double scale, BlockRow<Tensor>& row) const;

  // The stress points' state at the end of an accepted step, it the converged iterate's (computed at the
  // edges of this rank's rows): T^{n+1} (symmetrised), e^{n+1} (the VoidRatioRule's) and the law's
  // state. Each rank sends the others the edges whose first end it owns (OwnedPoints::own). Throws
  // StepFailure at an edge whose void ratio is not positive, and the law's refusal; before the scheme
  // changes the cloud. Collective on several ranks.
  cloud::StressPointFields advanced(EdgeIterate it) const;
  // Keeps them in the cloud (cloud.stress_points) and makes each interior point's stress the mean of
  // its edges'.
  void accept(cloud::PointCloud& cloud, cloud::StressPointFields advanced) const;

 private:
  // The edges whose first end is one of this rank's own points: [first, last) (the edges are sorted).
  std::pair<std::size_t, std::size_t> owned_edges() const;
  // div T at the staggered rows of a field T of the edges (NaN elsewhere).
  std::vector<Vector3> divergence_of(std::span<const Tensor> t) const;

  const Material& material_;
  const Discretisation& ops_;
  double dt_;
  bool jaumann_;
  VoidRatioRule void_ratio_;
  cloud::StressPointFields fields_;  // at the step's start
  cloud::StressPoints geometry_;
  std::vector<Vector3> d_;           // x_j - x_i of each edge
  std::vector<double> trace_share_;  // the first end's share of each edge's trace (cloud::edge_velocity_gradient)
  MaterialStates states_;            // the law state of every edge
  solve::Rows own_;                  // this rank's points
  std::vector<char> row_;            // every point: whether its row is staggered (on whichever rank)
  std::vector<wmls::Stencil> divergence_;  // at this rank's staggered rows, over their edges
  std::vector<char> edge_read_;      // the edges the staggered rows read
  std::vector<std::size_t> points_read_;
};

}  // namespace mfsoil::scenario
