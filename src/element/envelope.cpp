#include "element/envelope.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace mfsoil::element {

std::vector<EnvelopePoint> response_envelope(const Material& m, const ElementState& given, int directions) {
  if (directions < 4) throw std::invalid_argument(fmt::format("directions = {}: give at least 4", directions));
  ElementState state = given;
  if (state.state.empty()) {
    state.state.resize(m.state_size());
    m.initial_state(state.stress, state.void_ratio, state.state);
  }
  if (const auto bad = m.inadmissible(state.stress, state.void_ratio, state.state))
    throw std::invalid_argument(fmt::format("response envelope: the state: {}", bad->what()));
  constexpr double kPi = 3.14159265358979323846;
  // A UMAT answers over an increment: 1e-5 of strain, small against any law's nonlinearity along it.
  const PointState q{state.state, m.incremental() ? 1e-5 : 0.0, 0};
  std::vector<EnvelopePoint> out;
  for (int k = 0; k < directions; ++k) {
    const double a = 2 * kPi * k / directions;
    Tensor D = Tensor::Zero();
    D.diagonal() << std::cos(a), std::sin(a) / std::sqrt(2.0), std::sin(a) / std::sqrt(2.0);
    out.push_back({a, D, m.stress_rate(state.stress, D, state.void_ratio, q)});
  }
  return out;
}

}  // namespace mfsoil::element
