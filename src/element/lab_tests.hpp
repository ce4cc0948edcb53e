// The named element tests of the laboratory, built on the mixed-control driver. Stresses in kPa
// compression positive, strains compression positive, as a geotechnical engineer states them.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "element/element_test.hpp"

namespace mfsoil::element {

// One entry of a loading program: go to this axial (or mean) stress, or to this axial strain.
struct StressTarget {
  double value;  // kPa, compression positive
};
struct StrainTarget {
  double value;  // eps1 = Δh/h0, compression positive
};
using ProgramTarget = std::variant<StressTarget, StrainTarget>;

// "400/100/800" (stress targets in kPa) with "eps1=0.05" entries for strain targets. Throws
// std::invalid_argument naming the entry for an empty program, a non-numeric or non-positive entry.
std::vector<ProgramTarget> parse_program(const std::string& text);

struct LabTest {
  std::string kind;  // "isotropic", "oedometer", "triaxial", "triaxial-undrained"
  ElementState initial;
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

}  // namespace mfsoil::element
