#include "wmls/boundary_correction.hpp"

namespace mfsoil::wmls {

void correct_boundary_gradient(Stencil& stencil, PointIndex centre, const Eigen::Vector3d& normal, double h,
                               double beta, const std::array<int, 3>& gradient_rows, int value_row) {
  if (beta == 0.0) return;
  const Eigen::Vector3d scaled = (beta / h) * normal;
  for (int k = 0; k < stencil.size(); ++k) {
    const double own = stencil.neighbours[static_cast<std::size_t>(k)] == centre ? 1.0 : 0.0;
    const double misfit = own - stencil.coefficients(value_row, k);
    for (int q = 0; q < 3; ++q) stencil.coefficients(gradient_rows[static_cast<std::size_t>(q)], k) += scaled[q] * misfit;
  }
}

}  // namespace mfsoil::wmls
