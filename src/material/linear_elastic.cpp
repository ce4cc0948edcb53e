#include "material/linear_elastic.hpp"

#include <fmt/format.h>

#include <cmath>

namespace mfsoil {

LinearElasticParameters LinearElasticParameters::with(const std::map<std::string, double>& overrides) {
  LinearElasticParameters p;
  for (const auto& [key, value] : overrides) {
    if (key == "E")
      p.youngs_modulus = value;
    else if (key == "nu")
      p.poisson_ratio = value;
    else
      throw MaterialError(fmt::format("unknown linear-elastic parameter '{}' (known: E, nu)", key));
  }
  return p;
}

void LinearElasticParameters::validate() const {
  if (!(std::isfinite(youngs_modulus) && youngs_modulus > 0))
    throw MaterialError(fmt::format("linear-elastic parameter E = {}: must be > 0 (kPa)", youngs_modulus));
  if (!(poisson_ratio > -1.0 && poisson_ratio < 0.5))
    throw MaterialError(fmt::format("linear-elastic parameter nu = {}: must lie in (-1, 0.5)", poisson_ratio));
}

double LinearElasticParameters::lame_lambda() const {
  return youngs_modulus * poisson_ratio / ((1 + poisson_ratio) * (1 - 2 * poisson_ratio));
}
double LinearElasticParameters::shear_modulus() const { return youngs_modulus / (2 * (1 + poisson_ratio)); }

LinearElastic::LinearElastic(const LinearElasticParameters& p) : p_(p) {
  p_.validate();
  // H is linear in D, so its columns are the responses to the six unit components.
  for (int k = 0; k < 6; ++k) tangent_.col(k) = to_components(stress_rate(Tensor::Zero(), unit_component(k), 0.0));
}

Tensor LinearElastic::stress_rate(const Tensor& /*T*/, const Tensor& D, double /*e*/) const {
  return p_.lame_lambda() * D.trace() * Tensor::Identity() + 2.0 * p_.shear_modulus() * D;
}

Jacobian6 LinearElastic::tangent(const Tensor& T, const Tensor& D, double e, Tensor* H) const {
  if (H) *H = stress_rate(T, D, e);
  return tangent_;
}

}  // namespace mfsoil
