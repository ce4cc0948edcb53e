// The action of the Jacobian of the step's equations on a velocity change, for the Krylov solvers of
// both schemes: SPARC's matrix-free Newton and FPM's Newton-Krylov corrections. The rows are those of
// scenario::point_conditions in each point's condition directions, as both schemes write them:
//   momentum (interior):  h_i (rho_i / dt dv_i - sum_j s_ij . dT_j)
//   plates and walls:     (dT_i n) . d
//   membrane:             (dT_i n + dt (T^n_i + sigma_c I) n'(dL_i)) . d,  n' = -L^T n + (n . L n) n
//   prescribed:           kinematic_scale dv_i . d
// with dL_j = grad dv on j's gradient stencil and dT_j = M_j : dL_j, M_j = dT_j / dL_j (9 x 9, entry
// (3a + c, 3p + q)) at the iterate: dt d(W T - T W + H)/dL for an explicit stress update. O(N x
// neighbours) per product, O(N) memory: the neighbours-of-neighbours matrix is never formed.
#pragma once

#include <Eigen/Core>

#include <span>
#include <vector>

#include "scenario/point_conditions.hpp"
#include "scenario/scheme.hpp"

namespace mfsoil::scenario {

using StressByGradient = Eigen::Matrix<double, 9, 9>;

// y = J x. stride: unknowns per point in x and y (3: v; 4: v and FPM's eps, which no row depends on and
// whose rows y gets 0 in). conditions[i] and stress_by_gradient[i] for every point of the cloud.
void apply_step_jacobian(const cloud::PointCloud& cloud, const Discretisation& ops,
                         std::span<const PointConditions> conditions, std::span<const StressByGradient> stress_by_gradient,
                         double kinematic_scale, double dt, int stride, const Eigen::VectorXd& x, Eigen::VectorXd& y);

}  // namespace mfsoil::scenario
