#include "wmls/differential_operator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mfsoil::wmls {
namespace {
const char* const axis_name[3] = {"x", "y", "z"};

void check_axis(int axis) {
  if (axis < 0 || axis > 2) throw std::invalid_argument(fmt::format("axis must be 0, 1 or 2, got {}", axis));
}

double factorial(int n) {
  double f = 1.0;
  for (int k = 2; k <= n; ++k) f *= k;
  return f;
}
}  // namespace

DifferentialOperator DifferentialOperator::value() { return {{{1.0, {0, 0, 0}}}, "value"}; }

DifferentialOperator DifferentialOperator::derivative(const Exponents& order) {
  if (order[0] < 0 || order[1] < 0 || order[2] < 0) throw std::invalid_argument("negative derivative order");
  return {{{1.0, order}}, fmt::format("d[{},{},{}]", order[0], order[1], order[2])};
}

DifferentialOperator DifferentialOperator::first(int axis) {
  check_axis(axis);
  Exponents e{0, 0, 0};
  e[static_cast<std::size_t>(axis)] = 1;
  return {{{1.0, e}}, fmt::format("d/d{}", axis_name[axis])};
}

DifferentialOperator DifferentialOperator::second(int a, int b) {
  check_axis(a);
  check_axis(b);
  Exponents e{0, 0, 0};
  e[static_cast<std::size_t>(a)] += 1;
  e[static_cast<std::size_t>(b)] += 1;
  return {{{1.0, e}}, fmt::format("d2/d{}d{}", axis_name[a], axis_name[b])};
}

DifferentialOperator DifferentialOperator::laplacian(int dimension) {
  if (dimension < 1 || dimension > 3) throw std::invalid_argument("laplacian: dimension must be 1, 2 or 3");
  DifferentialOperator op{{}, "laplacian"};
  for (int k = 0; k < dimension; ++k) op.terms.push_back(second(k, k).terms.front());
  return op;
}

DifferentialOperator DifferentialOperator::normal_derivative(const Eigen::Vector3d& n) {
  DifferentialOperator op{{}, "normal derivative"};
  for (int k = 0; k < 3; ++k) {
    if (n[k] != 0.0) op.terms.push_back({n[k], first(k).terms.front().order});
  }
  return op;
}

int DifferentialOperator::max_order() const {
  int m = 0;
  for (const Term& t : terms) m = std::max(m, total_degree(t.order));
  return m;
}

void DifferentialOperator::basis_derivatives(const MonomialBasis& basis, double h, double* b) const {
  std::fill(b, b + basis.size(), 0.0);
  for (const Term& t : terms) {
    // Derivatives in a dimension the basis does not span are zero, as are orders above its degree.
    const int j = basis.index_of(t.order);
    if (j < 0) continue;
    double scale = factorial(t.order[0]) * factorial(t.order[1]) * factorial(t.order[2]);
    for (int q = 0; q < total_degree(t.order); ++q) scale /= h;
    b[j] += t.coefficient * scale;
  }
}

}  // namespace mfsoil::wmls
