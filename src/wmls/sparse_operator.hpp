// Sparse assembly of WMLS operators: one row per point, the stencil coefficients of one
// operator at the columns of its neighbours, ready for the implicit solvers. Row-major so that a row is
// one stencil and a matrix-vector product streams through the stencils in point order.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <array>
#include <span>

#include "wmls/stencil.hpp"

namespace mfsoil::wmls {

using SparseOperator = Eigen::SparseMatrix<double, Eigen::RowMajor, PointIndex>;

// stencils[i] must be the stencil of point i; k: the operator's row in the builder's list.
// n_points: the number of columns (cloud points). Constraint terms are not included (see
// constraint_terms).
SparseOperator assemble(std::span<const Stencil> stencils, int k, PointIndex n_points);

// The part of operator k that comes from prescribed constraint values: entry i is
// sum_r constraint_coefficients(k, r) g[i][r]; g[i] may be empty for a stencil without constraints.
Eigen::VectorXd constraint_terms(std::span<const Stencil> stencils, int k, std::span<const Eigen::VectorXd> g);

// Operator k applied to the scalar field f (one value per point), stencil by stencil.
Eigen::VectorXd apply(std::span<const Stencil> stencils, int k, const Eigen::VectorXd& f);

// Divergence of a vector field v (n_points x 3, one row per point): sum_c d_c v_c. gradient: the builder's
// rows of d/dx, d/dy, d/dz; entries for axes beyond the basis dimension may be -1 (not summed).
Eigen::VectorXd divergence(std::span<const Stencil> stencils, const std::array<int, 3>& gradient,
                           const Eigen::MatrixX3d& v);
// Divergence of a tensor field, (div T)_a = sum_c d_c T_ac (Sect. 4.1), T[i] the tensor at point i.
std::vector<Eigen::Vector3d> divergence(std::span<const Stencil> stencils, const std::array<int, 3>& gradient,
                                        std::span<const Eigen::Matrix3d> t);
// The divergence as one sparse matrix acting on the interleaved unknowns (v_0x, v_0y, v_0z, v_1x, ...):
// n_points rows, 3 n_points columns.
SparseOperator assemble_divergence(std::span<const Stencil> stencils, const std::array<int, 3>& gradient,
                                   PointIndex n_points);

}  // namespace mfsoil::wmls
