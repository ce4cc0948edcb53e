// The homogeneous element test: one material point under mixed control, the reference solution of both
// laboratory tests and the tool of a researcher calibrating a law. Each of the six independent
// components (11, 22, 33, 12, 13, 23) is either stretching-controlled (D_k given) or stress-controlled
// (dT_k/dt given; the D_k of those found by Newton from H_k(T, D, e, q) + (W T - T W)_k = dT_k/dt at every
// evaluation). The spin W is prescribed (zero but in simple shear), so T' = H + W T - T W.
//
// A rate law's state (T, the integral of D, e, its state variables q) is integrated by the Dormand-
// Prince 5(4) embedded pair with local error control. An incremental law (a UMAT) is driven by strain
// increments: each increment is one call from the state at its start (with the stress-controlled
// components found by Newton on the increment's DDSDDE), its error estimated by step doubling (one
// increment against two halves) and the increment adapted to keep it below the tolerance. A phase ends
// exactly at its target (a stress, a strain or the phase's duration) by locating the crossing within the
// step.
//
// Sign conventions inside: mechanics (tension positive). ElementRow converts to the geotechnical
// convention (compression positive) for output.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "material/material.hpp"

namespace mfsoil::element {

// How one of the six components is driven during a phase. The two target kinds are for phases of a
// given duration: at the start of the phase they become the rate that reaches the target (of the
// component's integral of D, or of its stress) at its end.
struct Control {
  enum class Kind { Stretching, StressRate, StrainTarget, StressTarget };
  Kind kind = Kind::Stretching;
  double value = 0;  // D_k in 1/s, dT_k/dt in kPa/s, or the target (of the integral of D_k, or of T_k in kPa)

  static Control stretching(double d) { return {Kind::Stretching, d}; }
  static Control stress_rate(double rate) { return {Kind::StressRate, rate}; }
  static Control strain_target(double e) { return {Kind::StrainTarget, e}; }
  static Control stress_target(double t) { return {Kind::StressTarget, t}; }
  bool stress_controlled() const { return kind == Kind::StressRate || kind == Kind::StressTarget; }
};

// When a phase ends: the first time the quantity reaches its target (from either side).
struct PhaseEnd {
  enum class Quantity { AxialStrain, AxialStress, MeanStress, DeviatorStress, ShearStrain, ShearStress, Duration };
  Quantity quantity;
  // eps1 = Δh/h0 (compression positive); sigma1 = -T11, p = -tr(T)/3, q = sigma1 - sigma3 = T33 - T11 in
  // kPa; gamma = 2 ∫ D12 dt; tau = T12 in kPa (both positive in the direction of shearing); the phase's
  // duration in s.
  double target;
};

struct Phase {
  std::string label;  // for messages and legends, e.g. "load to 400 kPa"
  std::array<Control, 6> control;  // components 11, 22, 33, 12, 13, 23
  Tensor spin = Tensor::Zero();    // W, 1/s
  PhaseEnd end;
  // A phase that has not reached its target after this much strain (max |∫D_k|) within the phase fails
  // with a message: the target lies beyond what the path can reach.
  double max_strain = 5.0;
};

// Controls of the principal components 11, 22, 33, the shear components held (D = 0).
std::array<Control, 6> principal(const Control& c11, const Control& c22, const Control& c33);

// One homogeneous material point.
struct ElementState {
  double time = 0;                    // pseudo-time in s (the laws are rate independent)
  Tensor stress = Tensor::Zero();     // Cauchy stress T, kPa, tension positive
  Tensor log_strain = Tensor::Zero(); // ∫ D dt, tension positive: the logarithmic strain on coaxial paths
  double void_ratio = 0;              // e
  std::vector<double> state;          // the law's state variables (Material::state_size() values)
  int phase = 0;                      // index of the phase that produced this state
};

struct IntegrationSettings {
  // Relative local error allowed per step: stresses relative to |T|, void ratio to 1 + e, strains to
  // max(|strain|, 1e-3), state variables to max(|q|, their declared scale). The global error of the
  // curves falls in proportion to it (for an incremental law: its own increments converge, docs/materials.md).
  double tolerance = 1e-7;
  // Largest strain increment (max |D_k| dt) per step, so that curves drawn through the accepted steps are
  // smooth (the error control alone would allow long steps where the response is nearly linear).
  double max_strain_increment = 2.5e-3;
  // > 0: fixed steps of this pseudo-time, no error control (for convergence-order studies).
  double fixed_step = 0;
  // > 0: end a step at every multiple of this axial strain eps1 and keep only those states (and the
  // phase ends), so rows fall on a regular grid; 0: keep every accepted step.
  double output_interval = 0;
  int max_steps = 1000000;
  // An incremental law's increment refused (PNEWDT < 1, a non-finite result, a failed call) is tried
  // again at a quarter of its length, at most this many times in a row.
  int max_cuts = 25;
};

// A step or Newton solve that failed; the states computed so far remain valid.
class ElementFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ElementResult {
  std::vector<ElementState> states;  // the initial state, then one per accepted step (or output point)
  std::string failure;               // empty when every phase reached its target
  int accepted_steps = 0, rejected_steps = 0, rate_evaluations = 0, newton_iterations = 0;
  bool ok() const { return failure.empty(); }
};

// The initial state of a test at stress T and void ratio e: the law's initial state variables.
ElementState initial_state(const Material& material, const Tensor& T, double e);

// Runs the phases one after another from `initial` (its `state` empty: the law's initial state variables
// at its stress and void ratio). Throws std::invalid_argument for an ill-posed program (no control, a non-finite value,
// a target phase without a duration) or an initial state the law does not admit; a failure while
// integrating is returned in `failure`.
ElementResult run_element_test(const Material& material, const ElementState& initial, const std::vector<Phase>& phases,
                               const IntegrationSettings& settings = {});

// The quantities an engineer plots, compression positive.
struct ElementRow {
  double eps1;      // Δh/h0 = 1 - exp(-eps1_log)
  double eps1_log;  // -ln(h/h0)
  double eps_v;     // -ΔV/V0 = 1 - exp(-(tr ∫D))
  Vector3 sigma;    // -T_11, -T_22, -T_33
  double q, p;      // sigma1 - sigma3, mean stress
  double gamma, tau;  // 2 ∫ D12 dt and T12: shear strain and stress, positive in the direction of shearing
};
ElementRow observe(const ElementState& s);

// Phase-end quantity of a state (see PhaseEnd); Duration is the state's time.
double end_quantity(const ElementState& s, PhaseEnd::Quantity q);

}  // namespace mfsoil::element
