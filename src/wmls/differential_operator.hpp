// The linear operators d_* of Sect. 4.1 that a stencil approximates at its centre: any linear
// combination of partial derivatives, sum_k c_k d^{e_k}. The value (d_0), first, second and mixed
// derivatives, the Laplacian and a normal derivative are named constructors.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "wmls/basis.hpp"

namespace mfsoil::wmls {

struct DifferentialOperator {
  struct Term {
    double coefficient;
    Exponents order;  // orders of differentiation in x, y, z
  };
  std::vector<Term> terms;
  std::string name;  // for messages and tables

  static DifferentialOperator value();
  static DifferentialOperator derivative(const Exponents& order);  // d^{|order|} / dx^a dy^b dz^c
  static DifferentialOperator first(int axis);                     // d/dx_axis, axis 0..2
  static DifferentialOperator second(int axis_a, int axis_b);      // d^2/(dx_a dx_b), mixed if a != b
  static DifferentialOperator laplacian(int dimension);            // sum of d^2/dx_k^2, k < dimension
  static DifferentialOperator normal_derivative(const Eigen::Vector3d& n);  // n . grad (n as given)

  int max_order() const;  // highest total order among the terms
  // b_* of Sect. 4.1 for the basis scaled by h, evaluated at the centre (xi = 0): only the monomial
  // matching a term is non-zero there, with value order! / h^|order|.
  void basis_derivatives(const MonomialBasis& basis, double h, double* b) const;
};

}  // namespace mfsoil::wmls
