#include "element/lab_tests.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <functional>
#include <optional>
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

ElementState stress_state(double e0, const Vector3& sigma) {
  ElementState s;
  s.stress = Tensor((-sigma).asDiagonal());
  s.void_ratio = e0;
  return s;
}

// How a program's phases are made: the controls and spin of a phase moving the test's quantities up
// (+1) or down (-1), which quantities its targets are on, and what a stress target must satisfy.
struct ProgramPath {
  std::function<void(Phase&, double direction)> drive;
  PhaseEnd::Quantity stress_quantity, strain_quantity;
  const char* stress_name;  // "axial stress", "q"
  const char* stress_unit;  // " kPa"
  const char* strain_name;  // "eps1", "gamma"
  bool positive_stress;     // the stress targets must be > 0
  bool bounded_strain;      // the strain targets must lie in (-1, 1)
};

// Phases for a program of stress and strain targets, each phase moving towards its target from the
// value the previous one reached. Two successive equal targets are refused: a phase that does not move.
std::vector<Phase> program_phases(const std::vector<ProgramTarget>& program, const ProgramPath& path,
                                  const ElementState& initial) {
  if (program.empty()) throw std::invalid_argument("program is empty");
  std::vector<Phase> phases;
  double stress = end_quantity(initial, path.stress_quantity);
  double strain = end_quantity(initial, path.strain_quantity);
  std::optional<double> last_stress, last_strain;
  for (std::size_t i = 0; i < program.size(); ++i) {
    Phase p;
    bool load;
    if (const auto* st = std::get_if<StressTarget>(&program[i])) {
      if (path.positive_stress)
        require_positive(st->value, fmt::format("program entry {} ({})", i + 1, path.stress_name).c_str(), path.stress_unit);
      if (!std::isfinite(st->value))
        throw std::invalid_argument(fmt::format("program entry {} ({}): not a finite number", i + 1, path.stress_name));
      if (last_stress && *last_stress == st->value)
        throw std::invalid_argument(fmt::format(
            "program entry {} ({:g}{}) repeats the previous target: every phase must move the stress", i + 1, st->value,
            path.stress_unit));
      load = st->value > stress;
      p.end = {path.stress_quantity, st->value};
      p.label = fmt::format("{} to {}{:g}{}", load ? "load" : "unload",
                            path.positive_stress ? "" : fmt::format("{} = ", path.stress_name), st->value, path.stress_unit);
      stress = st->value;
      last_stress = st->value;
      last_strain.reset();
    } else {
      const double eps = std::get<StrainTarget>(program[i]).value;
      if (!std::isfinite(eps) || (path.bounded_strain && !(eps > -1 && eps < 1)))
        throw std::invalid_argument(
            fmt::format("program entry {} ({} = {}): must lie in (-1, 1)", i + 1, path.strain_name, eps));
      if (last_strain && *last_strain == eps)
        throw std::invalid_argument(fmt::format(
            "program entry {} ({} = {:g}) repeats the previous target: every phase must move the strain", i + 1,
            path.strain_name, eps));
      load = eps > strain;
      p.end = {path.strain_quantity, eps};
      p.label = fmt::format("{} to {} = {:g}", load ? "load" : "unload", path.strain_name, eps);
      strain = eps;
      last_strain = eps;
      last_stress.reset();
    }
    path.drive(p, load ? 1.0 : -1.0);
    phases.push_back(p);
  }
  return phases;
}

// Phases moved by the principal stretching direction `loading` (unit axial rate) or its reverse.
std::function<void(Phase&, double)> principal_drive(const Vector3& loading) {
  return [loading](Phase& p, double direction) {
    p.control = principal(Control::stretching(direction * loading[0]), Control::stretching(direction * loading[1]),
                          Control::stretching(direction * loading[2]));
  };
}

std::string item_text(const std::string& item) {
  const auto first = item.find_first_not_of(" \t"), last = item.find_last_not_of(" \t");
  return first == std::string::npos ? "" : item.substr(first, last - first + 1);
}

}  // namespace

std::vector<ProgramTarget> parse_program(const std::string& text, const std::string& stress_name,
                                         const std::string& strain_name) {
  std::vector<ProgramTarget> program;
  if (text.find_first_not_of(" \t") == std::string::npos)
    throw std::invalid_argument(
        fmt::format("program is empty: give targets like 400/100/800 (kPa) or {}=0.05", strain_name));
  std::size_t start = 0;
  int index = 1;
  while (true) {
    const std::size_t slash = text.find('/', start);
    const std::string item =
        item_text(text.substr(start, slash == std::string::npos ? std::string::npos : slash - start));
    const std::string what = fmt::format("program entry {}", index);
    const std::string strain_prefix = strain_name + "=", stress_prefix = stress_name + "=";
    if (item.rfind(strain_prefix, 0) == 0)
      program.emplace_back(StrainTarget{parse_number(item.substr(strain_prefix.size()), what)});
    else if (!stress_name.empty() && item.rfind(stress_prefix, 0) == 0)
      program.emplace_back(StressTarget{parse_number(item.substr(stress_prefix.size()), what)});
    else
      program.emplace_back(StressTarget{parse_number(item, what)});
    if (slash == std::string::npos) break;
    start = slash + 1;
    ++index;
  }
  return program;
}

