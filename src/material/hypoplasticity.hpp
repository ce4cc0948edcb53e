// Hypoplasticity for sand after von Wolffersdorff (1996), with the intergranular strain of Niemunis &
// Herle (1997). docs/materials.md gives the equations as implemented and their verification.
//
//   T° = f_b f_e / (T^:T^) [F² D + a² T^ (T^:D) + f_d a F (T^ + T^*) |D|] = L:D + N |D|        (VW96)
//   T^ = T / tr T,  T^* = T^ - I/3,  tan psi = sqrt 3 |T^*|,  cos 3θ = -sqrt 6 tr(T^*³) / (T^*:T^*)^(3/2)
//   F = sqrt(tan² psi / 8 + (2 - tan² psi) / (2 + sqrt 2 tan psi cos 3θ)) - tan psi / (2 sqrt 2)
//   a = sqrt 3 (3 - sin phi_c) / (2 sqrt 2 sin phi_c)
//   e_i, e_c, e_d = e_i0, e_c0, e_d0 exp(-(-tr T / h_s)^n)                                     (Bauer)
//   f_d = ((e - e_d) / (e_c - e_d))^alpha,  f_e = (e_c / e)^beta,
//   f_b = (h_s / n) ((1 + e_i) / e_i) (e_i0 / e_c0)^beta (-tr T / h_s)^(1 - n)
//         / [3 + a² - sqrt 3 a ((e_i0 - e_d0) / (e_c0 - e_d0))^alpha]
//
// Intergranular strain delta (a symmetric tensor state variable), rho = |delta| / R, d = delta / |delta|:
//   T° = [rho^chi m_T + (1 - rho^chi) m_R] L:D + rho^chi (1 - m_T) (L:d)(d:D) + rho^chi N (d:D)   (d:D > 0)
//   T° = [rho^chi m_T + (1 - rho^chi) m_R] L:D + rho^chi (m_R - m_T) (L:d)(d:D)                  (d:D <= 0)
//   delta° = D - rho^beta_r d (d:D)  (d:D > 0),   delta° = D  (d:D <= 0)
//
// Both forms are positively homogeneous of degree one in D (rate independent). Without intergranular
// strain, H is not differentiable at D = 0 (|D|); the tangent returned there is that of isotropic
// compression, as barodesy's. With it, H is piecewise linear in D and its tangent is M of the branch.
#pragma once

#include <string>

#include "material/material.hpp"

namespace mfsoil {

struct HypoplasticityParameters {
  double phi_c = 0, h_s = 0, n = 0, e_d0 = 0, e_c0 = 0, e_i0 = 0, alpha = 0, beta = 0;  // phi_c in degrees, h_s kPa
  bool intergranular_strain = true;
  // Niemunis & Herle (1997)'s typical values.
  double R = 1e-4, m_R = 5.0, m_T = 2.0, beta_r = 0.5, chi = 6.0;
  // delta at the start: "zero" (no strain history: the stiffest start), "isotropic" (-R I / sqrt 3:
  // fully mobilised by an isotropic compression, as after isotropic consolidation), "axial" (-R e1 (x) e1:
  // after an oedometric compression along e1).
  std::string initial_intergranular_strain = "isotropic";

  // Hostun sand (Herle & Gudehus 1999, docs/materials.md).
  static HypoplasticityParameters hostun();
  // Throws MaterialError naming (key()) the first parameter that makes no physical sense.
  void validate() const;
};

class Hypoplasticity final : public Material {
 public:
  explicit Hypoplasticity(const HypoplasticityParameters& p);  // validates p
  std::string name() const override { return "hypoplasticity"; }
  Parameters parameters() const override;
  std::vector<StateVariable> state_variables() const override;
  void initial_state(const Tensor& T, double e, std::span<double> q) const override;
  void state_rate(const Tensor& T, const Tensor& D, double e, const PointState& q, std::span<double> rate) const override;
  // Substeps delta so that each substep moves it by at most R / 20: a scheme's strain per step is
  // often larger than R, and one Euler step would overshoot |delta| = R.
  void advance_state(const Tensor& T, const Tensor& D, const Tensor& W, double e, const PointState& q,
                     std::span<double> next) const override;
  // Finite, tr T < 0 and no tension, e_d(p) <= e <= e_i(p), |delta| <= R.
  std::optional<MaterialError> inadmissible(const Tensor& T, double e, std::span<const double> q) const override;
  std::optional<double> critical_void_ratio(const Tensor& T) const override;

  // The limit void ratios e_d, e_c, e_i at the stress T (Bauer's compression law).
  double limit_void_ratio(double e0, const Tensor& T) const;
  const HypoplasticityParameters& constants() const { return p_; }
  // The hypoplastic parts at (T, e): L (as the Jacobian of L:D in the independent components of D) and N.
  struct Parts {
    Jacobian6 L;
    Tensor N;
  };
  Parts parts(const Tensor& T, double e) const;

 protected:
  Tensor rate(const Tensor& T, const Tensor& D, double e, const PointState& q) const override;
  Jacobian6 tangent(const Tensor& T, const Tensor& D, double e, const PointState& q, Tensor* H) const override;

 private:
  Tensor delta_of(const PointState& q) const;
  HypoplasticityParameters p_;
  double a_;         // from phi_c
  double f_b_bracket_;  // 3 + a² - sqrt 3 a ((e_i0 - e_d0)/(e_c0 - e_d0))^alpha
};

}  // namespace mfsoil
