#include "element/element_test.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace mfsoil::element {

ElementRow observe(const ElementState& s) {
  ElementRow r;
  // "+ 0.0" turns the -0 of an unstrained state into 0 for the output
  r.eps1_log = -s.log_strain[0] + 0.0;
  r.eps1 = -std::expm1(-r.eps1_log) + 0.0;
  r.eps_v = -std::expm1(s.log_strain.sum()) + 0.0;
  r.sigma = -s.stress;
  r.q = r.sigma[0] - r.sigma[2];
  r.p = r.sigma.sum() / 3.0;
  return r;
}

double end_quantity(const ElementState& s, PhaseEnd::Quantity q) {
  switch (q) {
    case PhaseEnd::Quantity::AxialStrain: return -std::expm1(s.log_strain[0]);
    case PhaseEnd::Quantity::AxialStress: return -s.stress[0];
    case PhaseEnd::Quantity::MeanStress: return -s.stress.sum() / 3.0;
  }
  return 0;
}

namespace {

// The integrated variables: principal stresses, log strains, void ratio.
using Vec7 = Eigen::Matrix<double, 7, 1>;

Vec7 pack(const ElementState& s) {
  Vec7 y;
  y << s.stress, s.log_strain, s.void_ratio;
  return y;
}

void unpack(const Vec7& y, ElementState& s) {
  s.stress = y.head<3>();
  s.log_strain = y.segment<3>(3);
  s.void_ratio = y[6];
}

// Dormand & Prince (1980) RK5(4)7M: fifth-order solution, fourth-order embedded error estimate, FSAL.
constexpr double c[7] = {0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1, 1};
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
  Driver(const Material& m, const IntegrationSettings& s, ElementResult& r) : material_(m), settings_(s), result_(r) {}

  void set_phase(const Phase& p) {
    phase_ = &p;
    stretching_guess_ = Vector3::Zero();
    for (int i = 0; i < 3; ++i)
      if (p.control[i].kind == PrincipalControl::Kind::Stretching) stretching_guess_[i] = p.control[i].value;
  }

  // dy/dt: (H_ii, D_ii, (1 + e) tr D) with the stress-controlled D_ii from Newton.
  Vec7 rate(const Vec7& y) {
    ++result_.rate_evaluations;
    const Tensor T = Tensor(y.head<3>().asDiagonal());
    const double e = y[6];
    const Vector3 D = solve_stretching(T, e);
    const Tensor Dt = Tensor(D.asDiagonal());
    const Tensor H = material_.stress_rate(T, Dt, e);
    Vec7 f;
    f << H.diagonal(), D, void_ratio_rate(Dt, e);
    return f;
  }

  // One Dormand-Prince step of size h from y with k1 = f(y); returns the new y, its rate (FSAL) and
  // the scaled error norm (<= 1: accept).
  struct Step {
    Vec7 y, k_end;
    double error;
  };
  Step step(const Vec7& y, const Vec7& k1, double h) {
    Vec7 k[7];
    k[0] = k1;
    for (int s = 1; s < 7; ++s) {
      Vec7 ys = y;
      for (int j = 0; j < s; ++j) ys += h * a[s][j] * k[j];
      k[s] = rate(ys);
    }
    Vec7 y_new = y;
    for (int j = 0; j < 6; ++j) y_new += h * a[6][j] * k[j];
    Vec7 err = Vec7::Zero();
    for (int j = 0; j < 7; ++j) err += h * e_weights[j] * k[j];
    const double tol = settings_.tolerance;
    const double stress_scale = tol * std::max(y.head<3>().norm(), y_new.head<3>().norm());
    const double strain_scale =
        tol * std::max({1e-3, y.segment<3>(3).cwiseAbs().maxCoeff(), y_new.segment<3>(3).cwiseAbs().maxCoeff()});
    const double void_scale = tol * (1.0 + std::abs(y[6]));
    const double error = std::max({err.head<3>().cwiseAbs().maxCoeff() / stress_scale,
                                   err.segment<3>(3).cwiseAbs().maxCoeff() / strain_scale, std::abs(err[6]) / void_scale});
    return {y_new, k[6], error};
  }

  const Phase& phase() const { return *phase_; }