std::vector<ProgramTarget> repeat(const std::vector<ProgramTarget>& program, int cycles) {
  if (cycles < 1) throw std::invalid_argument(fmt::format("cycles = {}: must be at least 1", cycles));
  std::vector<ProgramTarget> out;
  for (int c = 0; c < cycles; ++c) out.insert(out.end(), program.begin(), program.end());
  return out;
}

LabTest isotropic_test(double e0, double sigma0, const std::vector<ProgramTarget>& program) {
  require_initial(e0, sigma0);
  LabTest t{"isotropic", stress_state(e0, Vector3::Constant(sigma0)), {}};
  t.phases = program_phases(program,
                            {principal_drive(-Vector3::Ones()), PhaseEnd::Quantity::MeanStress,
                             PhaseEnd::Quantity::AxialStrain, "mean stress", " kPa", "eps1", true, true},
                            t.initial);
  return t;
}

LabTest oedometer_test(double e0, double sigma0, double k0, const std::vector<ProgramTarget>& program) {
  require_initial(e0, sigma0);
  require_positive(k0, "k0");
  LabTest t{"oedometer", stress_state(e0, Vector3(sigma0, k0 * sigma0, k0 * sigma0)), {}};
  t.phases = program_phases(program,
                            {principal_drive(Vector3(-1, 0, 0)), PhaseEnd::Quantity::AxialStress,
                             PhaseEnd::Quantity::AxialStrain, "axial stress", " kPa", "eps1", true, true},
                            t.initial);
  return t;
}

namespace {
void require_triaxial(double e0, double sigma_c, double eps1_max) {
  require_positive(e0, "e0");
  require_positive(sigma_c, "sigma_c", " kPa");
  if (!(std::isfinite(eps1_max) && eps1_max > 0 && eps1_max < 1))
    throw std::invalid_argument(fmt::format("eps1_max = {}: must lie in (0, 1)", eps1_max));
}

// Drained: the axial stretching given, the lateral stresses held; undrained: isochoric.
std::function<void(Phase&, double)> triaxial_drive(bool drained) {
  if (!drained) return principal_drive(Vector3(-1, 0.5, 0.5));
  return [](Phase& p, double direction) {
    p.control = principal(Control::stretching(-direction), Control::stress_rate(0.0), Control::stress_rate(0.0));
  };
}
}  // namespace

LabTest triaxial_test(double e0, double sigma_c, double eps1_max) {
  require_triaxial(e0, sigma_c, eps1_max);
  LabTest t{"triaxial", stress_state(e0, Vector3::Constant(sigma_c)), {}};
  Phase p;
  p.label = fmt::format("drained compression to eps1 = {:g}", eps1_max);
  triaxial_drive(true)(p, 1.0);
  p.end = {PhaseEnd::Quantity::AxialStrain, eps1_max};
  t.phases.push_back(p);
  return t;
}

LabTest undrained_triaxial_test(double e0, double sigma_c, double eps1_max) {
  require_triaxial(e0, sigma_c, eps1_max);
  LabTest t{"triaxial-undrained", stress_state(e0, Vector3::Constant(sigma_c)), {}};
  Phase p;
  p.label = fmt::format("isochoric compression to eps1 = {:g}", eps1_max);
  triaxial_drive(false)(p, 1.0);
  p.end = {PhaseEnd::Quantity::AxialStrain, eps1_max};
  t.phases.push_back(p);
  return t;
}

LabTest triaxial_program_test(double e0, double sigma_c, const std::vector<ProgramTarget>& program, bool drained) {
  require_positive(e0, "e0");
  require_positive(sigma_c, "sigma_c", " kPa");
  LabTest t{drained ? "triaxial" : "triaxial-undrained", stress_state(e0, Vector3::Constant(sigma_c)), {}};
  t.phases = program_phases(program,
                            {triaxial_drive(drained), PhaseEnd::Quantity::DeviatorStress, PhaseEnd::Quantity::AxialStrain,
                             "q", " kPa", "eps1", false, true},
                            t.initial);
  return t;
}

