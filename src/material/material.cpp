#include "material/material.hpp"

#include <fmt/format.h>

#include <cmath>

#include "material/barodesy.hpp"
#include "material/linear_elastic.hpp"

namespace mfsoil {

std::optional<std::string> Material::inadmissible(const Tensor& T, double e) const {
  if (!all_finite(T) || !std::isfinite(e)) return "the state is not finite";
  if (!(e > 0)) return fmt::format("the void ratio e = {:.6g} is not positive", e);
  return std::nullopt;
}

Tensor material_stress_rate(const Material& m, const Tensor& T, const Tensor& velocity_gradient, double e,
                            bool jaumann) {
  const Tensor D = stretching(velocity_gradient);
  Tensor rate = m.stress_rate(T, D, e);
  if (jaumann) {
    const Tensor W = spin(velocity_gradient);
    rate += W * T - T * W;
  }
  return rate;
}

std::unique_ptr<Material> make_material(const std::string& name, const std::map<std::string, double>& parameters) {
  if (name == "hostun" || name == "barodesy") {
    if (name == "barodesy") {
      for (const char* key : BarodesyParameters::kNames)
        if (!parameters.count(key))
          throw MaterialError(fmt::format("material 'barodesy' needs parameter '{}' (or use 'hostun')", key));
    }
    return std::make_unique<Barodesy>(BarodesyParameters::with(BarodesyParameters::hostun(), parameters));
  }
  if (name == "linear-elastic") {
    return std::make_unique<LinearElastic>(LinearElasticParameters::with(parameters));
  }
  throw MaterialError(fmt::format("unknown material '{}' (known: hostun, barodesy, linear-elastic)", name));
}

}  // namespace mfsoil