 private:
  // D_ii of the stress-controlled directions from H_ii(T, D, e) = prescribed rate, by Newton with
  // backtracking; the previous solution is the first guess (the law is smooth along a phase).
  Vector3 solve_stretching(const Tensor& T, double e) {
    int free[3], n = 0;
    Vector3 target = Vector3::Zero();
    for (int i = 0; i < 3; ++i) {
      if (phase_->control[i].kind == PrincipalControl::Kind::StressRate) {
        free[n++] = i;
        target[i] = phase_->control[i].value;
      }
    }
    Vector3 D = stretching_guess_;
    if (n == 0) return D;
    auto residual = [&](const Vector3& d, Tensor* H) {
      Tensor h = material_.stress_rate(T, Tensor(d.asDiagonal()), e);
      if (H) *H = h;
      Eigen::VectorXd r(n);
      for (int k = 0; k < n; ++k) r[k] = h(free[k], free[k]) - target[free[k]];
      return r;
    };
    Tensor H;
    Eigen::VectorXd r = residual(D, &H);
    for (int iter = 0; iter < 60; ++iter) {
      const Jacobian6 J = material_.stress_rate_tangent(T, Tensor(D.asDiagonal()), e);
      // The size of the terms that cancel in H (|dH/dD| |D|): near a stationary state H itself tends
      // to zero while their rounding does not, so convergence is judged against them.
      const double scale = std::max({H.norm(), J.norm() * D.norm(), target.norm(), 1e-300});
      if (r.norm() <= 1e-12 * scale) break;
      ++result_.newton_iterations;
      Eigen::MatrixXd Jff(n, n);
      for (int p = 0; p < n; ++p)
        for (int q = 0; q < n; ++q) Jff(p, q) = J(free[p], free[q]);
      const Eigen::VectorXd delta = Jff.fullPivLu().solve(-r);
      bool descended = false;
      double lambda = 1.0;
      for (int halving = 0; halving < 30 && !descended; ++halving, lambda *= 0.5) {
        Vector3 trial = D;
        for (int k = 0; k < n; ++k) trial[free[k]] += lambda * delta[k];
        Tensor Ht;
        const Eigen::VectorXd rt = residual(trial, &Ht);
        if (rt.allFinite() && rt.norm() < (1 - 1e-4 * lambda) * r.norm()) D = trial, r = rt, H = Ht, descended = true;
      }
      if (!descended) {
        if (r.norm() <= 1e-9 * scale) break;  // at the rounding floor of H: as good as it gets
        throw ElementFailure(fmt::format("stress control: Newton found no descent (residual {:.3g} kPa/s)", r.norm()));
      }
      if (iter == 59)
        throw ElementFailure(fmt::format("stress control: Newton did not converge (residual {:.3g} kPa/s)", r.norm()));
    }
    stretching_guess_ = D;
    return D;
  }

  const Material& material_;
  const IntegrationSettings& settings_;
  ElementResult& result_;
  const Phase* phase_ = nullptr;
  Vector3 stretching_guess_ = Vector3::Zero();
};

// The state after an accepted step must be one the law admits (Material::inadmissible): a void ratio
// that has left (0, ...), a sand in tension or a non-finite value ends the test there, the states before
// it kept, instead of curves that continue through impossible states.
void check_admissible(const Material& m, const Vec7& y, int step) {
  const auto why = m.inadmissible(Tensor(y.head<3>().asDiagonal()), y[6]);
  if (why)
    throw ElementFailure(fmt::format("step {} would reach sigma = ({:.6g}, {:.6g}, {:.6g}) kPa, e = {:.6g}: {}", step,
                                     -y[0], -y[1], -y[2], y[6], *why));
}

void check_phase(const Phase& p, std::size_t index) {
  bool driven = false;
  for (const auto& ctl : p.control) {
    if (!std::isfinite(ctl.value))
      throw std::invalid_argument(fmt::format("phase {} ('{}'): a control value is not finite", index + 1, p.label));
    driven |= ctl.kind == PrincipalControl::Kind::Stretching && ctl.value != 0;
    driven |= ctl.kind == PrincipalControl::Kind::StressRate && ctl.value != 0;
  }
  if (!driven) throw std::invalid_argument(fmt::format("phase {} ('{}'): nothing drives it", index + 1, p.label));
  if (!std::isfinite(p.end.target))
    throw std::invalid_argument(fmt::format("phase {} ('{}'): the target is not finite", index + 1, p.label));
}

}  // namespace

