// The homogeneous element test: one material point in principal axes under mixed control, the
// reference solution of both laboratory tests. Each principal direction i is either
// stretching-controlled (D_ii given) or stress-controlled (dT_ii/dt given; D_ii found by Newton
// from H_ii(T, D, e) = dT_ii/dt at every rate evaluation). W = 0, so T' = H (Sect. 5.1, 6.1).
//
// The state (T_ii, integral of D_ii, e) is integrated by the Dormand-Prince 5(4) embedded pair with
// local error control; a phase ends exactly at its target (axial stress, mean stress, axial strain)
// by locating the crossing within the step.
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

// How one principal direction is driven during a phase.
struct PrincipalControl {
  enum class Kind { Stretching, StressRate };
  Kind kind = Kind::Stretching;
  double value = 0;  // D_ii in 1/s (Stretching) or dT_ii/dt in kPa/s (StressRate)

  static PrincipalControl stretching(double d) { return {Kind::Stretching, d}; }
  static PrincipalControl stress_rate(double rate) { return {Kind::StressRate, rate}; }
};

// When a phase ends: the first time the quantity reaches its target (from either side).
struct PhaseEnd {
  enum class Quantity { AxialStrain, AxialStress, MeanStress };
  Quantity quantity;
  double target;  // eps1 = Δh/h0 (compression positive), sigma1 = -T11 or p = -tr(T)/3, in kPa
};

struct Phase {
  std::string label;  // for messages and legends, e.g. "load to 400 kPa"
  std::array<PrincipalControl, 3> control;
  PhaseEnd end;
  // A phase that has not reached its target after this much log strain (max |∫D_ii|) within
  // the phase fails with a message: the target lies beyond what the path can reach.
  double max_strain = 5.0;
};

// One homogeneous material point.
struct ElementState {
  double time = 0;                       // pseudo-time in s (the law is rate independent)
  Vector3 stress = Vector3::Zero();      // principal Cauchy stresses T_ii, kPa, tension positive
  Vector3 log_strain = Vector3::Zero();  // integral of D_ii dt, tension positive
  double void_ratio = 0;                 // e
  int phase = 0;                         // index of the phase that produced this state
};

struct IntegrationSettings {
  // Relative local error allowed per step: stresses relative to |T|, void ratio to 1 + e, strains to
  // max(|strain|, 1e-3). The global error of the curves falls in proportion to it.
  double tolerance = 1e-7;
  // Largest axial log-strain increment per step, so that curves drawn through the accepted steps are
  // smooth (the error control alone would allow long steps where the response is nearly linear).
  double max_strain_increment = 2.5e-3;
  // > 0: fixed steps of this pseudo-time, no error control (for convergence-order studies).
  double fixed_step = 0;
  // > 0: end a step at every multiple of this axial strain eps1 and keep only those states (and the
  // phase ends), so rows fall on a regular grid; 0: keep every accepted step.
  double output_interval = 0;
  int max_steps = 1000000;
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

// Runs the phases one after another from `initial`. Throws std::invalid_argument for an ill-posed
// program (no control, a non-finite value); a failure while integrating is returned in `failure`.
ElementResult run_element_test(const Material& material, const ElementState& initial, const std::vector<Phase>& phases,
                               const IntegrationSettings& settings = {});

// The quantities an engineer plots, compression positive.
struct ElementRow {
  double eps1;      // Δh/h0 = 1 - exp(-eps1_log)
  double eps1_log;  // -ln(h/h0)
  double eps_v;     // -ΔV/V0 = 1 - exp(-(sum of log strains))
  Vector3 sigma;    // -T_ii
  double q, p;      // sigma1 - sigma3, mean stress
};
ElementRow observe(const ElementState& s);

// Phase-end quantity of a state (see PhaseEnd).
double end_quantity(const ElementState& s, PhaseEnd::Quantity q);

}  // namespace mfsoil::element
