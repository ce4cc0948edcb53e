#include <gtest/gtest.h>

#include <cmath>

#include "tensor/tensor.hpp"

namespace mfsoil {
namespace {

Tensor random_symmetric(int seed) {
  std::srand(static_cast<unsigned>(seed));
  const Tensor a = Tensor::Random();
  return 0.5 * (a + a.transpose());
}

TEST(Tensor, ComponentsRoundTrip) {
  const Tensor a = random_symmetric(1);
  EXPECT_EQ(from_components(to_components(a)), a);
}

TEST(Tensor, SymmetricExponentialMatchesEigenOnDiagonal) {
  const Tensor a = Vector3(-1.0, 0.3, 2.0).asDiagonal();
  const Tensor e = symmetric_exp(a);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(e(i, i), std::exp(a(i, i)), 1e-14 * std::exp(a(i, i)));
  EXPECT_NEAR(e(0, 1), 0.0, 1e-15);
}

TEST(Tensor, SymmetricExponentialIsObjective) {
  // exp(Q A Q^T) = Q exp(A) Q^T for any rotation Q.
  const Tensor a = random_symmetric(2);
  const Tensor q = rotation(Vector3(1, 2, 3), 0.7);
  EXPECT_LT((symmetric_exp(q * a * q.transpose()) - q * symmetric_exp(a) * q.transpose()).norm(), 1e-14);
}

// The Daleckii-Krein derivative against central differences, for distinct, repeated and nearly
// repeated eigenvalues (the triaxial path has D2 = D3 exactly). Central differences with step 1e-6 are
// accurate to about 1e-11 for entries of order one, so 1e-8 leaves a margin of 1000.
TEST(Tensor, SymmetricExponentialDerivativeMatchesFiniteDifferences) {
  const Tensor cases[] = {random_symmetric(3), Tensor(Vector3(-2, 1, 1).asDiagonal()),
                          Tensor(Vector3(-2, 1, 1 + 1e-9).asDiagonal()), Tensor::Identity()};
  for (const Tensor& a : cases) {
    const SymmetricExponential expo(a);
    for (int k = 0; k < 6; ++k) {
      const Tensor da = unit_component(k);
      const double step = 1e-6;
      const Tensor fd = (symmetric_exp(a + step * da) - symmetric_exp(a - step * da)) / (2 * step);
      EXPECT_LT((expo.derivative(da) - fd).norm(), 1e-8) << "component " << k << "\n" << a;
    }
  }
}

TEST(Tensor, VonMisesOfUniaxialStressIsItsMagnitude) {
  EXPECT_NEAR(von_mises(Tensor(Vector3(-7.0, 0, 0).asDiagonal())), 7.0, 1e-14);
  EXPECT_NEAR(von_mises(-3.0 * Tensor::Identity()), 0.0, 1e-14);
}

TEST(Tensor, StretchingAndSpinSplitTheVelocityGradient) {
  const Tensor l = Tensor::Random();
  EXPECT_LT((stretching(l) + spin(l) - l).norm(), 1e-15);
  EXPECT_LT((spin(l) + spin(l).transpose()).norm(), 1e-15);
}

}  // namespace
}  // namespace mfsoil
