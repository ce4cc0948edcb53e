#include "material/material.hpp"

#include <fmt/format.h>

#include <cmath>

namespace mfsoil {

int components(StateVariable::Kind kind) {
  switch (kind) {
    case StateVariable::Kind::scalar: return 1;
    case StateVariable::Kind::symmetric_tensor: return 6;
    case StateVariable::Kind::tensor: return 9;
  }
  return 1;
}

StateVariable void_ratio_variable() {
  return {"e", StateVariable::Kind::scalar, "-", "void ratio V_pores / V_solids",
          "initial.e0 (mfsoil element: --e0); then the mass balance e' = (1 + e) tr D", 1.0, true};
}

std::vector<StateVariable> Material::state_variables() const { return {void_ratio_variable()}; }

std::vector<StateVariable> Material::own_state_variables() const {
  std::vector<StateVariable> own = state_variables();
  std::erase_if(own, [](const StateVariable& v) { return v.void_ratio; });
  return own;
}

std::size_t Material::state_size() const {
  std::size_t n = 0;
  for (const StateVariable& v : state_variables())
    if (!v.void_ratio) n += static_cast<std::size_t>(components(v.kind));
  return n;
}

void Material::initial_state(const Tensor& /*T*/, double /*e*/, std::span<double> q) const {
  for (double& x : q) x = 0.0;
}

void Material::state_rate(const Tensor&, const Tensor&, double, const PointState&, std::span<double> rate) const {
  if (!rate.empty())
    throw std::logic_error(fmt::format("material '{}' declares state variables but gives no rate of them", name()));
}

void Material::advance_state(const Tensor& T, const Tensor& D, const Tensor& W, double e, const PointState& q,
                             std::span<double> next) const {
  if (next.empty()) return;
  std::vector<double> r(next.size());
  state_rate(T, D, e, q, r);
  for (std::size_t i = 0; i < next.size(); ++i) next[i] = q.variables[i] + q.dt * r[i];
  // Tensorial variables turn with the material: the Jaumann terms, as for the stress.
  add_spin_terms(own_state_variables(), W, q.variables, q.dt, next);
}

void Material::increment(const Increment& in, IncrementResult& out) const {
  if (!(in.dt > 0)) throw std::logic_error("Material::increment: the increment's length must be positive");
  const Tensor D = in.strain / in.dt;
  const PointState q{in.variables, in.dt, in.point};
  Tensor H;
  out.tangent = tangent(in.stress, D, in.void_ratio, q, &H);
  out.stress = in.stress + in.dt * H;
  out.variables.resize(in.variables.size());
  advance_state(in.stress, D, in.spin / in.dt, in.void_ratio, q, out.variables);
  out.suggested_ratio = std::numeric_limits<double>::infinity();
}

std::optional<MaterialError> Material::inadmissible(const Tensor& T, double e, std::span<const double> q) const {
  if (!all_finite(T)) return MaterialError(fmt::format("{}: the stress is not finite", name()), "stress");
  if (!std::isfinite(e)) return MaterialError(fmt::format("{}: the void ratio is not finite", name()), "e");
  if (!(e > 0)) return MaterialError(fmt::format("{}: the void ratio e = {:.6g} is not positive", name(), e), "e");
  for (double x : q)
    if (!std::isfinite(x)) return MaterialError(fmt::format("{}: a state variable is not finite", name()), "state");
  return std::nullopt;
}

std::optional<MaterialError> tension(const std::string& law, const Tensor& T) {
  const double largest = Eigen::SelfAdjointEigenSolver<Tensor>(T, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
  if (largest > kTensionTolerance * norm(T))
    return MaterialError(fmt::format("{}: tension (a principal stress of {:.6g} kPa, compression positive): a law for "
                                     "cohesionless sand admits compressive stresses only",
                                     law, -largest),
                         "stress");
  return std::nullopt;
}

void add_spin_terms(const std::vector<StateVariable>& variables, const Tensor& W, std::span<const double> q,
                    double factor, std::span<double> out) {
  std::size_t at = 0;
  for (const StateVariable& v : variables) {
    const auto n = static_cast<std::size_t>(components(v.kind));
    if (v.kind == StateVariable::Kind::symmetric_tensor) {
      Sym6 c;
      for (std::size_t k = 0; k < 6; ++k) c[static_cast<int>(k)] = q[at + k];
      const Sym6 dc = to_components(spin_terms(W, from_components(c)));
      for (std::size_t k = 0; k < 6; ++k) out[at + k] += factor * dc[static_cast<int>(k)];
    } else if (v.kind == StateVariable::Kind::tensor) {
      Tensor A;
      for (std::size_t k = 0; k < 9; ++k) A(static_cast<int>(k / 3), static_cast<int>(k % 3)) = q[at + k];
      const Tensor dA = spin_terms(W, A);
      for (std::size_t k = 0; k < 9; ++k) out[at + k] += factor * dA(static_cast<int>(k / 3), static_cast<int>(k % 3));
    }
    at += n;
  }
}

Tensor material_stress_rate(const Material& m, const Tensor& T, const Tensor& velocity_gradient, double e,
                            const PointState& q, bool jaumann, Jacobian6* tangent) {
  const Tensor D = stretching(velocity_gradient);
  Tensor rate;
  if (tangent)
    *tangent = m.stress_rate_tangent(T, D, e, q, &rate);
  else
    rate = m.stress_rate(T, D, e, q);
  if (jaumann) rate += spin_terms(spin(velocity_gradient), T);
  return rate;
}

}  // namespace mfsoil
