// Weight functions w(r, h) of the WMLS error (4.1): r = |x_j - x_c| is the distance of a neighbour from
// the centre, h the smoothing length (the radius of influence). All vanish for r >= h, are continuous
// there, and equal 1 - exp(-gamma) or 1 at r = 0; only ratios of weights matter to a stencil.
#pragma once

#include <span>
#include <string_view>

namespace mfsoil::wmls {

enum class WeightKind {
  // Our reading of (4.3), the default: exp(-gamma (r/h)^2) - exp(-gamma), the truncated Gaussian of
  // Tiwari et al. 2007 shifted to be continuous at r = h (docs/wmls.md explains the reading).
  truncated_gaussian,
  // (4.3) as printed, with its second term made continuous: exp(-gamma r/h) - exp(-gamma).
  exponential,
  // Wendland's C2 function (1 - q)^4 (4 q + 1), q = r/h: smooth, no parameter; gamma is ignored.
  wendland_c2,
};

struct Weight {
  WeightKind kind = WeightKind::truncated_gaussian;
  // Decay rate of the two exponential kinds; gamma = 6 follows the paper (Sect. 4.2).
  double gamma = 6.0;

  double operator()(double r, double h) const;  // (4.3); 0 for r >= h
  // The same as a function of q = r / h, with cut = exp(-gamma) computed once by the caller (hot loop).
  double of_ratio(double q, double cut) const;
  // In place, q2_j = (r_j / h)^2 replaced by w: all neighbours of a stencil at once, with Eigen's
  // vectorised exp and sqrt (a stencil builder spent a fifth of its time in scalar exp and sqrt; the
  // Gaussian needs no sqrt at all); equal to of_ratio to a few ulp.
  void of_squared_ratios(std::span<double> q2) const;
};

// "gaussian", "exponential", "wendland" (for command-line options); throws std::invalid_argument.
WeightKind weight_kind_from_name(std::string_view name);
std::string_view name(WeightKind kind);

}  // namespace mfsoil::wmls
