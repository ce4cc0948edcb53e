#include "wmls/weight.hpp"

#include <fmt/format.h>

#include <Eigen/Core>

#include <cmath>
#include <stdexcept>
#include <string>

namespace mfsoil::wmls {

double Weight::operator()(double r, double h) const { return of_ratio(r / h, std::exp(-gamma)); }

double Weight::of_ratio(double q, double cut) const {
  if (!(q < 1.0)) return 0.0;
  switch (kind) {
    case WeightKind::truncated_gaussian:
      return std::exp(-gamma * q * q) - cut;  // (4.3), Gaussian reading
    case WeightKind::exponential:
      return std::exp(-gamma * q) - cut;  // (4.3) as printed, continuous at r = h
    case WeightKind::wendland_c2: {
      const double s = 1.0 - q;
      return s * s * s * s * (4.0 * q + 1.0);
    }
  }
  return 0.0;
}

void Weight::of_squared_ratios(std::span<double> q2) const {
  Eigen::Map<Eigen::ArrayXd> a(q2.data(), static_cast<Eigen::Index>(q2.size()));
  // Outside the support (and for NaN, which compares false, as in of_ratio) the weight is 0; select,
  // not a multiplication by a 0/1 mask, since NaN * 0 is NaN.
  const Eigen::Array<bool, Eigen::Dynamic, 1> inside = a < 1.0;
  const Eigen::ArrayXd s = inside.select(a, 0.0);
  const double cut = std::exp(-gamma);
  switch (kind) {
    case WeightKind::truncated_gaussian:
      a = inside.select((-gamma * s).exp() - cut, 0.0);  // (4.3), Gaussian reading
      return;
    case WeightKind::exponential:
      a = inside.select((-gamma * s.sqrt()).exp() - cut, 0.0);  // (4.3) as printed
      return;
    case WeightKind::wendland_c2: {
      const Eigen::ArrayXd q = s.sqrt();
      a = inside.select((1.0 - q).square().square() * (4.0 * q + 1.0), 0.0);
      return;
    }
  }
}

WeightKind weight_kind_from_name(std::string_view n) {
  if (n == "gaussian") return WeightKind::truncated_gaussian;
  if (n == "exponential") return WeightKind::exponential;
  if (n == "wendland") return WeightKind::wendland_c2;
  throw std::invalid_argument(
      fmt::format("unknown weight '{}' (expected gaussian, exponential or wendland)", std::string(n)));
}

std::string_view name(WeightKind kind) {
  switch (kind) {
    case WeightKind::truncated_gaussian: return "gaussian";
    case WeightKind::exponential: return "exponential";
    case WeightKind::wendland_c2: return "wendland";
  }
  return "?";
}

}  // namespace mfsoil::wmls
