// Stress points of a staggered momentum balance: the midpoints of the edges between close neighbours of
// a cloud, a second, virtual cloud on which a scheme would keep its stresses while the velocities stay at
// the points (docs/sparc.md, "A single operator: the stress at the midpoints of edges"). The divergence
// of stresses computed from central gradients at the points is blind to a velocity that alternates point
// by point; the velocity gradient of an edge contains the difference of its two ends' velocities and is
// not. Geometry and WMLS only: nothing here knows what the stress is of.
#pragma once

#include <Eigen/Core>

#include <array>
#include <span>
#include <vector>

#include "cloud/neighbour_search.hpp"
#include "wmls/stencil.hpp"

namespace mfsoil::cloud {

struct StressPoints {
  std::vector<std::array<PointIndex, 2>> ends;  // the edge's two points, the smaller index first
  std::vector<Eigen::Vector3d> midpoint;         // (x_i + x_j) / 2
  std::vector<std::vector<PointIndex>> of_point;  // the edges (indices into ends) of each point
  std::size_t size() const { return ends.size(); }
};

// An edge joins i and j where j is closer to i than `factor` times the mean distance from i to its six
// nearest neighbours, or i to j by j's own measure; a point left with fewer than `fewest` edges is joined
// to its next nearest neighbours until it has that many. neighbours: the points' neighbour lists,
// nearest first (cloud::NeighbourLists, the point itself included); the edges are taken from them. The
// default 1.5 joins a lattice's axis and face-diagonal neighbours (16 to 20 edges a point inside a
// cylinder lattice, a few more next to the boundary, whose points the floor joins farther), not its
// body diagonals (1.73 spacings). The default 14, well above a quadratic fit's 10 coefficients: on a
// cloud jittered by 0.35 a point has as few as 8 edges, and one with 10 made the divergence's fit an
// interpolation (condition 3.8e4, a truncation error 0.45 of the balance's largest there,
// docs/sparc.md); the nearest other stress points are no cure, being off to one side.
StressPoints make_stress_points(std::span<const Eigen::Vector3d> positions, const NeighbourLists& neighbours,
                                double factor = 1.5, std::size_t fewest = 14);

// The stress points of given edges (each with the smaller index first): their points' edge lists and
// the midpoints.
StressPoints stress_points_of(std::span<const Eigen::Vector3d> positions, std::span<const std::array<PointIndex, 2>> ends);

// The midpoints after the points moved (the edges stay).
void move_stress_points(std::span<const Eigen::Vector3d> positions, StressPoints& s);

// The velocity gradient at an edge's midpoint (L(a, b) = dv_a / dx_b) from its ends' gradients L_i, L_j,
// velocities v_i, v_j and d = x_j - x_i: the ends' mean with its component along the edge replaced by the
// ends' difference, u d^T, and then its trace set apart from that difference: w tr L_i + (1 - w) tr L_j
// (w the first end's share `first_share`, 1/2 the ends' mean, a B-bar) plus the share `own` of the
// edge's own volume change u . d:
//   L = Lbar + u d^T + (((w - 1/2) (tr L_i - tr L_j) - (1 - own) u . d) / 3) I,  u = (v_j - v_i - Lbar d) / |d|^2,
// so tr L = w tr L_i + (1 - w) tr L_j + own u . d.
// The difference makes the edge see the odd-even modes that the ends' central gradients skip; the trace
// keeps the edges from constraining the volume change more than the points do (with the edge's own
// trace, own = 1, some 7 edges a point each impose a volume change on 3 velocities a point: volumetric
// locking, seen in a nearly incompressible elastic sample between rough plates, docs/sparc.md), and a
// small share of the edge's own lets the edges see those modes' volume change too. u . d vanishes for a
// quadratic velocity (the midpoint rule: v_j - v_i = L(midpoint) d), so the result is exact for a
// quadratic velocity given the ends' exact gradients with w = 1/2 and any `own` (the ends' mean trace is
// the midpoint's), and for a linear one with any w; linear in (L_i, L_j, v_i, v_j), so the same function
// gives its change.
Eigen::Matrix3d edge_velocity_gradient(const Eigen::Matrix3d& li, const Eigen::Matrix3d& lj, const Eigen::Vector3d& vi,
                                       const Eigen::Vector3d& vj, const Eigen::Vector3d& d, double first_share = 0.5,
                                       double own = 0.0);

// For every point with at[i] set, the builder's operators at x_i from the midpoints of its own edges, the
// weight's support 1.2 times the farthest of them; empty stencils elsewhere. Stencil::neighbours index
// the stress points. With a fallback (e.g. a lower degree), a point whose fit is degenerate or
// conditioned beyond condition_bound gets the fallback's. Throws wmls::StencilError naming the point.
std::vector<wmls::Stencil> stress_point_stencils(wmls::StencilBuilder& builder, std::span<const Eigen::Vector3d> positions,
                                                 const StressPoints& s, const std::vector<char>& at,
                                                 wmls::StencilBuilder* fallback = nullptr, double condition_bound = 0.0);

}  // namespace mfsoil::cloud
