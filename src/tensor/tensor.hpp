// Symmetric 3x3 tensor algebra used by the constitutive layer and the schemes.
// Nothing physical lives here: only norms, normalisation, the split of a velocity gradient, and
// the exponential of a symmetric tensor with its derivative.
#pragma once

#include <Eigen/Dense>
#include <array>

namespace mfsoil {

using Tensor = Eigen::Matrix3d;  // second-order tensor in a Cartesian basis
using Vector3 = Eigen::Vector3d;

// Independent components of a symmetric tensor, in the order (11, 22, 33, 12, 13, 23).
// A 6-vector in this order is a *component* vector, not Voigt strain: entry 3 is A12 (= A21), so
// perturbing it perturbs both off-diagonal entries. Jacobians with respect to symmetric tensors are
// taken with respect to these six independent components.
using Sym6 = Eigen::Matrix<double, 6, 1>;
using Jacobian6 = Eigen::Matrix<double, 6, 6>;
inline constexpr std::array<std::array<int, 2>, 6> kSymIndex{{{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}}};

Sym6 to_components(const Tensor& a);
Tensor from_components(const Sym6& c);
// The symmetric unit perturbation of component k (k in 0..5), as a tensor.
Tensor unit_component(int k);

// |A| = sqrt(A:A), the Frobenius norm used throughout barodesy (sigma = |T|).
inline double norm(const Tensor& a) { return a.norm(); }
inline double double_contraction(const Tensor& a, const Tensor& b) { return (a.array() * b.array()).sum(); }
Tensor deviator(const Tensor& a);
// von Mises norm of (5.13)-(5.14): sqrt(3/2 A*:A*) for a symmetric A.
double von_mises(const Tensor& a);

// Stretching D = (L + L^T)/2 and spin W = (L - L^T)/2 of a velocity gradient L (Sect. 6.1).
inline Tensor stretching(const Tensor& velocity_gradient) {
  return 0.5 * (velocity_gradient + velocity_gradient.transpose());
}
inline Tensor spin(const Tensor& velocity_gradient) {
  return 0.5 * (velocity_gradient - velocity_gradient.transpose());
}

// exp(A) of a symmetric A through its eigen-decomposition, and the directional derivative
// d exp(A)[dA] by the Daleckii-Krein formula, evaluated stably for (nearly) repeated eigenvalues.
class SymmetricExponential {
 public:
  explicit SymmetricExponential(const Tensor& a);
  const Tensor& value() const { return value_; }
  Tensor derivative(const Tensor& da) const;

 private:
  Tensor eigenvectors_;
  Vector3 eigenvalues_;
  Tensor divided_differences_;  // (e^li - e^lj)/(li - lj), e^li on the diagonal
  Tensor value_;
};

inline Tensor symmetric_exp(const Tensor& a) { return SymmetricExponential(a).value(); }

// Rotation by angle (rad) about a unit axis, for frame-indifference checks and generators.
Tensor rotation(const Vector3& axis, double angle);

bool all_finite(const Tensor& a);

}  // namespace mfsoil