ElementResult run_element_test(const Material& material, const ElementState& initial, const std::vector<Phase>& phases,
                               const IntegrationSettings& settings) {
  if (!(settings.tolerance > 0 && settings.tolerance < 1))
    throw std::invalid_argument(fmt::format("integration tolerance = {}: must lie in (0, 1)", settings.tolerance));
  if (!(initial.stress.allFinite() && std::isfinite(initial.void_ratio)))
    throw std::invalid_argument("element test: the initial state is not finite");
  if (const auto why = material.inadmissible(Tensor(initial.stress.asDiagonal()), initial.void_ratio))
    throw std::invalid_argument(fmt::format("element test: the initial state is not admissible: {}", *why));
  for (std::size_t i = 0; i < phases.size(); ++i) check_phase(phases[i], i);

  ElementResult result;
  result.states.push_back(initial);
  Driver driver(material, settings, result);
  ElementState state = initial;
  Vec7 y = pack(state);

  try {
    for (std::size_t ip = 0; ip < phases.size(); ++ip) {
      const Phase& phase = phases[ip];
      driver.set_phase(phase);
      state.phase = static_cast<int>(ip);
      const auto quantity = [&](const Vec7& v) {
        ElementState s = state;
        unpack(v, s);
        return end_quantity(s, phase.end.quantity);
      };
      // The phase runs until g = sign * (quantity - target) reaches 0 from below.
      const double sign = quantity(y) < phase.end.target ? 1.0 : -1.0;
      const auto g = [&](const Vec7& v) { return sign * (quantity(v) - phase.end.target); };
      if (g(y) >= 0) continue;  // already at the target

      double max_rate = 0;  // largest prescribed |D_ii|, to turn the strain-increment cap into a step cap
      for (const auto& ctl : phase.control)
        if (ctl.kind == PrincipalControl::Kind::Stretching) max_rate = std::max(max_rate, std::abs(ctl.value));
      const Vec7 y_start = y;
      Vec7 k1 = driver.rate(y);
      double h = settings.fixed_step > 0 ? settings.fixed_step : 1e-4 / std::max(max_rate, 1e-300);

      while (true) {
        if (result.accepted_steps + result.rejected_steps >= settings.max_steps)
          throw ElementFailure(fmt::format("more than {} steps", settings.max_steps));
        const double rate_now = std::max(max_rate, k1.segment<3>(3).cwiseAbs().maxCoeff());
        if (settings.fixed_step <= 0 && rate_now > 0) h = std::min(h, settings.max_strain_increment / rate_now);
        Driver::Step s = driver.step(y, k1, h);
        if (!s.y.allFinite()) {
          if (settings.fixed_step > 0) throw ElementFailure("non-finite state");
          s.error = 1e10;  // treat as a failed step and retry smaller
        }
        if (settings.fixed_step <= 0 && s.error > 1.0) {
          ++result.rejected_steps;
          h *= std::max(0.2, 0.9 * std::pow(s.error, -0.2));
          if (h < 1e-14 * std::max(1.0, std::abs(state.time)))
            throw ElementFailure(fmt::format("step size underflow at t = {:.6g} s", state.time));
          continue;
        }
        // Where the step crosses the phase target or an output point, shorten it to land on it
        // (Illinois regula falsi on the step size; each trial is a full step from y).
        std::optional<double> event;
        double g_event = 0;  // the function whose root ends the step
        auto output_g = [&](const Vec7& v) -> std::optional<double> {
          if (settings.output_interval <= 0) return std::nullopt;
          const double e_now = -std::expm1(y[3]);
          const double dir = (v[3] < y[3]) ? 1.0 : -1.0;  // axial shortening raises eps1
          const double next = dir > 0 ? (std::floor(e_now / settings.output_interval + 1e-9) + 1) * settings.output_interval
                                      : (std::ceil(e_now / settings.output_interval - 1e-9) - 1) * settings.output_interval;
          return dir * (-std::expm1(v[3]) - next);
        };
        const bool ends_phase = g(s.y) >= 0;
        const auto out_cross = output_g(s.y);
        if (ends_phase || (out_cross && *out_cross > 0)) {
          // Land on whichever comes first: solve for each crossing and take the shorter step.
          auto locate = [&](auto&& fn) {
            double lo = 0, hi = h, f_lo = fn(y), f_hi = fn(s.y);
            int side = 0;
            double t = hi;
            for (int it = 0; it < 100; ++it) {
              t = lo + (hi - lo) * f_lo / (f_lo - f_hi);
              const double ft = fn(driver.step(y, k1, t).y);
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
          double t_end = h;
          if (ends_phase) t_end = locate(g), g_event = 1;
          if (out_cross && *out_cross > 0) {
            const double t_out = locate([&](const Vec7& v) { return *output_g(v); });
            if (t_out < t_end) t_end = t_out, g_event = 0;
          }
          event = t_end;
          s = driver.step(y, k1, *event);
        }
        check_admissible(material, s.y, result.accepted_steps + 1);
        y = s.y;
        k1 = s.k_end;
        state.time += event ? *event : h;
        unpack(y, state);
        ++result.accepted_steps;
        const bool phase_done = event && g_event == 1;
        if (settings.output_interval <= 0 || event) result.states.push_back(state);
        if (phase_done) break;
        if (settings.fixed_step <= 0 && !event) h *= std::min(5.0, 0.9 * std::pow(std::max(s.error, 1e-10), -0.2));
        if ((y.segment<3>(3) - y_start.segment<3>(3)).cwiseAbs().maxCoeff() > phase.max_strain)
          throw ElementFailure(fmt::format("did not reach its target {:g} within a log strain of {:g}",
                                           phase.end.target, phase.max_strain));
        if (norm(Tensor(y.head<3>().asDiagonal())) == 0)
          throw ElementFailure("the stress vanished (a stress-free sand carries no load)");
      }
    }
  } catch (const ElementFailure& f) {
    const Phase& p = phases[static_cast<std::size_t>(state.phase)];
    result.failure = fmt::format("element test, phase {} ('{}'), after {} steps: {}", state.phase + 1, p.label,
                                 result.accepted_steps, f.what());
  } catch (const MaterialError& f) {
    result.failure = fmt::format("element test, phase {}: {}", state.phase + 1, f.what());
  }
  return result;
}

}  // namespace mfsoil::element
