// Gradient stencils of boundary points that see their own point.
//
// At a point on the boundary the WMLS neighbourhood is one-sided, and the least-squares fit spreads the
// point's own value over its neighbours: its gradient stencil keeps little of its own coefficient (on a
// jittered cloud 1 % of it or less), so a velocity of the boundary points that alternates from one to
// the next, or a tangential motion of the surface layer, changes their velocity gradients hardly at
// all. The equations of boundary points (traction conditions) are written in those gradients, so such
// motions cost almost no stiffness: the membrane of a triaxial sample zig-zags layer by layer, and on
// irregular clouds the step's matrix nears singularity in the surface's tangential motions.
//
// The correction adds to the normal derivative the misfit of the point's own value against the fit,
// over the smoothing length:
//   grad f (x_i)  +=  beta n (f_i - fit(x_i)) / h,
// with n the outward normal and fit(x_i) the value of the same WMLS fit at the point (the stencil's
// value row). For any f of the basis (polynomials up to the fit's degree) f_i = fit(x_i): the stencil
// stays exact for them, and for a smooth f the added term is of the order of the fit's error, h^p, as
// the gradient's own error. For the alternating and tangential motions it restores a stiffness of the
// order beta / h in the point's own value. beta = 0 leaves the stencil as it is.
#pragma once

#include <Eigen/Core>

#include <array>

#include "wmls/stencil.hpp"

namespace mfsoil::wmls {

// stencil: built for the point `centre` (one of its neighbours) with the gradient operators in the
// rows gradient_rows and the value operator in value_row.
void correct_boundary_gradient(Stencil& stencil, PointIndex centre, const Eigen::Vector3d& normal, double h,
                               double beta, const std::array<int, 3>& gradient_rows, int value_row);

}  // namespace mfsoil::wmls
