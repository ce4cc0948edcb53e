#include "element/lab_tests.hpp"

#include <fmt/format.h>

#include <charconv>
#include <optional>
#include <cmath>
#include <stdexcept>

namespace mfsoil::element {
namespace {

double parse_number(const std::string& text, const std::string& what) {
  double v = 0;
  const char* begin = text.data();
  const char* end = begin + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, v);
  if (ec != std::errc() || ptr != end || text.empty())
    throw std::invalid_argument(fmt::format("{} '{}' is not a number", what, text));
  return v;
}

void require_positive(double v, const char* name, const char* unit = "") {
  if (!(std::isfinite(v) && v > 0)) throw std::invalid_argument(fmt::format("{} = {}{}: must be > 0", name, v, unit));
}

void require_initial(double e0, double sigma) {
  require_positive(e0, "e0");
  require_positive(sigma, "initial stress", " kPa");
}

ElementState isotropic_state(double e0, Vector3 sigma) {
  ElementState s;
  s.stress = -sigma;
  s.void_ratio = e0;
  return s;
}

// Phases for a program of stress targets (on the given quantity) or axial-strain targets, each
// phase loading or unloading along the stretching direction `loading` (unit axial rate) or its reverse.
std::vector<Phase> program_phases(const std::vector<ProgramTarget>& program, const Vector3& loading,
                                  PhaseEnd::Quantity stress_quantity, const ElementState& initial,
                                  const char* stress_name) {
  std::vector<Phase> phases;
  double stress = end_quantity(initial, stress_quantity);
  double strain = 0;
  std::optional<double> last_stress, last_strain;
  for (std::size_t i = 0; i < program.size(); ++i) {
    Phase p;
    bool load;
    if (const auto* st = std::get_if<StressTarget>(&program[i])) {
      require_positive(st->value, fmt::format("program entry {} ({})", i + 1, stress_name).c_str(), " kPa");
      if (last_stress && *last_stress == st->value)
        throw std::invalid_argument(fmt::format(
            "program entry {} ({:g} kPa) repeats the previous target: every phase must move the stress", i + 1,
            st->value));
      load = st->value > stress;
      p.end = {stress_quantity, st->value};
      p.label = fmt::format("{} to {:g} kPa", load ? "load" : "unload", st->value);
      stress = st->value;
      last_stress = st->value;
      last_strain.reset();
    } else {
      const double eps = std::get<StrainTarget>(program[i]).value;
      if (!(std::isfinite(eps) && eps > -1 && eps < 1))
        throw std::invalid_argument(fmt::format("program entry {} (eps1 = {}): must lie in (-1, 1)", i + 1, eps));
      if (last_strain && *last_strain == eps)
        throw std::invalid_argument(fmt::format(
            "program entry {} (eps1 = {:g}) repeats the previous target: every phase must move the strain", i + 1, eps));
      load = eps > strain;
      p.end = {PhaseEnd::Quantity::AxialStrain, eps};
      p.label = fmt::format("{} to eps1 = {:g}", load ? "load" : "unload", eps);
      strain = eps;
      last_strain = eps;
      last_stress.reset();
    }
    const double direction = load ? 1.0 : -1.0;
    for (int k = 0; k < 3; ++k) p.control[k] = PrincipalControl::stretching(direction * loading[k]);
    phases.push_back(p);
  }
  return phases;
}

}  // namespace

std::vector<ProgramTarget> parse_program(const std::string& text) {
  std::vector<ProgramTarget> program;
  if (text.find_first_not_of(" \t") == std::string::npos)
    throw std::invalid_argument("program is empty: give targets like 400/100/800 (kPa) or eps1=0.05");
  std::size_t start = 0;
  int index = 1;
  while (true) {
    const std::size_t slash = text.find('/', start);
    std::string item = text.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    const auto first = item.find_first_not_of(" \t"), last = item.find_last_not_of(" \t");
    item = first == std::string::npos ? "" : item.substr(first, last - first + 1);
    const std::string what = fmt::format("program entry {}", index);
    if (item.rfind("eps1=", 0) == 0)
      program.emplace_back(StrainTarget{parse_number(item.substr(5), what)});
    else
      program.emplace_back(StressTarget{parse_number(item, what)});
    if (slash == std::string::npos) break;
    start = slash + 1;
    ++index;
  }
  return program;
}

LabTest isotropic_test(double e0, double sigma0, const std::vector<ProgramTarget>& program) {
  require_initial(e0, sigma0);
  if (program.empty()) throw std::invalid_argument("program is empty");
  LabTest t{"isotropic", isotropic_state(e0, Vector3::Constant(sigma0)), {}};
  t.phases = program_phases(program, -Vector3::Ones(), PhaseEnd::Quantity::MeanStress, t.initial, "mean stress");
  return t;
}

LabTest oedometer_test(double e0, double sigma0, double k0, const std::vector<ProgramTarget>& program) {
  require_initial(e0, sigma0);
  require_positive(k0, "k0");
  if (program.empty()) throw std::invalid_argument("program is empty");
  LabTest t{"oedometer", isotropic_state(e0, Vector3(sigma0, k0 * sigma0, k0 * sigma0)), {}};
  t.phases = program_phases(program, Vector3(-1, 0, 0), PhaseEnd::Quantity::AxialStress, t.initial, "axial stress");
  return t;
}

namespace {
void require_triaxial(double e0, double sigma_c, double eps1_max) {
  require_positive(e0, "e0");
  require_positive(sigma_c, "sigma_c", " kPa");
  if (!(std::isfinite(eps1_max) && eps1_max > 0 && eps1_max < 1))
    throw std::invalid_argument(fmt::format("eps1_max = {}: must lie in (0, 1)", eps1_max));
}
}  // namespace

LabTest triaxial_test(double e0, double sigma_c, double eps1_max) {
  require_triaxial(e0, sigma_c, eps1_max);
  LabTest t{"triaxial", isotropic_state(e0, Vector3::Constant(sigma_c)), {}};
  Phase p;
  p.label = fmt::format("drained compression to eps1 = {:g}", eps1_max);
  p.control = {PrincipalControl::stretching(-1.0), PrincipalControl::stress_rate(0.0), PrincipalControl::stress_rate(0.0)};
  p.end = {PhaseEnd::Quantity::AxialStrain, eps1_max};
  t.phases.push_back(p);
  return t;
}

LabTest undrained_triaxial_test(double e0, double sigma_c, double eps1_max) {
  require_triaxial(e0, sigma_c, eps1_max);
  LabTest t{"triaxial-undrained", isotropic_state(e0, Vector3::Constant(sigma_c)), {}};
  Phase p;
  p.label = fmt::format("isochoric compression to eps1 = {:g}", eps1_max);
  p.control = {PrincipalControl::stretching(-1.0), PrincipalControl::stretching(0.5), PrincipalControl::stretching(0.5)};
  p.end = {PhaseEnd::Quantity::AxialStrain, eps1_max};
  t.phases.push_back(p);
  return t;
}

}  // namespace mfsoil::element
