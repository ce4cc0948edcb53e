// WMLS stencils (Sect. 4, 4.1): for one centre point, the weights b_*^T S of its neighbours for each
// requested operator d_*, so that d_* f (x_c) ~ sum_j stencil(k, j) f(x_j). Built once per cloud
// configuration and applied to any number of fields.
//
// Numerics: the weighted basis matrix A = W Phi (rows w_j phi(xi_j), xi_j = (x_j - x_c)/h) is factored
// A = Q R by Householder QR, so S = (Phi^T W^2 Phi)^{-1} Phi^T W^2 = R^{-1} Q^T W (4.2) and the stencil
// row of an operator is W Q [R^{-T} b_*; 0]: the normal equations, with their squared condition number,
// are never formed.
//
// Constraint rows: a boundary stencil may carry m linear conditions C a = g on the local fit (a
// prescribed value, a prescribed normal derivative) which the fit then satisfies exactly; the least
// squares runs over the null space of C. Each operator then also gets coefficients for g.
#pragma once

#include <Eigen/Core>

#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "wmls/basis.hpp"
#include "wmls/differential_operator.hpp"
#include "wmls/weight.hpp"

namespace mfsoil::wmls {

using PointIndex = int;  // index of a point in a cloud (Eigen's sparse storage index too)

// A stencil could not be built: too few neighbours with positive weight, or a degenerate neighbourhood
// (for example coplanar points for a 3D basis). The message names the point and what was found.
class StencilError : public std::runtime_error {
 public:
  StencilError(PointIndex point, const std::string& what) : std::runtime_error(what), point_(point) {}
  PointIndex point() const { return point_; }  // -1 for a centre that is not a cloud point

 private:
  PointIndex point_;
};

struct Stencil {
  PointIndex centre = -1;             // the cloud point it belongs to, -1 for a free evaluation point
  std::vector<PointIndex> neighbours;  // indices into the cloud, as given to the builder
  // coefficients(k, j): weight of f(neighbours[j]) in operator k (the builder's order).
  Eigen::MatrixXd coefficients;
  // constraint_coefficients(k, r): weight of the prescribed value g_r of constraint r in operator k
  // (zero columns when the stencil has no constraints).
  Eigen::MatrixXd constraint_coefficients;
  // 1-norm condition number kappa_1(R) of the triangular factor of W Phi (with constraints: of W Phi Q2,
  // or of the row-scaled constraint block T if that is larger). It lies within a factor D of the 2-norm
  // condition of W Phi, which bounds the sensitivity of the stencil to rounding; about 1e1 to 1e3 on a
  // healthy cloud, growing like 1/eps^p as the neighbourhood is squeezed towards a plane (docs/wmls.md).
  double condition = 0.0;

  int size() const { return static_cast<int>(neighbours.size()); }
  // Operator k applied to the field f (indexed by cloud point), without constraint terms.
  double apply(int k, std::span<const double> f) const;
  // Same with the prescribed constraint values g (one per constraint row).
  double apply(int k, std::span<const double> f, std::span<const double> g) const;
};

// A condition the local fit must satisfy exactly: operator(fit)(x_c) = prescribed value, e.g.
// DifferentialOperator::value() for a Dirichlet point, normal_derivative(n) for a Neumann point.
struct Constraint {
  DifferentialOperator op;
};

struct StencilOptions {
  Weight weight;  // w of (4.1); the truncated Gaussian with gamma = 6 by default
  // Beyond this condition number a stencil is declared degenerate (StencilError) rather than returned:
  // rounding would then be amplified by more than ~1e-4 relative, i.e. silent garbage.
  double max_condition = 1e12;
};

// Builds stencils for one basis and one list of operators, reusing its workspace between calls (one
// builder per thread). Positions: a span of points x_j (3 doubles each; unused coordinates are ignored
// by lower-dimensional bases).
class StencilBuilder {
 public:
  // operators: the d_* to approximate, in the row order of Stencil::coefficients. Throws
  // std::invalid_argument if one needs a derivative the basis cannot represent.
  StencilBuilder(MonomialBasis basis, std::vector<DifferentialOperator> operators, StencilOptions options = {});

  const MonomialBasis& basis() const { return basis_; }
  const std::vector<DifferentialOperator>& operators() const { return operators_; }
  const StencilOptions& options() const { return options_; }

  // positions: the whole cloud; centre: the point x_c at which the operators are evaluated (need not be
  // a cloud point); centre_index: its index for messages and Stencil::centre, or -1; neighbours: the
  // indices of the points of the local fit (usually all within h, the centre included); h: the
  // smoothing length at this centre; constraints: exact conditions on the fit (boundary points).
  // Neighbours at r >= h get weight 0 and coefficient 0. Throws StencilError.
  void build(std::span<const Eigen::Vector3d> positions, const Eigen::Vector3d& centre, PointIndex centre_index,
             std::span<const PointIndex> neighbours, double h, Stencil& out,
             std::span<const Constraint> constraints = {});
  Stencil build(std::span<const Eigen::Vector3d> positions, PointIndex centre_index,
                std::span<const PointIndex> neighbours, double h, std::span<const Constraint> constraints = {});

 private:
  MonomialBasis basis_;
  std::vector<DifferentialOperator> operators_;
  StencilOptions options_;
  // workspace
  Eigen::MatrixXd a_, b_, y_, rinv_, qr_;
  Eigen::VectorXd w_, phi_, tau_;
};

}  // namespace mfsoil::wmls
