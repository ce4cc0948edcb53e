#include "material/linear_elastic.hpp"

#include "material/registry.hpp"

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
      throw MaterialError(fmt::format("unknown linear-elastic parameter '{}' (known: E, nu)", key), key);
  }
  return p;
}

void LinearElasticParameters::validate() const {
  if (!(std::isfinite(youngs_modulus) && youngs_modulus > 0))
    throw MaterialError(fmt::format("linear-elastic parameter E = {}: must be > 0 (kPa)", youngs_modulus), "E");
  if (!(poisson_ratio > -1.0 && poisson_ratio < 0.5))
    throw MaterialError(fmt::format("linear-elastic parameter nu = {}: must lie in (-1, 0.5)", poisson_ratio), "nu");
}

double LinearElasticParameters::lame_lambda() const {
  return youngs_modulus * poisson_ratio / ((1 + poisson_ratio) * (1 - 2 * poisson_ratio));
}
double LinearElasticParameters::shear_modulus() const { return youngs_modulus / (2 * (1 + poisson_ratio)); }

LinearElastic::LinearElastic(const LinearElasticParameters& p) : p_(p) {
  p_.validate();
  // H is linear in D, so its columns are the responses to the six unit components.
  for (int k = 0; k < 6; ++k) tangent_.col(k) = to_components(rate(Tensor::Zero(), unit_component(k), 0.0, {}));
}

Tensor LinearElastic::rate(const Tensor& /*T*/, const Tensor& D, double /*e*/, const PointState& /*q*/) const {
  return p_.lame_lambda() * D.trace() * Tensor::Identity() + 2.0 * p_.shear_modulus() * D;
}

Jacobian6 LinearElastic::tangent(const Tensor& T, const Tensor& D, double e, const PointState& q, Tensor* H) const {
  if (H) *H = rate(T, D, e, q);
  return tangent_;
}

LawInfo linear_elastic_law() {
  const LinearElasticParameters d;
  LawInfo law;
  law.name = "linear-elastic";
  law.summary = "isotropic linear hypoelasticity T° = lambda tr(D) I + 2 G D: the check model of the solvers";
  law.parameters = {{"E", ParameterInfo::Kind::number, "kPa", "Young's modulus: > 0", d.youngs_modulus},
                    {"nu", ParameterInfo::Kind::number, "-", "Poisson's ratio: in (-1, 0.5)", d.poisson_ratio}};
  law.state_variables = {void_ratio_variable()};
  law.make = [](const Parameters& p) {
    return std::make_unique<LinearElastic>(LinearElasticParameters::with({{"E", number(p, "E")}, {"nu", number(p, "nu")}}));
  };
  return law;
}

}  // namespace mfsoil
