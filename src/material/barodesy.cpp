#include "material/barodesy.hpp"

#include "material/registry.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <cmath>

namespace mfsoil {

BarodesyParameters BarodesyParameters::with(BarodesyParameters base, const std::map<std::string, double>& overrides) {
  double* fields[] = {&base.c1, &base.c2, &base.c3, &base.c4, &base.c5, &base.c6, &base.e_c0};
  for (const auto& [key, value] : overrides) {
    bool known = false;
    for (std::size_t i = 0; i < kNames.size(); ++i) {
      if (key == kNames[i]) {
        *fields[i] = value;
        known = true;
      }
    }
    if (!known) throw MaterialError(fmt::format("unknown barodesy parameter '{}' (known: c1..c6, e_c0)", key), key);
  }
  return base;
}

void BarodesyParameters::validate() const {
  auto reject = [](const char* key, double value, const char* why) {
    throw MaterialError(fmt::format("barodesy parameter {} = {}: {}", key, value, why), key);
  };
  const auto m = as_map();
  for (const auto& [key, value] : m)
    if (!std::isfinite(value)) reject(key.c_str(), value, "must be a finite number");
  if (!(c1 < 0)) reject("c1", c1, "must be < 0 (R must point into compression for compressive stretching)");
  if (!(c2 < 0)) reject("c2", c2, "must be < 0 (otherwise K0 >= 1 under oedometric compression)");
  if (!(c3 > 0 && c3 < 1)) reject("c3", c3, "must lie in (0, 1) (h = sigma^c3 and e_c contains 1/(1 - c3))");
  if (!(c4 < 0)) reject("c4", c4, "must be < 0 so that the critical void ratio e_c falls with stress");
  if (!(c5 < 0)) reject("c5", c5, "must be < 0 so that loose samples (e > e_c) contract and dense ones dilate");
  if (!(c6 > 0)) reject("c6", c6, "must be > 0 so that proportional paths are attracted to the direction R0");
  if (!(e_c0 > 0)) reject("e_c0", e_c0, "must be > 0 (critical void ratio at zero stress)");
}

std::map<std::string, double> BarodesyParameters::as_map() const {
  return {{"c1", c1}, {"c2", c2}, {"c3", c3}, {"c4", c4}, {"c5", c5}, {"c6", c6}, {"e_c0", e_c0}};
}

Barodesy::Barodesy(const BarodesyParameters& p) : p_(p) { p_.validate(); }

double Barodesy::critical_void_ratio(double sigma) const {
  return (1.0 + p_.e_c0) * std::exp(std::pow(sigma, 1.0 - p_.c3) / (p_.c4 * (1.0 - p_.c3))) - 1.0;
}

Tensor Barodesy::stress_direction(const Tensor& D) const {
  const Tensor D0 = D / norm(D);
  const Tensor R = D0.trace() * Tensor::Identity() + p_.c1 * symmetric_exp(p_.c2 * D0);
  return R / norm(R);
}

namespace {
const Tensor kIsotropicCompression = -Tensor::Identity() / std::sqrt(3.0);
}  // namespace

Parameters Barodesy::parameters() const {
  Parameters out;
  for (const auto& [k, v] : p_.as_map()) out[k] = v;
  return out;
}

std::optional<MaterialError> Barodesy::inadmissible(const Tensor& T, double e, std::span<const double> q) const {
  if (auto base = Material::inadmissible(T, e, q)) return base;
  return tension(name(), T);
}

Tensor Barodesy::rate(const Tensor& T, const Tensor& D, double e, const PointState& /*q*/) const {
  const double d_norm = norm(D);
  const double sigma = norm(T);
  if (d_norm == 0.0 || sigma == 0.0) return Tensor::Zero();
  const Tensor D0 = D / d_norm;
  const Tensor R = D0.trace() * Tensor::Identity() + p_.c1 * symmetric_exp(p_.c2 * D0);
  const double r_norm = norm(R);
  if (r_norm == 0.0) throw MaterialError("barodesy: |R| = 0 for this stretching direction; check c1, c2");
  const double f = p_.c4 * D0.trace() + p_.c5 * (e - critical_void_ratio(sigma)) + p_.c6;  // Sect. 3
  const double g = -p_.c6;
  const double h = std::pow(sigma, p_.c3);
  return h * (f * R / r_norm + g * T / sigma) * d_norm;  // (3.1)
}

Jacobian6 Barodesy::tangent(const Tensor& T, const Tensor& D, double e, const PointState& /*q*/, Tensor* H) const {
  Jacobian6 J = Jacobian6::Zero();
  const double sigma = norm(T);
  if (sigma == 0.0) {
    if (H) H->setZero();
    return J;
  }
  const double d_norm = norm(D);
  const Tensor D0 = d_norm == 0.0 ? kIsotropicCompression : Tensor(D / d_norm);

  const SymmetricExponential expo(p_.c2 * D0);
  const Tensor R = D0.trace() * Tensor::Identity() + p_.c1 * expo.value();
  const double r_norm = norm(R);
  if (r_norm == 0.0) throw MaterialError("barodesy: |R| = 0 for this stretching direction; check c1, c2");
  const Tensor R0 = R / r_norm;
  const double f = p_.c4 * D0.trace() + p_.c5 * (e - critical_void_ratio(sigma)) + p_.c6;
  const double g = -p_.c6;
  const double h = std::pow(sigma, p_.c3);
  const Tensor direction = f * R0 + g * T / sigma;
  if (H) *H = h * direction * d_norm;

  // Chain rule on H = h |D| (f R0 + g T0) for each independent component dD of D:
  //   d|D| = D0:dD,  dD0 = (dD - D0 d|D|)/|D|,  dR = tr(dD0) I + c1 c2 dexp(c2 D0)[dD0],
  //   dR0 = (dR - R0 (R0:dR))/|R|,  df = c4 tr(dD0).
  // |D| dD0 does not depend on |D|, so the tangent is homogeneous of degree 0 in D and is
  // evaluated at |D| = 1 when D = 0.
  for (int k = 0; k < 6; ++k) {
    const Tensor dD = unit_component(k);
    const double dn = double_contraction(D0, dD);
    const Tensor n_dD0 = dD - D0 * dn;  // |D| dD0
    const Tensor dR = n_dD0.trace() * Tensor::Identity() + p_.c1 * p_.c2 * expo.derivative(n_dD0);
    const Tensor dR0 = (dR - R0 * double_contraction(R0, dR)) / r_norm;
    const double df = p_.c4 * n_dD0.trace();
    J.col(k) = to_components(h * (dn * direction + df * R0 + f * dR0));
  }
  return J;
}

LawInfo barodesy_law() {
  LawInfo law;
  law.name = "barodesy";
  law.summary = "barodesy for sand, 2012 version (Kolymbas 2012), as Sect. 3 of the paper: T° = h (f R0 + g T0) |D|";
  const char* meaning[] = {"R = tr(D0) I + c1 exp(c2 D0): < 0",       "exponent in R: < 0 (sets K0)",
                           "h = sigma^c3: in (0, 1)",                   "f's dilatancy term c4 tr D0 and e_c: < 0",
                           "f's density term c5 (e - e_c): < 0",        "attraction of proportional paths: > 0",
                           "critical void ratio at zero stress: > 0"};
  for (std::size_t i = 0; i < BarodesyParameters::kNames.size(); ++i)
    law.parameters.push_back({BarodesyParameters::kNames[i], ParameterInfo::Kind::number, "-", meaning[i], std::nullopt});
  law.state_variables = {void_ratio_variable()};
  Preset hostun{"hostun", "barodesy with the constants of Hostun sand given in Sect. 3", {}};
  for (const auto& [k, v] : BarodesyParameters::hostun().as_map()) hostun.values[k] = v;
  law.presets = {hostun};
  law.make = [](const Parameters& p) {
    std::map<std::string, double> values;
    for (const char* key : BarodesyParameters::kNames) values[key] = number(p, key);
    return std::make_unique<Barodesy>(BarodesyParameters::with(BarodesyParameters::hostun(), values));
  };
  return law;
}

}  // namespace mfsoil
