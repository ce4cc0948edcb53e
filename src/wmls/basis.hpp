// Monomial bases of Sect. 4, shifted and scaled about the centre of a stencil: the basis functions are
// the monomials of total degree <= p in the local coordinate xi = (x - x_c) / h, so every entry of the
// basis matrix is O(1) whatever the point spacing (the cure for the squared conditioning noted in
// docs/wmls.md).
#pragma once

#include <Eigen/Core>

#include <array>
#include <vector>

namespace mfsoil::wmls {

// A multi-index: the powers of x, y and z of one monomial, or the orders of one partial derivative
// (so {1, 0, 1} is x z as a monomial and d^2/(dx dz) as a derivative). Unused dimensions stay 0.
using Exponents = std::array<int, 3>;

inline int total_degree(const Exponents& e) { return e[0] + e[1] + e[2]; }

class MonomialBasis {
 public:
  // dimension: 1, 2 or 3; the coordinates used are x, then y, then z.
  // degree: the largest total degree of the monomials, >= 0 (D = C(degree + dimension, dimension)).
  // Throws std::invalid_argument for other values.
  MonomialBasis(int dimension, int degree);

  int dimension() const { return dimension_; }
  int degree() const { return degree_; }
  int size() const { return static_cast<int>(exponents_.size()); }  // D of Sect. 4
  // Graded order: degree 0, then the degree-1 monomials x, y, z, then degree 2, ...
  const std::vector<Exponents>& exponents() const { return exponents_; }
  // Position of the monomial with these exponents, or -1 if it is not in the basis.
  int index_of(const Exponents& e) const;

  // Values of the D monomials at the local coordinate xi (components beyond dimension() ignored).
  void evaluate(const Eigen::Vector3d& xi, double* values) const;

 private:
  int dimension_, degree_;
  std::vector<Exponents> exponents_;
};

}  // namespace mfsoil::wmls
