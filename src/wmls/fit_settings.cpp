#include "wmls/fit_settings.hpp"

#include <algorithm>
#include <utility>

namespace mfsoil::wmls {

int FitSettings::degree_for(const std::vector<DifferentialOperator>& operators) const {
  int order = 0;
  for (const DifferentialOperator& op : operators) order = std::max(order, op.max_order());
  return std::max(degree, order);
}

StencilBuilder FitSettings::builder(std::vector<DifferentialOperator> operators, int dimension) const {
  const int p = degree_for(operators);
  StencilOptions options;
  options.weight = weight;
  return StencilBuilder(MonomialBasis(dimension, p), std::move(operators), options);
}

}  // namespace mfsoil::wmls