LabTest simple_shear_test(double e0, double sigma0, double k0, const std::vector<ProgramTarget>& program,
                          bool constant_volume) {
  require_initial(e0, sigma0);
  require_positive(k0, "k0");
  LabTest t{"simple-shear", stress_state(e0, Vector3(sigma0, k0 * sigma0, k0 * sigma0)), {}};
  const auto drive = [constant_volume](Phase& p, double direction) {
    // L = direction e2 (x) e1: D12 = direction / 2, W21 = -W12 = direction / 2.
    p.control = {constant_volume ? Control::stretching(0) : Control::stress_rate(0), Control::stretching(0),
                 Control::stretching(0),    Control::stretching(0.5 * direction),
                 Control::stretching(0),    Control::stretching(0)};
    p.spin = Tensor::Zero();
    p.spin(1, 0) = 0.5 * direction;
    p.spin(0, 1) = -0.5 * direction;
  };
  t.phases = program_phases(program,
                            {drive, PhaseEnd::Quantity::ShearStress, PhaseEnd::Quantity::ShearStrain, "tau", " kPa",
                             "gamma", false, false},
                            t.initial);
  return t;
}

MixedPhase mixed_phase(const std::vector<std::pair<std::string, double>>& entries, const std::string& where) {
  static const char* kIndex[6] = {"11", "22", "33", "12", "13", "23"};
  MixedPhase p;
  std::array<bool, 6> given{};
  bool duration = false;
  for (const auto& [key, value] : entries) {
    if (!std::isfinite(value)) throw std::invalid_argument(fmt::format("{}: {} = {}: not a finite number", where, key, value));
    if (key == "duration") {
      if (duration) throw std::invalid_argument(fmt::format("{}: duration is given twice", where));
      if (!(value > 0)) throw std::invalid_argument(fmt::format("{}: duration = {}: must be > 0 (s)", where, value));
      p.duration = value;
      duration = true;
      continue;
    }
    bool known = false;
    for (int k = 0; k < 6 && !known; ++k) {
      for (const auto& [prefix, stress, target] :
           {std::tuple{"eps", false, true}, {"sigma", true, true}, {"deps", false, false}, {"dsigma", true, false}}) {
        if (key != std::string(prefix) + kIndex[k]) continue;
        if (given[static_cast<std::size_t>(k)])
          throw std::invalid_argument(fmt::format("{}: component {} is controlled twice ({})", where, kIndex[k], key));
        given[static_cast<std::size_t>(k)] = true;
        p.component[static_cast<std::size_t>(k)] = {stress, target, value};
        known = true;
        break;
      }
    }
    if (!known)
      throw std::invalid_argument(fmt::format("{}: unknown key '{}' (eps11..eps23, sigma11..sigma23 targets; deps.., "
                                              "dsigma.. rates; duration)",
                                              where, key));
  }
  return p;
}

MixedPhase parse_mixed_phase(const std::string& text) {
  std::vector<std::pair<std::string, double>> entries;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string item = item_text(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument(fmt::format("phase '{}': entry '{}' is not KEY=VALUE (e.g. eps11=0.05)", text, item));
    entries.emplace_back(item_text(item.substr(0, eq)), parse_number(item_text(item.substr(eq + 1)), item));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return mixed_phase(entries, fmt::format("phase '{}'", text));
}

LabTest mixed_test(double e0, const std::array<double, 6>& sigma0, const std::vector<MixedPhase>& phases) {
  require_positive(e0, "e0");
  if (phases.empty()) throw std::invalid_argument("give at least one phase");
  LabTest t;
  t.kind = "mixed";
  Sym6 c;
  for (int k = 0; k < 6; ++k) {
    if (!std::isfinite(sigma0[static_cast<std::size_t>(k)])) throw std::invalid_argument("sigma0: not a finite number");
    c[k] = -sigma0[static_cast<std::size_t>(k)];
  }
  t.initial.stress = from_components(c);
  t.initial.void_ratio = e0;
  for (std::size_t i = 0; i < phases.size(); ++i) {
    Phase p;
    p.label = fmt::format("mixed phase {}", i + 1);
    p.end = {PhaseEnd::Quantity::Duration, phases[i].duration};
    for (std::size_t k = 0; k < 6; ++k) {
      const MixedComponent& m = phases[i].component[k];
      // compression positive outside, tension positive inside
      p.control[k] = m.stress ? (m.target ? Control::stress_target(-m.value) : Control::stress_rate(-m.value))
                              : (m.target ? Control::strain_target(-m.value) : Control::stretching(-m.value));
    }
    t.phases.push_back(p);
  }
  return t;
}

}  // namespace mfsoil::element
