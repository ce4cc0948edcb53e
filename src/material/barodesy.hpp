// Barodesy for sand, 2012 version, exactly as Sect. 3 of the paper (Kolymbas 2012):
//
//   T° = h(sigma) (f R0 + g T0) |D|                                           (3.1)
//   sigma = |T|,  X0 = X/|X|,  R = tr(D0) I + c1 exp(c2 D0)
//   f = c4 tr(D0) + c5 (e - e_c) + c6,  g = -c6,  h = sigma^c3
//   e_c = (1 + e_c0) exp(sigma^(1-c3) / (c4 (1 - c3))) - 1
//
// Stresses in kPa: the constants are fitted in kPa and the law is not unit-free (h = sigma^c3).
//
// Singular states, handled deliberately:
//  * |D| = 0: H is positively homogeneous of degree 1 in D, so H = 0. Its derivative there does not
//    exist (the directional derivative H(T, dD, e) is not linear in dD). stress_rate_tangent returns
//    the tangent for the direction of isotropic compression, D0 = -I/sqrt(3): the stiffest
//    response, a safe first Newton matrix for solvers that start from rest.
//  * sigma = |T| = 0: T0 is undefined but h = 0 with c3 > 0, and f R0 + g T0 is bounded, so H -> 0:
//    H = 0 and dH/dD = 0 exactly there. A stress-free sand stays stress-free (it is a fixed point of
//    the law), so every test starts from a positive stress.
//  * tension: barodesy is a law for cohesionless sand, defined for compressive stresses only (h and e_c
//    depend on |T| alone and would treat a tension like the compression of the same norm). A state whose
//    largest principal stress exceeds mfsoil::kTensionTolerance |T| (tension positive) is not admissible
//    (Material::inadmissible); a stress-free state (|T| = 0) is.
//  * |R| = 0 cannot happen for Hostun sand (R is negative definite for every D0); for other constants it
//    is guarded and reported as a MaterialError.
#pragma once

#include <array>
#include <map>
#include <string>

#include "material/material.hpp"

namespace mfsoil {

struct BarodesyParameters {
  double c1, c2, c3, c4, c5, c6, e_c0;

  static constexpr std::array<const char*, 7> kNames{"c1", "c2", "c3", "c4", "c5", "c6", "e_c0"};
  // Hostun sand, the set given in Sect. 3.
  static BarodesyParameters hostun() { return {-1.7637, -1.0249, 0.5517, -1174.0, -4175.0, 2218.0, 0.8703}; }
  // base with the named parameters replaced; throws MaterialError on an unknown name.
  static BarodesyParameters with(BarodesyParameters base, const std::map<std::string, double>& overrides);
  // Throws MaterialError naming (key()) the first parameter that makes no physical sense.
  void validate() const;
  std::map<std::string, double> as_map() const;
};

class Barodesy final : public Material {
 public:
  explicit Barodesy(const BarodesyParameters& p);  // validates p
  std::string name() const override { return "barodesy"; }
  std::optional<double> critical_void_ratio(const Tensor& T) const override { return critical_void_ratio(norm(T)); }
  Parameters parameters() const override;
  // Finite, e > 0, no tension.
  std::optional<MaterialError> inadmissible(const Tensor& T, double e, std::span<const double> q) const override;

  double critical_void_ratio(double sigma) const;
  // The asymptotic stress direction R0 reached under a proportional stretching direction D0.
  Tensor stress_direction(const Tensor& D) const;
  const BarodesyParameters& constants() const { return p_; }

 protected:
  Tensor rate(const Tensor& T, const Tensor& D, double e, const PointState& q) const override;
  Jacobian6 tangent(const Tensor& T, const Tensor& D, double e, const PointState& q, Tensor* H) const override;

 private:
  BarodesyParameters p_;
};

}  // namespace mfsoil
