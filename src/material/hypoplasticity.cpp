#include "material/hypoplasticity.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "material/registry.hpp"

namespace mfsoil {
namespace {

constexpr double kPi = 3.14159265358979323846;
const Tensor kIsotropicCompression = -Tensor::Identity() / std::sqrt(3.0);

Tensor apply(const Jacobian6& J, const Tensor& D) { return from_components(J * to_components(D)); }

}  // namespace

HypoplasticityParameters HypoplasticityParameters::hostun() {
  HypoplasticityParameters p;
  p.phi_c = 31.0;
  p.h_s = 1.0e6;
  p.n = 0.29;
  p.e_d0 = 0.61;
  p.e_c0 = 0.96;
  p.e_i0 = 1.09;
  p.alpha = 0.13;
  p.beta = 2.0;
  return p;
}

void HypoplasticityParameters::validate() const {
  const auto reject = [](const char* key, auto value, const char* why) {
    throw MaterialError(fmt::format("hypoplasticity parameter {} = {}: {}", key, value, why), key);
  };
  const std::pair<const char*, double> all[] = {{"phi_c", phi_c}, {"h_s", h_s},   {"n", n},     {"e_d0", e_d0},
                                                {"e_c0", e_c0},   {"e_i0", e_i0}, {"alpha", alpha}, {"beta", beta},
                                                {"R", R},         {"m_R", m_R},   {"m_T", m_T}, {"beta_r", beta_r},
                                                {"chi", chi}};
  for (const auto& [key, value] : all)
    if (!std::isfinite(value)) reject(key, value, "must be a finite number");
  if (!(phi_c > 0 && phi_c < 90)) reject("phi_c", phi_c, "must lie in (0, 90) degrees");
  if (!(h_s > 0)) reject("h_s", h_s, "must be > 0 (kPa)");
  if (!(n > 0 && n < 1)) reject("n", n, "must lie in (0, 1)");
  if (!(e_d0 > 0)) reject("e_d0", e_d0, "must be > 0");
  if (!(e_c0 > e_d0)) reject("e_c0", e_c0, "must exceed e_d0 (the critical state lies above the densest)");
  if (!(e_i0 > e_c0)) reject("e_i0", e_i0, "must exceed e_c0 (the loosest state lies above the critical)");
  if (!(alpha > 0)) reject("alpha", alpha, "must be > 0");
  if (!(beta >= 0)) reject("beta", beta, "must be >= 0");
  const double sin_phi = std::sin(phi_c * kPi / 180.0);
  const double a = std::sqrt(3.0) * (3.0 - sin_phi) / (2.0 * std::sqrt(2.0) * sin_phi);
  if (!(3.0 + a * a - std::sqrt(3.0) * a * std::pow((e_i0 - e_d0) / (e_c0 - e_d0), alpha) > 0))
    reject("alpha", alpha, "makes f_b's denominator 3 + a² - sqrt 3 a ((e_i0 - e_d0)/(e_c0 - e_d0))^alpha non-positive");
  if (!intergranular_strain) return;
  if (!(R > 0)) reject("R", R, "must be > 0 (the radius of the elastic range in strain)");
  if (!(m_T >= 1)) reject("m_T", m_T, "must be >= 1 (no softer than hypoplasticity after a 90° turn)");
  if (!(m_R >= m_T)) reject("m_R", m_R, "must be >= m_T (a reversal is stiffer than a 90° turn)");
  if (!(beta_r > 0)) reject("beta_r", beta_r, "must be > 0");
  if (!(chi > 0)) reject("chi", chi, "must be > 0");
  if (initial_intergranular_strain != "zero" && initial_intergranular_strain != "isotropic" &&
      initial_intergranular_strain != "axial")
    throw MaterialError(fmt::format("hypoplasticity parameter initial_intergranular_strain = \"{}\": must be \"zero\", "
                                    "\"isotropic\" or \"axial\"",
                                    initial_intergranular_strain),
                        "initial_intergranular_strain");
}

Hypoplasticity::Hypoplasticity(const HypoplasticityParameters& p) : p_(p) {
  p_.validate();
  const double sin_phi = std::sin(p_.phi_c * kPi / 180.0);
  a_ = std::sqrt(3.0) * (3.0 - sin_phi) / (2.0 * std::sqrt(2.0) * sin_phi);
  f_b_bracket_ = 3.0 + a_ * a_ - std::sqrt(3.0) * a_ * std::pow((p_.e_i0 - p_.e_d0) / (p_.e_c0 - p_.e_d0), p_.alpha);
}

Parameters Hypoplasticity::parameters() const {
  return {{"phi_c", p_.phi_c}, {"h_s", p_.h_s},     {"n", p_.n},         {"e_d0", p_.e_d0},
          {"e_c0", p_.e_c0},   {"e_i0", p_.e_i0},   {"alpha", p_.alpha}, {"beta", p_.beta},
          {"intergranular_strain", p_.intergranular_strain},              {"R", p_.R},
          {"m_R", p_.m_R},     {"m_T", p_.m_T},     {"beta_r", p_.beta_r}, {"chi", p_.chi},
          {"initial_intergranular_strain", p_.initial_intergranular_strain}};
}

namespace {
StateVariable intergranular_strain_variable(double R) {
  return {"intergranular_strain", StateVariable::Kind::symmetric_tensor, "-",
          "the intergranular strain delta of Niemunis & Herle (1997), |delta| <= R",
          "by initial_intergranular_strain: 0 (zero), -R I/sqrt 3 (isotropic), -R e1 (x) e1 (axial)", R, false};
}
}  // namespace

std::vector<StateVariable> Hypoplasticity::state_variables() const {
  if (!p_.intergranular_strain) return {void_ratio_variable()};
  return {void_ratio_variable(), intergranular_strain_variable(p_.R)};
}

void Hypoplasticity::initial_state(const Tensor& /*T*/, double /*e*/, std::span<double> q) const {
  if (!p_.intergranular_strain) return;
  Tensor delta = Tensor::Zero();
  if (p_.initial_intergranular_strain == "isotropic") delta = p_.R * kIsotropicCompression;
  if (p_.initial_intergranular_strain == "axial") delta(0, 0) = -p_.R;
  const Sym6 c = to_components(delta);
  for (int k = 0; k < 6; ++k) q[static_cast<std::size_t>(k)] = c[k];
}

double Hypoplasticity::limit_void_ratio(double e0, const Tensor& T) const {
  return e0 * std::exp(-std::pow(std::max(0.0, -T.trace()) / p_.h_s, p_.n));  // Bauer's law
}

std::optional<double> Hypoplasticity::critical_void_ratio(const Tensor& T) const { return limit_void_ratio(p_.e_c0, T); }

Hypoplasticity::Parts Hypoplasticity::parts(const Tensor& T, double e) const {
  const double tr = T.trace();
  if (!(tr < 0))
    throw MaterialError(fmt::format("hypoplasticity: tr T = {:.6g} kPa: the law needs a compressive mean stress", tr),
                        "stress");
  const Tensor t_hat = T / tr;
  const Tensor t_star = t_hat - Tensor::Identity() / 3.0;
  const double t_t = double_contraction(t_hat, t_hat);
  const double star = norm(t_star);
  const double tan_psi = std::sqrt(3.0) * star;
  double cos3 = 0.0;
  if (star > 1e-14) cos3 = std::clamp(-std::sqrt(6.0) * (t_star * t_star * t_star).trace() / std::pow(star, 3), -1.0, 1.0);
  const double inner = 2.0 + std::sqrt(2.0) * tan_psi * cos3;
  const double radicand = tan_psi * tan_psi / 8.0 + (2.0 - tan_psi * tan_psi) / inner;
  if (!(inner > 0 && radicand >= 0))
    throw MaterialError(fmt::format("hypoplasticity: the stress ratio (tan psi = {:.4g}) lies beyond the law's limit surface",
                                    tan_psi),
                        "stress");
  const double F = std::sqrt(radicand) - tan_psi / (2.0 * std::sqrt(2.0));

  const double e_i = limit_void_ratio(p_.e_i0, T), e_c = limit_void_ratio(p_.e_c0, T), e_d = limit_void_ratio(p_.e_d0, T);
  const double f_b = (p_.h_s / p_.n) * ((1.0 + e_i) / e_i) * std::pow(p_.e_i0 / p_.e_c0, p_.beta) *
                     std::pow(-tr / p_.h_s, 1.0 - p_.n) / f_b_bracket_;
  const double f_e = std::pow(e_c / e, p_.beta);
  const double f_d = std::pow(std::max(0.0, (e - e_d) / (e_c - e_d)), p_.alpha);
  const double c = f_b * f_e / t_t;
  Parts out;
  for (int k = 0; k < 6; ++k) {
    const Tensor dD = unit_component(k);
    out.L.col(k) = to_components(c * (F * F * dD + a_ * a_ * t_hat * double_contraction(t_hat, dD)));
  }
  out.N = c * f_d * a_ * F * (t_hat + t_star);
  return out;
}

Tensor Hypoplasticity::delta_of(const PointState& q) const {
  if (!p_.intergranular_strain) return Tensor::Zero();
  if (q.variables.size() != 6)
    throw std::logic_error(fmt::format("hypoplasticity with intergranular strain needs its 6 state variables, given {}",
                                       q.variables.size()));
  Sym6 c;
  for (int k = 0; k < 6; ++k) c[k] = q.variables[static_cast<std::size_t>(k)];
  return from_components(c);
}

namespace {
// rho = |delta| / R and the direction d = delta / |delta| (0 for delta = 0). rho is 1 on the boundary
// |delta| = R, which the evolution attracts: beyond it rho^beta_r > 1 takes delta back, so the
// integration's rounding cannot drift outwards. The stiffness takes rho at most 1.
std::pair<double, Tensor> mobilisation(const Tensor& delta, double R) {
  const double size = norm(delta);
  if (size == 0.0) return {0.0, Tensor::Zero()};
  return {size / R, delta / size};
}
}  // namespace

Tensor Hypoplasticity::rate(const Tensor& T, const Tensor& D, double e, const PointState& q) const {
  Tensor H;
  tangent(T, D, e, q, &H);
  return H;
}

Jacobian6 Hypoplasticity::tangent(const Tensor& T, const Tensor& D, double e, const PointState& q, Tensor* H) const {
  if (T.isZero(0.0)) {  // f_b -> 0 with the mean stress: a stress-free sand stays stress-free
    if (H) H->setZero();
    return Jacobian6::Zero();
  }
  const Parts P = parts(T, e);
  const Sym6 N = to_components(P.N);
  if (!p_.intergranular_strain) {
    const double d_norm = norm(D);
    const Tensor D0 = d_norm == 0.0 ? kIsotropicCompression : Tensor(D / d_norm);
    if (H) *H = apply(P.L, D) + P.N * d_norm;  // (VW96)
    Jacobian6 J = P.L;
    for (int k = 0; k < 6; ++k) J.col(k) += N * double_contraction(D0, unit_component(k));
    return J;
  }
  const auto [rho, d] = mobilisation(delta_of(q), p_.R);
  const double r_chi = std::pow(std::min(rho, 1.0), p_.chi);
  const double c_L = r_chi * p_.m_T + (1.0 - r_chi) * p_.m_R;
  const double d_D = double_contraction(d, D);
  const Sym6 L_d = P.L * to_components(d);
  // The tensor multiplying (d:D) in the branch of D.
  const Sym6 along = d_D > 0 ? Sym6(r_chi * ((1.0 - p_.m_T) * L_d + N)) : Sym6(r_chi * (p_.m_R - p_.m_T) * L_d);
  Jacobian6 J = c_L * P.L;
  for (int k = 0; k < 6; ++k) J.col(k) += along * double_contraction(d, unit_component(k));
  if (H) *H = from_components(J * to_components(D));  // M : D of the branch (Niemunis & Herle 1997)
  return J;
}

namespace {
// delta° of Niemunis & Herle (1997).
Tensor delta_rate(const Tensor& delta, const Tensor& D, double R, double beta_r) {
  const auto [rho, d] = mobilisation(delta, R);
  const double d_D = double_contraction(d, D);
  if (d_D > 0) return D - std::pow(rho, beta_r) * d * d_D;
  return D;
}
}  // namespace

void Hypoplasticity::state_rate(const Tensor& /*T*/, const Tensor& D, double /*e*/, const PointState& q,
                                std::span<double> rate) const {
  if (!p_.intergranular_strain) return;
  const Sym6 c = to_components(delta_rate(delta_of(q), D, p_.R, p_.beta_r));
  for (int k = 0; k < 6; ++k) rate[static_cast<std::size_t>(k)] = c[k];
}

void Hypoplasticity::advance_state(const Tensor& /*T*/, const Tensor& D, const Tensor& W, double /*e*/,
                                   const PointState& q, std::span<double> next) const {
  if (!p_.intergranular_strain) return;
  Tensor delta = delta_of(q);
  const double strain = norm(D) * q.dt;
  const int substeps = static_cast<int>(std::clamp(std::ceil(strain / (p_.R / 20.0)), 1.0, 1e5));
  const double h = q.dt / substeps;
  for (int s = 0; s < substeps; ++s) {
    delta += h * (delta_rate(delta, D, p_.R, p_.beta_r) + spin_terms(W, delta));
    // An Euler substep that turns delta on the boundary |delta| = R steps off it outwards, by
    // (h |D|)² / 2R; the exact evolution stays on it: back onto the boundary.
    const double size = norm(delta);
    if (size > p_.R) delta *= p_.R / size;
  }
  const Sym6 c = to_components(delta);
  for (int k = 0; k < 6; ++k) next[static_cast<std::size_t>(k)] = c[k];
}

std::optional<MaterialError> Hypoplasticity::inadmissible(const Tensor& T, double e, std::span<const double> q) const {
  if (auto base = Material::inadmissible(T, e, q)) return base;
  if (!(T.trace() < 0))
    return MaterialError(fmt::format("hypoplasticity: tr T = {:.6g} kPa: the law needs a compressive mean stress", T.trace()),
                         "stress");
  if (auto t = tension(name(), T)) return t;
  const double p = -T.trace() / 3.0;
  const double e_d = limit_void_ratio(p_.e_d0, T), e_i = limit_void_ratio(p_.e_i0, T);
  // 1e-6: an integration that follows a limit (isotropic compression on e_i, the boundary |delta| = R)
  // errs from it by its tolerance; a state farther out is not one the law has.
  if (e < e_d * (1 - 1e-6))
    return MaterialError(fmt::format("hypoplasticity: e = {:.6g} lies below the densest e_d = {:.6g} at p = {:.6g} kPa", e,
                                     e_d, p),
                         "e");
  if (e > e_i * (1 + 1e-6))
    return MaterialError(fmt::format("hypoplasticity: e = {:.6g} lies above the loosest e_i = {:.6g} at p = {:.6g} kPa", e,
                                     e_i, p),
                         "e");
  if (p_.intergranular_strain && q.size() == 6) {
    const PointState s{q};
    const double size = norm(delta_of(s));
    if (size > p_.R * (1 + 1e-6))
      return MaterialError(fmt::format("hypoplasticity: |intergranular strain| = {:.6g} exceeds R = {:.6g}", size, p_.R),
                           "intergranular_strain");
  }
  return std::nullopt;
}

LawInfo hypoplasticity_law() {
  using K = ParameterInfo::Kind;
  const HypoplasticityParameters d;
  LawInfo law;
  law.name = "hypoplasticity";
  law.summary = "hypoplasticity for sand after von Wolffersdorff (1996) with the intergranular strain of Niemunis & "
                "Herle (1997)";
  law.parameters = {
      {"phi_c", K::number, "deg", "critical friction angle", std::nullopt},
      {"h_s", K::number, "kPa", "granular hardness (Bauer's compression law)", std::nullopt},
      {"n", K::number, "-", "exponent of Bauer's compression law, in (0, 1)", std::nullopt},
      {"e_d0", K::number, "-", "densest void ratio at zero stress", std::nullopt},
      {"e_c0", K::number, "-", "critical void ratio at zero stress, > e_d0", std::nullopt},
      {"e_i0", K::number, "-", "loosest void ratio at zero stress, > e_c0", std::nullopt},
      {"alpha", K::number, "-", "exponent of f_d (peak friction of dense states)", std::nullopt},
      {"beta", K::number, "-", "exponent of f_e (stiffness of dense states)", std::nullopt},
      {"intergranular_strain", K::boolean, "-", "use the intergranular strain (false: VW96 alone)", d.intergranular_strain},
      {"R", K::number, "-", "radius of the intergranular strain's elastic range", d.R},
      {"m_R", K::number, "-", "stiffness factor after a reversal, >= m_T", d.m_R},
      {"m_T", K::number, "-", "stiffness factor after a 90° turn, >= 1", d.m_T},
      {"beta_r", K::number, "-", "evolution exponent of the intergranular strain", d.beta_r},
      {"chi", K::number, "-", "interpolation exponent of the stiffness", d.chi},
      {"initial_intergranular_strain", K::text, "-", "\"zero\", \"isotropic\" or \"axial\"", d.initial_intergranular_strain}};
  law.state_variables = {void_ratio_variable(), intergranular_strain_variable(d.R)};
  const HypoplasticityParameters hostun = HypoplasticityParameters::hostun();
  law.presets = {{"hypoplasticity-hostun",
                  "Hostun sand after Herle & Gudehus (1999), intergranular strain with Niemunis & Herle (1997)'s values",
                  {{"phi_c", hostun.phi_c},
                   {"h_s", hostun.h_s},
                   {"n", hostun.n},
                   {"e_d0", hostun.e_d0},
                   {"e_c0", hostun.e_c0},
                   {"e_i0", hostun.e_i0},
                   {"alpha", hostun.alpha},
                   {"beta", hostun.beta}}}};
  law.make = [](const Parameters& p) {
    HypoplasticityParameters h;
    h.phi_c = number(p, "phi_c");
    h.h_s = number(p, "h_s");
    h.n = number(p, "n");
    h.e_d0 = number(p, "e_d0");
    h.e_c0 = number(p, "e_c0");
    h.e_i0 = number(p, "e_i0");
    h.alpha = number(p, "alpha");
    h.beta = number(p, "beta");
    h.intergranular_strain = flag(p, "intergranular_strain");
    h.R = number(p, "R");
    h.m_R = number(p, "m_R");
    h.m_T = number(p, "m_T");
    h.beta_r = number(p, "beta_r");
    h.chi = number(p, "chi");
    h.initial_intergranular_strain = text(p, "initial_intergranular_strain");
    return std::make_unique<Hypoplasticity>(h);
  };
  return law;
}

}  // namespace mfsoil
