#include "element/element_test.hpp"

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace mfsoil::element {

std::array<Control, 6> principal(const Control& c11, const Control& c22, const Control& c33) {
  return {c11, c22, c33, Control::stretching(0), Control::stretching(0), Control::stretching(0)};
}

namespace {

double quantity_of(const Tensor& T, const Tensor& E, PhaseEnd::Quantity q, double time) {
  switch (q) {
    case PhaseEnd::Quantity::AxialStrain: return -std::expm1(E(0, 0));
    case PhaseEnd::Quantity::AxialStress: return -T(0, 0);
    case PhaseEnd::Quantity::MeanStress: return -T.trace() / 3.0;
    case PhaseEnd::Quantity::DeviatorStress: return T(2, 2) - T(0, 0);
    case PhaseEnd::Quantity::ShearStrain: return 2.0 * E(0, 1);
    case PhaseEnd::Quantity::ShearStress: return T(0, 1);
    case PhaseEnd::Quantity::Duration: return time;
  }
  return 0;
}

}  // namespace

ElementRow observe(const ElementState& s) {
  ElementRow r;
  // "+ 0.0" turns the -0 of an unstrained state into 0 for the output
  r.eps1_log = -s.log_strain(0, 0) + 0.0;
  r.eps1 = -std::expm1(-r.eps1_log) + 0.0;
  r.eps_v = -std::expm1(s.log_strain.trace()) + 0.0;
  r.sigma = -s.stress.diagonal();
  r.q = r.sigma[0] - r.sigma[2];
  r.p = r.sigma.sum() / 3.0;
  r.gamma = 2.0 * s.log_strain(0, 1) + 0.0;
  r.tau = s.stress(0, 1) + 0.0;
  return r;
}

double end_quantity(const ElementState& s, PhaseEnd::Quantity q) { return quantity_of(s.stress, s.log_strain, q, s.time); }

ElementState initial_state(const Material& material, const Tensor& T, double e) {
  ElementState s;
  s.stress = T;
  s.void_ratio = e;
  s.state.resize(material.state_size());
  material.initial_state(T, e, s.state);
  return s;
}

namespace {

// The integrated variables y: T (6 components), ∫D (6), e, the law's state variables q.
constexpr int kStrain = 6, kVoid = 12, kState = 13;
using Vec = Eigen::VectorXd;

Vec pack(const ElementState& s) {
  Vec y(kState + static_cast<Eigen::Index>(s.state.size()));
  y.head<6>() = to_components(s.stress);
  y.segment<6>(kStrain) = to_components(s.log_strain);
  y[kVoid] = s.void_ratio;
  for (std::size_t k = 0; k < s.state.size(); ++k) y[kState + static_cast<Eigen::Index>(k)] = s.state[k];
  return y;
}

void unpack(const Vec& y, ElementState& s) {
  s.stress = from_components(y.head<6>());
  s.log_strain = from_components(y.segment<6>(kStrain));
  s.void_ratio = y[kVoid];
  s.state.assign(y.data() + kState, y.data() + y.size());
}

Tensor stress_of(const Vec& y) { return from_components(y.head<6>()); }
Tensor strain_of(const Vec& y) { return from_components(y.segment<6>(kStrain)); }
std::span<const double> state_of(const Vec& y) { return {y.data() + kState, static_cast<std::size_t>(y.size() - kState)}; }

// Dormand & Prince (1980) RK5(4)7M: fifth-order solution, fourth-order embedded error estimate, FSAL.
constexpr double a[7][6] = {{},
                            {1.0 / 5},
                            {3.0 / 40, 9.0 / 40},
                            {44.0 / 45, -56.0 / 15, 32.0 / 9},
                            {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
                            {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
                            {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
// fifth-order weights minus fourth-order weights: the error estimate
constexpr double e_weights[7] = {35.0 / 384 - 5179.0 / 57600, 0, 500.0 / 1113 - 7571.0 / 16695,
                                 125.0 / 192 - 393.0 / 640, -2187.0 / 6784 + 92097.0 / 339200,
                                 11.0 / 84 - 187.0 / 2100, -1.0 / 40};

class Driver {
 public:
  Driver(const Material& m, const IntegrationSettings& s, ElementResult& r)
      : material_(m), settings_(s), result_(r), variables_(m.own_state_variables()), scales_(m.state_size(), 1.0) {
    std::size_t at = 0;
    for (const StateVariable& v : variables_)
      for (int k = 0; k < components(v.kind); ++k) scales_[at++] = v.scale;
  }

  void set_phase_index(int i) { phase_index_ = i; }
  // Where the phase's time begins, for an incremental law's TIME(1).
  void set_phase_start(double t) { phase_start_ = t; }

  // The phase's controls with its target components turned into the rates that reach them at its end.
  void set_phase(const Phase& p, const Vec& y) {
    phase_ = &p;
    control_ = p.control;
    const Sym6 T = y.head<6>(), E = y.segment<6>(kStrain);
    for (int k = 0; k < 6; ++k) {
      Control& c = control_[static_cast<std::size_t>(k)];
      if (c.kind == Control::Kind::StrainTarget) c = Control::stretching((c.value - E[k]) / p.end.target);
      if (c.kind == Control::Kind::StressTarget) c = Control::stress_rate((c.value - T[k]) / p.end.target);
    }
    guess_ = Sym6::Zero();
    for (int k = 0; k < 6; ++k)
      if (!control_[static_cast<std::size_t>(k)].stress_controlled()) guess_[k] = control_[static_cast<std::size_t>(k)].value;
  }

  // The largest prescribed |D_k|: the strain-increment cap becomes a step cap through it.
  double prescribed_rate() const {
    double r = 0;
    for (const Control& c : control_)
      if (!c.stress_controlled()) r = std::max(r, std::abs(c.value));
    return r;
  }

  // dy/dt of a rate law: (H + W T - T W, D, (1 + e) tr D, q' + Jaumann terms), the stress-controlled D_k
  // from Newton. An incremental law has no rate: its strain rate only (for the step cap).
  Vec rate(const Vec& y) {
    ++result_.rate_evaluations;
    if (material_.incremental()) return strain_rate_only(y.size());
    Vec f = Vec::Zero(y.size());
    const Tensor T = stress_of(y);
    const double e = y[kVoid];
    const PointState q{state_of(y)};
    Tensor H;
    const Sym6 D = solve_stretching(T, e, q, H);
    const Tensor Dt = from_components(D);
    f.head<6>() = to_components(H + spin_terms(phase_->spin, T));
    f.segment<6>(kStrain) = D;
    f[kVoid] = void_ratio_rate(Dt, e);
    std::span<double> dq(f.data() + kState, static_cast<std::size_t>(f.size() - kState));
    material_.state_rate(T, Dt, e, q, dq);
    add_spin_terms(variables_, phase_->spin, q.variables, 1.0, dq);
    return f;
  }

  // One step of length h from y (at pseudo-time t) with k1 = rate(y): the new y, its rate (FSAL) and the
  // scaled error norm (<= 1: accept). A rate law: one Dormand-Prince step. An incremental law: two
  // increments of h/2, the error their difference to one of h; an increment the law refused is
  // `refused` with the law's message.
  struct Step {
    Vec y, k_end;
    double error = 0;
    std::optional<std::string> refused;
  };
  Step step(const Vec& y, const Vec& k1, double h, double t) {
    if (!material_.incremental()) return dormand_prince(y, k1, h);
    try {
      const Vec full = increment(y, h, t);
      const Vec half = increment(increment(y, 0.5 * h, t), 0.5 * h, t + 0.5 * h);
      // The stress, strain and void ratio measure the error: a UMAT's STATEV may hold counters or flags
      // whose halves never agree with the whole.
      Vec difference = half - full;
      difference.tail(difference.size() - kState).setZero();
      // Richardson: the increments err by O(h^2) each (D held over an increment, the spin terms taken at
      // its start), so 2 half - full errs by O(h^3) in the stress, strain and void ratio; the state
      // variables are the two halves' (a STATEV need not be a continuous quantity).
      Vec accepted = half;
      for (Eigen::Index k = 0; k < kState; ++k) accepted[k] = 2.0 * half[k] - full[k];
      return {accepted, strain_rate_only(y.size()), error_norm(difference, y, half), std::nullopt};
    } catch (const MaterialError& e) {
      return {y, k1, 1e10, std::string(e.what())};
    }
  }

 private:
  // The rate of an incremental law, as far as it has one: its strain rate, the last D solved for.
  Vec strain_rate_only(Eigen::Index size) const {
    Vec f(size);
    for (Eigen::Index k = 0; k < size; ++k) f[k] = k >= kStrain && k < kVoid ? guess_[k - kStrain] : 0.0;
    return f;
  }

  Step dormand_prince(const Vec& y, const Vec& k1, double h) {
    Vec k[7];
    k[0] = k1;
    for (int s = 1; s < 7; ++s) {
      Vec ys = y;
      for (int j = 0; j < s; ++j) ys += h * a[s][j] * k[j];
      k[s] = rate(ys);
    }
    Vec y_new = y;
    for (int j = 0; j < 6; ++j) y_new += h * a[6][j] * k[j];
    Vec err = Vec::Zero(y.size());
    for (int j = 0; j < 7; ++j) err += h * e_weights[j] * k[j];
    return {y_new, k[6], error_norm(err, y, y_new), std::nullopt};
  }

  // The largest error component relative to its scale and the tolerance.
  double error_norm(const Vec& err, const Vec& y, const Vec& y_new) const {
    const double tol = settings_.tolerance;
    const double stress_scale = tol * std::max(y.head<6>().norm(), y_new.head<6>().norm());
    const double strain_scale = tol * std::max({1e-3, y.segment<6>(kStrain).cwiseAbs().maxCoeff(),
                                                y_new.segment<6>(kStrain).cwiseAbs().maxCoeff()});
    const double void_scale = tol * (1.0 + std::abs(y[kVoid]));
    double error = std::max({err.head<6>().cwiseAbs().maxCoeff() / stress_scale,
                             err.segment<6>(kStrain).cwiseAbs().maxCoeff() / strain_scale, std::abs(err[kVoid]) / void_scale});
    for (Eigen::Index k = kState; k < y.size(); ++k) {
      const double scale = std::max({std::abs(y[k]), std::abs(y_new[k]), scales_[static_cast<std::size_t>(k - kState)]});
      error = std::max(error, std::abs(err[k]) / (tol * scale));
    }
    return error;
  }

  // One increment of an incremental law from y: the stress-controlled strain components by Newton on
  // its DDSDDE, the stress from the call, the void ratio by the mass balance (exact for constant D), the
  // state variables from the call.
  Vec increment(const Vec& y, double h, double t) {
    material_.set_time({t - phase_start_, t, phase_index_ + 1, result_.accepted_steps + 1});
    const Tensor T = stress_of(y);
    const double e = y[kVoid];
    const PointState q{state_of(y), h, 0};
    Tensor H;
    const Sym6 D = solve_stretching(T, e, q, H);
    const Tensor Dt = from_components(D);
    Vec out = y;
    out.head<6>() = to_components(T + h * (H + spin_terms(phase_->spin, T)));
    out.segment<6>(kStrain) += h * D;
    out[kVoid] = (1.0 + e) * std::exp(h * Dt.trace()) - 1.0;
    std::span<double> next(out.data() + kState, static_cast<std::size_t>(out.size() - kState));
    material_.advance_state(T, Dt, phase_->spin, e, q, next);
    return out;
  }

  // D_k of the stress-controlled components from H_k(T, D, e, q) + (W T - T W)_k = prescribed rate, by
  // Newton with backtracking; the previous solution is the first guess (the law is smooth along a
  // phase). H receives H(T, D, e, q) at the solution.
  Sym6 solve_stretching(const Tensor& T, double e, const PointState& q, Tensor& H) {
    int free[6], n = 0;
    Sym6 target = Sym6::Zero();
    const Sym6 spin_part = to_components(spin_terms(phase_->spin, T));
    for (int k = 0; k < 6; ++k) {
      const Control& c = control_[static_cast<std::size_t>(k)];
      if (c.stress_controlled()) {
        free[n++] = k;
        target[k] = c.value - spin_part[k];
      }
    }
    Sym6 D = guess_;
    if (n == 0) {
      H = material_.stress_rate(T, from_components(D), e, q);
      return D;
    }
    const auto residual = [&](const Tensor& h) {
      Eigen::VectorXd r(n);
      const Sym6 c = to_components(h);
      for (int k = 0; k < n; ++k) r[k] = c[free[k]] - target[free[k]];
      return r;
    };
    for (int iter = 0;; ++iter) {
      const Jacobian6 J = material_.stress_rate_tangent(T, from_components(D), e, q, &H);
      const Eigen::VectorXd r = residual(H);
      // The size of the terms that cancel in H (|dH/dD| |D|): near a stationary state H itself tends
      // to zero while their rounding does not, so convergence is judged against them.
      const double scale = std::max({H.norm(), J.norm() * D.norm(), target.norm(), 1e-300});
      if (r.norm() <= 1e-12 * scale) break;
      if (iter == 60)
        throw ElementFailure(fmt::format("stress control: Newton did not converge (residual {:.3g} kPa/s)", r.norm()));
      ++result_.newton_iterations;
      Eigen::MatrixXd Jff(n, n);
      for (int p = 0; p < n; ++p)
        for (int c = 0; c < n; ++c) Jff(p, c) = J(free[p], free[c]);
      const Eigen::VectorXd delta = Jff.fullPivLu().solve(-r);
      bool descended = false;
      double lambda = 1.0;
      for (int halving = 0; halving < 30 && !descended; ++halving, lambda *= 0.5) {
        Sym6 trial = D;
        for (int k = 0; k < n; ++k) trial[free[k]] += lambda * delta[k];
        const Tensor Ht = material_.stress_rate(T, from_components(trial), e, q);
        const Eigen::VectorXd rt = residual(Ht);
        if (rt.allFinite() && rt.norm() < (1 - 1e-4 * lambda) * r.norm()) D = trial, descended = true;
      }
      if (!descended) {
        if (r.norm() <= 1e-9 * scale) break;  // at the rounding floor of H: as good as it gets
        throw ElementFailure(fmt::format("stress control: Newton found no descent (residual {:.3g} kPa/s)", r.norm()));
      }
    }
    guess_ = D;
    return D;
  }

  const Material& material_;
  const IntegrationSettings& settings_;
  ElementResult& result_;
  std::vector<StateVariable> variables_;
  std::vector<double> scales_;  // of each state value
  const Phase* phase_ = nullptr;
  std::array<Control, 6> control_;
  Sym6 guess_ = Sym6::Zero();
  double phase_start_ = 0;
  int phase_index_ = 0;
};

// The state after a step must be one the law admits (Material::inadmissible): a void ratio that has
// left (0, ...), a sand in tension or a non-finite value ends the test before the step is accepted, the
// states before it kept, instead of curves that continue through impossible states. An incremental law
// (a UMAT) has judged its own increment.
void check_admissible(const Material& m, const Vec& y, int step) {
  if (m.incremental()) return;
  ElementState s;
  unpack(y, s);
  if (const auto bad = m.inadmissible(s.stress, s.void_ratio, s.state)) {
    const Vector3 sigma = -Eigen::SelfAdjointEigenSolver<Tensor>(s.stress, Eigen::EigenvaluesOnly).eigenvalues();
    throw ElementFailure(fmt::format("step {} would reach sigma = ({:.6g}, {:.6g}, {:.6g}) kPa, e = {:.6g}: {}", step,
                                     sigma[0], sigma[1], sigma[2], s.void_ratio, bad->what()));
  }
}

void check_phase(const Phase& p, std::size_t index) {
  bool driven = false;
  for (const auto& ctl : p.control) {
    if (!std::isfinite(ctl.value))
      throw std::invalid_argument(fmt::format("phase {} ('{}'): a control value is not finite", index + 1, p.label));
    const bool target = ctl.kind == Control::Kind::StrainTarget || ctl.kind == Control::Kind::StressTarget;
    if (target && p.end.quantity != PhaseEnd::Quantity::Duration)
      throw std::invalid_argument(
          fmt::format("phase {} ('{}'): a component with a target needs a phase of given duration", index + 1, p.label));
    driven |= target || ctl.value != 0;
  }
  driven |= !p.spin.isZero(0.0);
  if (!driven) throw std::invalid_argument(fmt::format("phase {} ('{}'): nothing drives it", index + 1, p.label));
  if (!std::isfinite(p.end.target) || !p.spin.allFinite())
    throw std::invalid_argument(fmt::format("phase {} ('{}'): the target is not finite", index + 1, p.label));
  if (p.end.quantity == PhaseEnd::Quantity::Duration && !(p.end.target > 0))
    throw std::invalid_argument(fmt::format("phase {} ('{}'): the duration must be > 0", index + 1, p.label));
}

}  // namespace

ElementResult run_element_test(const Material& material, const ElementState& given, const std::vector<Phase>& phases,
                               const IntegrationSettings& settings) {
  ElementState initial = given;
  if (initial.state.empty()) {
    initial.state.resize(material.state_size());
    material.initial_state(initial.stress, initial.void_ratio, initial.state);
  }
  if (!(settings.tolerance > 0 && settings.tolerance < 1))
    throw std::invalid_argument(fmt::format("integration tolerance = {}: must lie in (0, 1)", settings.tolerance));
  if (!(all_finite(initial.stress) && std::isfinite(initial.void_ratio)))
    throw std::invalid_argument("element test: the initial state is not finite");
  if (initial.state.size() != material.state_size())
    throw std::invalid_argument(fmt::format("element test: the initial state has {} state variables, material '{}' {}",
                                            initial.state.size(), material.name(), material.state_size()));
  if (const auto bad = material.inadmissible(initial.stress, initial.void_ratio, initial.state))
    throw std::invalid_argument(fmt::format("element test: the initial state: {}", bad->what()));
  for (std::size_t i = 0; i < phases.size(); ++i) check_phase(phases[i], i);

  ElementResult result;
  result.states.push_back(initial);
  Driver driver(material, settings, result);
  ElementState state = initial;
  Vec y = pack(state);
  int cuts = 0;  // refused increments in a row

  try {
    for (std::size_t ip = 0; ip < phases.size(); ++ip) {
      const Phase& phase = phases[ip];
      driver.set_phase(phase, y);
      driver.set_phase_index(static_cast<int>(ip));
      driver.set_phase_start(state.time);
      state.phase = static_cast<int>(ip);
      const bool timed = phase.end.quantity == PhaseEnd::Quantity::Duration;
      const double t_end = state.time + phase.end.target;  // of a timed phase
      const auto quantity = [&](const Vec& v) {
        return quantity_of(stress_of(v), strain_of(v), phase.end.quantity, 0.0);
      };
      // The phase runs until g = sign * (quantity - target) reaches 0 from below.
      const double sign = timed || quantity(y) < phase.end.target ? 1.0 : -1.0;
      const auto g = [&](const Vec& v) { return timed ? -1.0 : sign * (quantity(v) - phase.end.target); };
      if (g(y) >= 0) continue;  // already at the target

      const double max_rate = driver.prescribed_rate();
      const Vec y_start = y;
      Vec k1 = driver.rate(y);
      double h = settings.fixed_step > 0 ? settings.fixed_step : 1e-4 / std::max(max_rate, 1e-300);

      while (true) {
        if (result.accepted_steps + result.rejected_steps >= settings.max_steps)
          throw ElementFailure(fmt::format("more than {} steps", settings.max_steps));
        const double rate_now = std::max(max_rate, k1.segment<6>(kStrain).cwiseAbs().maxCoeff());
        if (settings.fixed_step <= 0 && rate_now > 0) h = std::min(h, settings.max_strain_increment / rate_now);
        if (timed) h = std::min(h, t_end - state.time);
        Driver::Step s = driver.step(y, k1, h, state.time);
        if (s.refused) {
          if (++cuts > settings.max_cuts)
            throw ElementFailure(fmt::format("the law refused {} increments in a row, the last of {:.3g} s: {}", cuts - 1,
                                             h, *s.refused));
          ++result.rejected_steps;
          h *= 0.25;
          continue;
        }
        cuts = 0;
        if (!s.y.allFinite()) {
          if (settings.fixed_step > 0) throw ElementFailure("non-finite state");
          s.error = 1e10;  // treat as a failed step and retry smaller
        }
        if (settings.fixed_step <= 0 && s.error > 1.0) {
          ++result.rejected_steps;
          const double order = material.incremental() ? 0.5 : 0.2;  // error ~ h^2 (doubled increments), h^5 (DP5)
          h *= std::max(0.2, 0.9 * std::pow(s.error, -order));
          if (h < 1e-14 * std::max(1.0, std::abs(state.time)))
            throw ElementFailure(fmt::format("step size underflow at t = {:.6g} s", state.time));
          continue;
        }
        // Where the step crosses the phase target or an output point, shorten it to land on it
        // (Illinois regula falsi on the step size; each trial is a full step from y).
        std::optional<double> event;
        bool ends_phase_event = false;
        auto output_g = [&](const Vec& v) -> std::optional<double> {
          if (settings.output_interval <= 0) return std::nullopt;
          const double e_now = -std::expm1(y[kStrain]);
          const double dir = (v[kStrain] < y[kStrain]) ? 1.0 : -1.0;  // axial shortening raises eps1
          const double next = dir > 0 ? (std::floor(e_now / settings.output_interval + 1e-9) + 1) * settings.output_interval
                                      : (std::ceil(e_now / settings.output_interval - 1e-9) - 1) * settings.output_interval;
          return dir * (-std::expm1(v[kStrain]) - next);
        };
        const bool ends_phase = timed ? h >= t_end - state.time : g(s.y) >= 0;
        const auto out_cross = output_g(s.y);
        if ((ends_phase && !timed) || (out_cross && *out_cross > 0)) {
          // Land on whichever comes first: solve for each crossing and take the shorter step.
          auto locate = [&](auto&& fn) {
            double lo = 0, hi = h, f_lo = fn(y), f_hi = fn(s.y);
            int side = 0;
            double t = hi;
            for (int it = 0; it < 100; ++it) {
              t = lo + (hi - lo) * f_lo / (f_lo - f_hi);
              const double ft = fn(driver.step(y, k1, t, state.time).y);
              if (std::abs(ft) <= 1e-13 * std::max(1.0, std::abs(phase.end.target)) || hi - lo < 1e-15 * h) break;
              if (ft < 0) {
                lo = t, f_lo = ft;
                if (side == -1) f_hi *= 0.5;
                side = -1;
              } else {
                hi = t, f_hi = ft;
                if (side == 1) f_lo *= 0.5;
                side = 1;
              }
            }
            return t;
          };
          double t_event = h;
          if (ends_phase && !timed) t_event = locate(g), ends_phase_event = true;
          if (out_cross && *out_cross > 0) {
            const double t_out = locate([&](const Vec& v) { return *output_g(v); });
            if (t_out < t_event) t_event = t_out, ends_phase_event = false;
          }
          event = t_event;
          s = driver.step(y, k1, *event, state.time);
          if (s.refused) throw ElementFailure(fmt::format("the law refused the increment that lands on the target: {}", *s.refused));
        }
        check_admissible(material, s.y, result.accepted_steps + 1);
        y = s.y;
        k1 = s.k_end;
        state.time = timed && ends_phase && !event ? t_end : state.time + (event ? *event : h);
        unpack(y, state);
        ++result.accepted_steps;
        const bool phase_done = (event && ends_phase_event) || (timed && ends_phase && !event);
        if (settings.output_interval <= 0 || event || phase_done) result.states.push_back(state);
        if (phase_done) break;
        if (settings.fixed_step <= 0 && !event) {
          const double order = material.incremental() ? 0.5 : 0.2;
          h *= std::min(5.0, 0.9 * std::pow(std::max(s.error, 1e-10), -order));
        }
        if ((y.segment<6>(kStrain) - y_start.segment<6>(kStrain)).cwiseAbs().maxCoeff() > phase.max_strain)
          throw ElementFailure(fmt::format("did not reach its target {:g} within a strain of {:g}", phase.end.target,
                                           phase.max_strain));
        if (norm(stress_of(y)) == 0)
          throw ElementFailure("the stress vanished (a stress-free sand carries no load)");
      }
    }
  } catch (const ElementFailure& f) {
    const Phase& p = phases[static_cast<std::size_t>(state.phase)];
    result.failure = fmt::format("element test, phase {} ('{}'), after {} steps: {}", state.phase + 1, p.label,
                                 result.accepted_steps, f.what());
  } catch (const MaterialError& f) {
    result.failure = fmt::format("element test, phase {}, after {} steps: {}", state.phase + 1, result.accepted_steps,
                                 f.what());
  }
  return result;
}

}  // namespace mfsoil::element
