// Tensors the material tests evaluate their laws at.
#pragma once

#include <cstdlib>

#include "tensor/tensor.hpp"

namespace mfsoil::test {

inline Tensor diag(double a, double b, double c) { return Tensor(Vector3(a, b, c).asDiagonal()); }

// A reproducible symmetric tensor of entries in [-1, 1].
inline Tensor random_symmetric(unsigned seed) {
  std::srand(seed);
  const Tensor a = Tensor::Random();
  return 0.5 * (a + a.transpose());
}

}  // namespace mfsoil::test
