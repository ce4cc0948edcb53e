#include "scenario/state_check.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <cmath>

#include "scenario/material_fields.hpp"
#include "scenario/scheme.hpp"

namespace mfsoil::scenario {

namespace {

// The first point of a named field whose value is not finite, or -1.
template <class Field, class Finite>
wmls::PointIndex first_non_finite(const Field& values, Finite finite) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!finite(values[i])) return static_cast<wmls::PointIndex>(i);
  return -1;
}

}  // namespace

std::optional<StateDefect> first_defect(const cloud::PointCloud& c, const Material& material) {
  const MaterialStates states(material, c);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const char* bad = nullptr;
    if (!c.position[i].allFinite()) bad = "position";
    else if (!c.velocity[i].allFinite()) bad = "velocity";
    else if (!all_finite(c.stress[i])) bad = "stress";
    else if (!std::isfinite(c.void_ratio[i])) bad = "void_ratio";
    else if (!std::isfinite(c.density[i])) bad = "density";
    const auto point = static_cast<wmls::PointIndex>(i);
    if (bad) return StateDefect{point, false, fmt::format("{} is not finite", bad)};
    if (const auto why = material.inadmissible(c.stress[i], c.void_ratio[i], states.at(i, 0.0).variables)) {
      // Principal stresses, compression positive, as the curves give them.
      const Vector3 sigma = -Eigen::SelfAdjointEigenSolver<Tensor>(c.stress[i], Eigen::EigenvaluesOnly).eigenvalues();
      return StateDefect{point, true, fmt::format("principal stresses ({:.6g}, {:.6g}, {:.6g}) kPa and e = {:.6g}: {}",
                                            sigma[0], sigma[1], sigma[2], c.void_ratio[i], why->what())};
    }
  }
  const auto finite_scalar = [](double v) { return std::isfinite(v); };
  const auto finite_array = [](const auto& v) { return v.allFinite(); };
  for (const auto& [name, v] : c.scalar_fields)
    if (const auto p = first_non_finite(v, finite_scalar); p >= 0) return StateDefect{p, false, name + " is not finite"};
  for (const auto& [name, v] : c.vector_fields)
    if (const auto p = first_non_finite(v, finite_array); p >= 0) return StateDefect{p, false, name + " is not finite"};
  for (const auto& [name, v] : c.tensor_fields)
    if (const auto p = first_non_finite(v, finite_array); p >= 0) return StateDefect{p, false, name + " is not finite"};
  return std::nullopt;
}

void check_state(const cloud::PointCloud& cloud, const Material& material, std::string_view when) {
  const auto defect = first_defect(cloud, material);
  if (!defect) return;
  throw StepFailure(defect->point, defect->finite ? fmt::format("impossible state {}: {}", when, defect->what)
                                                  : fmt::format("{} {}", defect->what, when));
}

}  // namespace mfsoil::scenario
