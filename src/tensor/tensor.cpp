#include "tensor/tensor.hpp"

#include <cmath>

namespace mfsoil {

Sym6 to_components(const Tensor& a) {
  Sym6 c;
  for (int k = 0; k < 6; ++k) c[k] = a(kSymIndex[k][0], kSymIndex[k][1]);
  return c;
}

Tensor from_components(const Sym6& c) {
  Tensor a;
  for (int k = 0; k < 6; ++k) {
    a(kSymIndex[k][0], kSymIndex[k][1]) = c[k];
    a(kSymIndex[k][1], kSymIndex[k][0]) = c[k];
  }
  return a;
}

Tensor unit_component(int k) {
  Sym6 c = Sym6::Zero();
  c[k] = 1.0;
  return from_components(c);
}

Tensor deviator(const Tensor& a) { return a - (a.trace() / 3.0) * Tensor::Identity(); }

double von_mises(const Tensor& a) {
  const Tensor s = deviator(0.5 * (a + a.transpose()));
  return std::sqrt(1.5 * double_contraction(s, s));
}

SymmetricExponential::SymmetricExponential(const Tensor& a) {
  Eigen::SelfAdjointEigenSolver<Tensor> eig(a);
  eigenvectors_ = eig.eigenvectors();
  eigenvalues_ = eig.eigenvalues();
  const Vector3 exp_l = eigenvalues_.array().exp();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      // e^lj * expm1(d)/d with d = li - lj: exact limit e^lj as d -> 0, no cancellation near it.
      const double d = eigenvalues_[i] - eigenvalues_[j];
      divided_differences_(i, j) = std::abs(d) < 1e-8 ? exp_l[j] * (1.0 + 0.5 * d) : exp_l[j] * std::expm1(d) / d;
    }
  }
  value_ = eigenvectors_ * exp_l.asDiagonal() * eigenvectors_.transpose();
}

Tensor SymmetricExponential::derivative(const Tensor& da) const {
  const Tensor local = eigenvectors_.transpose() * da * eigenvectors_;
  return eigenvectors_ * local.cwiseProduct(divided_differences_) * eigenvectors_.transpose();
}

Tensor rotation(const Vector3& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

bool all_finite(const Tensor& a) { return a.allFinite(); }

}  // namespace mfsoil
