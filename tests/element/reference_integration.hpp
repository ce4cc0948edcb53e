// An independent integration of the element-test equations, for checking the driver: classical
// fourth-order Runge-Kutta with fixed small steps, written only from Sect. 3 and the test kinematics.
// It shares nothing with the driver but Material::stress_rate: no error control, no Newton (the one
// lateral unknown of the axisymmetric drained test is found by bisection), no event location.
#pragma once

#include <cmath>
#include <stdexcept>

#include "material/material.hpp"

namespace mfsoil::reference {

struct State {
  double sigma1, sigma3;  // compression positive, kPa (sigma2 = sigma3)
  double eps1_log, eps3_log;  // compression positive log strains
  double e;
};

// Rates with respect to the axial log strain (compression positive), for an axial stretching
// d1 = -1 (load) or +1 (unload) and lateral stretching d3: returns (dsigma1, dsigma3, deps3, de).
struct Rates {
  double s1, s3, eps3, e;
};

inline Rates rates(const Material& m, const State& s, double d1, double d3) {
  const Tensor T = Tensor(Vector3(-s.sigma1, -s.sigma3, -s.sigma3).asDiagonal());
  const Tensor D = Tensor(Vector3(d1, d3, d3).asDiagonal());
  const Tensor H = m.stress_rate(T, D, s.e);
  return {-H(0, 0), -H(1, 1), -d3, void_ratio_rate(D, s.e)};
}

// Lateral stretching that keeps sigma3 constant (drained triaxial), by bisection on H_22 = 0.
// H_22 grows with d3 (lateral extension relieves the lateral stress); the bracket [-4, 4] |d1| holds
// every dilatancy of sand by far.
inline double drained_lateral_stretching(const Material& m, const State& s, double d1) {
  const Tensor T = Tensor(Vector3(-s.sigma1, -s.sigma3, -s.sigma3).asDiagonal());
  auto h22 = [&](double d3) { return m.stress_rate(T, Tensor(Vector3(d1, d3, d3).asDiagonal()), s.e)(1, 1); };
  double lo = -4 * std::abs(d1), hi = 4 * std::abs(d1);
  if (!(h22(lo) < 0 && h22(hi) > 0)) throw std::runtime_error("reference: lateral stretching not bracketed");
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (h22(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

enum class Path { Oedometric, DrainedTriaxial, Isochoric };

// Integrates from s to the axial log strain eps1_log_target in steps of at most max_step.
inline State integrate(const Material& m, State s, double eps1_log_target, Path path, double max_step = 1e-4) {
  const double span = eps1_log_target - s.eps1_log;
  if (span == 0) return s;
  const int n = static_cast<int>(std::ceil(std::abs(span) / max_step));
  const double h = span / n;                 // increment of eps1_log per step
  const double d1 = span > 0 ? -1.0 : 1.0;   // axial stretching (per unit |eps1_log|)
  auto f = [&](const State& x) {
    double d3 = 0;
    if (path == Path::DrainedTriaxial) d3 = drained_lateral_stretching(m, x, d1);
    if (path == Path::Isochoric) d3 = -0.5 * d1;
    return rates(m, x, d1, d3);
  };
  auto add = [](State x, const Rates& r, double dt) {
    x.sigma1 += dt * r.s1, x.sigma3 += dt * r.s3, x.eps3_log += dt * r.eps3, x.e += dt * r.e;
    return x;
  };
  const double dt = std::abs(h);  // pseudo-time per step
  for (int i = 0; i < n; ++i) {
    const Rates k1 = f(s), k2 = f(add(s, k1, dt / 2)), k3 = f(add(s, k2, dt / 2)), k4 = f(add(s, k3, dt));
    Rates k{(k1.s1 + 2 * k2.s1 + 2 * k3.s1 + k4.s1) / 6, (k1.s3 + 2 * k2.s3 + 2 * k3.s3 + k4.s3) / 6,
            (k1.eps3 + 2 * k2.eps3 + 2 * k3.eps3 + k4.eps3) / 6, (k1.e + 2 * k2.e + 2 * k3.e + k4.e) / 6};
    s = add(s, k, dt);
    s.eps1_log += h;
  }
  s.eps1_log = eps1_log_target;
  return s;
}

}  // namespace mfsoil::reference
