// The named element tests of the laboratory, built on the mixed-control driver. Stresses in kPa
// compression positive, strains compression positive, as a geotechnical engineer states them.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "element/element_test.hpp"

namespace mfsoil::element {

// One entry of a loading program: go to this value of the test's stress (axial stress of the
// oedometer, mean stress of the isotropic test, q of the triaxial test, tau of simple shear) or of its
// strain (eps1; gamma in simple shear).
struct StressTarget {
  double value;  // kPa, compression positive
};
struct StrainTarget {
  double value;  // eps1 = Δh/h0 (compression positive) or gamma
};
using ProgramTarget = std::variant<StressTarget, StrainTarget>;

// "400/100/800" (stress targets in kPa) with "<strain_name>=0.05" entries for strain targets and
// "<stress_name>=50" as another way to write a stress target. Throws std::invalid_argument naming the
// entry for an empty program or a non-numeric entry.
std::vector<ProgramTarget> parse_program(const std::string& text, const std::string& stress_name = "",
                                         const std::string& strain_name = "eps1");
// The program `cycles` times over: a cyclic program (cycles >= 1, std::invalid_argument otherwise).
std::vector<ProgramTarget> repeat(const std::vector<ProgramTarget>& program, int cycles);

struct LabTest {
  std::string kind;  // "isotropic", "oedometer", "triaxial", "triaxial-undrained", "simple-shear", "mixed"
  ElementState initial;  // its `state` empty: the law's initial state variables
  std::vector<Phase> phases;
};

// Isotropic compression from sigma0: a program of mean-stress targets (or axial-strain targets).
LabTest isotropic_test(double e0, double sigma0, const std::vector<ProgramTarget>& program);
// Oedometric (K0) loading and unloading from the initial stress (sigma0, k0 sigma0, k0 sigma0).
LabTest oedometer_test(double e0, double sigma0, double k0, const std::vector<ProgramTarget>& program);
// Drained triaxial compression at constant lateral stress sigma_c to axial strain eps1_max (Fig. 2b).
LabTest triaxial_test(double e0, double sigma_c, double eps1_max);
// Undrained (isochoric) triaxial compression: D = diag(-1, 1/2, 1/2), lateral stresses free to change.
LabTest undrained_triaxial_test(double e0, double sigma_c, double eps1_max);
// Drained (lateral stress held) or undrained (isochoric) triaxial test from the isotropic state sigma_c
// along a program of q targets (any sign: negative is extension) and eps1 targets; repeated, it is the
// cyclic triaxial test.
LabTest triaxial_program_test(double e0, double sigma_c, const std::vector<ProgramTarget>& program, bool drained);
// Simple shear in the plane of e1 (the normal) and e2 (the direction of shearing), v2 = gamma' x1: the
// normal stress sigma0 held (or, constant_volume, the height), no lateral strain, the spin of the
// shearing included; from (sigma0, k0 sigma0, k0 sigma0) along a program of tau and gamma targets.
LabTest simple_shear_test(double e0, double sigma0, double k0, const std::vector<ProgramTarget>& program,
                          bool constant_volume);

// A phase of general mixed control: each component (11, 22, 33, 12, 13, 23) strain- or stress-
// controlled, with its rate or its target at the end of the phase's duration; compression positive
// (sigma_ij = -T_ij, eps_ij = -∫ D_ij dt, tensor components).
struct MixedComponent {
  bool stress = false;  // controls sigma_ij (else eps_ij)
  bool target = false;  // value is the target at the end of the phase (else the rate)
  double value = 0;     // kPa or -; per second for rates
};
struct MixedPhase {
  std::array<MixedComponent, 6> component;  // unset: eps_ij held (rate 0)
  double duration = 1.0;                    // s of pseudo-time
};
// A phase from entries "eps11", "sigma22", "deps12", "dsigma33" (targets and rates) and "duration";
// where names the source in messages. Throws std::invalid_argument naming an unknown or repeated key.
MixedPhase mixed_phase(const std::vector<std::pair<std::string, double>>& entries, const std::string& where);
// "eps11=0.05,sigma22=100,duration=2" as those entries.
MixedPhase parse_mixed_phase(const std::string& text);
// From the stress sigma0 (compression positive, components 11 22 33 12 13 23) through the phases.
LabTest mixed_test(double e0, const std::array<double, 6>& sigma0, const std::vector<MixedPhase>& phases);

}  // namespace mfsoil::element
