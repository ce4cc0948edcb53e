#include "homogeneous/homogeneous_scheme.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "scenario/apparatus.hpp"
#include "scenario/material_fields.hpp"

namespace mfsoil::homogeneous {

// The framework's types, which the step uses throughout.
using scenario::BoundaryConditions;
using scenario::Discretisation;
using scenario::MaterialStates;
using scenario::StepFailure;
using scenario::StepReport;

StepReport HomogeneousScheme::step(cloud::PointCloud& c, const Discretisation& ops, const BoundaryConditions& bc,
                                   double dt) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = c.size();
  StepReport report;
  const Tensor l = scenario::homogeneous_velocity_gradient(material_, c, bc, dt, &report.iterations, &report.residual);
  const MaterialStates states(material_, c);

  // The imposed affine velocity at every point.
  std::vector<Vector3> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vector3& x = c.position[i];
    v[i] = l * x;
  }
  // New state into temporaries: the cloud stays unchanged if any point fails.
  std::vector<Tensor> T(n), gradient(n);
  std::vector<double> e(n), rho(n);
  std::vector<double> component(n);
  for (std::size_t i = 0; i < n; ++i) {
    const wmls::Stencil& s = ops.stencils[i];
    Tensor L = Tensor::Zero();  // L_ab = d v_a / d x_b
    for (int j = 0; j < s.size(); ++j) {
      const Vector3& vj = v[static_cast<std::size_t>(s.neighbours[static_cast<std::size_t>(j)])];
      for (int b = 0; b < 3; ++b) L.col(b) += s.coefficients(Discretisation::gradient_rows[static_cast<std::size_t>(b)], j) * vj;
    }
    const Tensor& Tn = c.stress[i];
    gradient[i] = L;
    const double e_law = states.law_void_ratio(i, c.void_ratio[i]);
    T[i] = Tn + dt * material_stress_rate(material_, Tn, L, e_law, states.at(i, dt), jaumann_);
    T[i] = 0.5 * (T[i] + T[i].transpose());
    const double trD = L.trace();
    e[i] = c.void_ratio[i] + dt * (1.0 + c.void_ratio[i]) * trD;
    rho[i] = c.density[i] * (1.0 - dt * trD);
    if (!all_finite(T[i]) || !std::isfinite(e[i]) || !std::isfinite(rho[i]))
      throw StepFailure(static_cast<wmls::PointIndex>(i), fmt::format("homogeneous: non-finite state at point {}", i));
    if (!(e[i] > 0) || !(rho[i] > 0))
      throw StepFailure(static_cast<wmls::PointIndex>(i),
                        fmt::format("homogeneous: the void ratio would fall to {:.4g} at point {} (step too long?)", e[i], i));
  }
  states.advance(c, gradient, dt, jaumann_);
  for (std::size_t i = 0; i < n; ++i) {
    c.velocity[i] = v[i];
    c.stress[i] = T[i];
    c.void_ratio[i] = e[i];
    c.density[i] = rho[i];
  }
  report.seconds["update"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace mfsoil::homogeneous
