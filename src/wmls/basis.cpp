#include "wmls/basis.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace mfsoil::wmls {

MonomialBasis::MonomialBasis(int dimension, int degree) : dimension_(dimension), degree_(degree) {
  if (dimension < 1 || dimension > 3) {
    throw std::invalid_argument(fmt::format("WMLS basis dimension must be 1, 2 or 3, got {}", dimension));
  }
  if (degree < 0) throw std::invalid_argument(fmt::format("WMLS basis degree must be >= 0, got {}", degree));
  for (int d = 0; d <= degree; ++d) {
    for (int i = d; i >= 0; --i) {
      if (dimension == 1) {
        if (i == d) exponents_.push_back({i, 0, 0});
        continue;
      }
      for (int j = d - i; j >= 0; --j) {
        const int k = d - i - j;
        if (dimension == 2 && k != 0) continue;
        exponents_.push_back({i, j, k});
      }
    }
  }
}

int MonomialBasis::index_of(const Exponents& e) const {
  for (int j = 0; j < size(); ++j) {
    if (exponents_[static_cast<std::size_t>(j)] == e) return j;
  }
  return -1;
}

void MonomialBasis::evaluate(const Eigen::Vector3d& xi, double* values) const {
  // Powers of each coordinate up to the degree once, then one product per monomial.
  constexpr int max_table = 16;
  if (degree_ >= max_table) {  // very high degrees: repeated products, no table
    for (std::size_t j = 0; j < exponents_.size(); ++j) {
      double v = 1.0;
      for (int c = 0; c < 3; ++c) {
        for (int k = 0; k < exponents_[j][c]; ++k) v *= xi[c];
      }
      values[j] = v;
    }
    return;
  }
  double power[3][max_table];
  for (int c = 0; c < 3; ++c) {
    power[c][0] = 1.0;
    for (int k = 1; k <= degree_; ++k) power[c][k] = power[c][k - 1] * xi[c];
  }
  for (std::size_t j = 0; j < exponents_.size(); ++j) {
    const Exponents& e = exponents_[j];
    values[j] = power[0][e[0]] * power[1][e[1]] * power[2][e[2]];
  }
}

}  // namespace mfsoil::wmls
