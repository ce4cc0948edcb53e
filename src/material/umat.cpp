#include "material/umat.hpp"

#include <fmt/format.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>

#include "material/registry.hpp"

namespace mfsoil {
namespace {

// Abaqus' Voigt order is the tensor module's component order (11 22 33 12 13 23); strains carry
// engineering shears.
void to_voigt(const Tensor& a, double* out, double shear_factor) {
  const Sym6 c = to_components(a);
  for (int k = 0; k < 6; ++k) out[k] = c[k] * (k < 3 ? 1.0 : shear_factor);
}
Tensor from_voigt(const double* v) {
  Sym6 c;
  for (int k = 0; k < 6; ++k) c[k] = v[k];
  return from_components(c);
}
void to_fortran(const Tensor& a, double* out) {  // column-major 3 x 3
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) out[i + 3 * j] = a(i, j);
}
// (I - X/2)^-1 (I + X/2): the rotation increment of a spin increment (Hughes & Winget 1980, as Abaqus'
// DROT).
Tensor cayley(const Tensor& x) {
  return (Tensor::Identity() - 0.5 * x).inverse() * (Tensor::Identity() + 0.5 * x);
}
bool finite(const double* v, int n) {
  for (int k = 0; k < n; ++k)
    if (!std::isfinite(v[k])) return false;
  return true;
}

}  // namespace

Umat::Umat(UmatSettings settings) : s_(std::move(settings)) {
  if (s_.library.empty()) throw MaterialError("umat: give the shared library (key library, --umat-library)", "library");
  if (s_.umat_name.size() > 80)
    throw MaterialError(fmt::format("umat parameter umat_name = \"{}\": at most 80 characters (CMNAME)", s_.umat_name),
                        "umat_name");
  for (const double x : s_.props)
    if (!std::isfinite(x)) throw MaterialError("umat parameter props: every value must be a finite number", "props");
  for (const double x : s_.statev)
    if (!std::isfinite(x)) throw MaterialError("umat parameter statev: every value must be a finite number", "statev");
  const int nstatv = static_cast<int>(s_.statev.size());
  if (s_.void_ratio_statev < 0 || s_.void_ratio_statev > nstatv)
    throw MaterialError(fmt::format("umat parameter void_ratio_statev = {}: must lie in [0, {}] (0: none; the statev list "
                                    "has {} values)",
                                    s_.void_ratio_statev, nstatv, nstatv),
                        "void_ratio_statev");
  if (s_.isolation != "process" && s_.isolation != "none")
    throw MaterialError(fmt::format("umat parameter isolation = \"{}\": must be \"process\" or \"none\"", s_.isolation),
                        "isolation");
  try {
    runner_ = umat::make_runner({s_.library, s_.umat_name, s_.props, nstatv}, s_.isolation);
  } catch (const umat::RunnerError& e) {
    throw MaterialError(fmt::format("{}: {}", label(), e.what()), "library");
  }
}

Umat::~Umat() = default;

std::string Umat::label() const { return fmt::format("umat '{}' ({})", s_.library, s_.umat_name); }

std::string Umat::at(int point, const AnalysisTime& t) const {
  return fmt::format("{} at point {} (NOEL {}), step {} (KSTEP {}, KINC {})", label(), point, point + 1, t.increment, t.step,
                     t.increment);
}

Parameters Umat::parameters() const {
  return {{"library", s_.library},
          {"umat_name", s_.umat_name},
          {"props", s_.props},
          {"statev", s_.statev},
          {"void_ratio_statev", static_cast<double>(s_.void_ratio_statev)},
          {"isolation", s_.isolation}};
}

std::size_t Umat::own_statev() const { return s_.statev.size() - (s_.void_ratio_statev > 0 ? 1 : 0); }

std::vector<StateVariable> Umat::state_variables() const {
  using K = StateVariable::Kind;
  StateVariable e = void_ratio_variable();
  if (s_.void_ratio_statev > 0) e.meaning += fmt::format(", passed as STATEV({})", s_.void_ratio_statev);
  std::vector<StateVariable> v{e};
  for (std::size_t i = 0; i < s_.statev.size(); ++i)
    if (static_cast<int>(i) + 1 != s_.void_ratio_statev)
      v.push_back({fmt::format("statev_{}", i + 1), K::scalar, "-", fmt::format("STATEV({}) of the UMAT", i + 1),
                   fmt::format("{:g} (statev)", s_.statev[i]), 1.0, false});
  v.push_back({"stran", K::symmetric_tensor, "-", "STRAN: the strain so far (tensor components), turned with the material",
               "0", 1.0, false});
  v.push_back({"dfgrd", K::tensor, "-", "DFGRD0: the deformation gradient", "I", 1.0, false});
  return v;
}

void Umat::initial_state(const Tensor& /*T*/, double /*e*/, std::span<double> q) const {
  std::size_t j = 0;
  for (std::size_t i = 0; i < s_.statev.size(); ++i)
    if (static_cast<int>(i) + 1 != s_.void_ratio_statev) q[j++] = s_.statev[i];
  for (int k = 0; k < 6; ++k) q[j++] = 0.0;
  for (int k = 0; k < 9; ++k) q[j++] = k % 4 == 0 ? 1.0 : 0.0;
}

void Umat::increment(const Increment& in, IncrementResult& out) const {
  const std::size_t own = own_statev();
  if (in.variables.size() != own + 15)
    throw std::logic_error(fmt::format("{}: given {} state values, declares {}", label(), in.variables.size(), own + 15));
  umat::Frame f{};
  to_voigt(in.stress, f.stress, 1.0);
  std::vector<double> statev(s_.statev.size());
  for (std::size_t i = 0, j = 0; i < statev.size(); ++i)
    statev[i] = static_cast<int>(i) + 1 == s_.void_ratio_statev ? in.void_ratio : in.variables[j++];
  Sym6 c;
  for (int k = 0; k < 6; ++k) c[k] = in.variables[own + static_cast<std::size_t>(k)];
  Tensor F0;
  for (int k = 0; k < 9; ++k) F0(k / 3, k % 3) = in.variables[own + 6 + static_cast<std::size_t>(k)];
  const Tensor drot = cayley(in.spin);
  const Tensor stran = drot * from_components(c) * drot.transpose();
  const Tensor F1 = Tensor((in.strain + in.spin).exp()) * F0;  // exact for L constant over the increment
  to_voigt(stran, f.stran, 2.0);
  to_voigt(in.strain, f.dstran, 2.0);
  to_fortran(drot, f.drot);
  to_fortran(F0, f.dfgrd0);
  to_fortran(F1, f.dfgrd1);
  f.time[0] = in.time.step_time;
  f.time[1] = in.time.total_time;
  f.dtime = in.dt;
  f.pnewdt = 1e36;
  f.noel = in.point + 1;
  f.npt = f.layer = f.kspt = 1;
  f.jstep[0] = in.time.step;
  f.jstep[1] = 1;  // static
  f.jstep[2] = 1;  // NLGEOM
  f.jstep[3] = 0;  // not a linear perturbation
  f.kinc = in.time.increment;
  const std::string where = at(in.point, in.time);
  try {
    runner_->call(f, statev);
  } catch (const umat::RunnerError& e) {
    throw MaterialError(fmt::format("{}: {}", where, e.what()), "", in.point);
  }
  const char* bad = !finite(f.stress, 6) ? "STRESS" : !finite(f.ddsdde, 36) ? "DDSDDE" : nullptr;
  for (std::size_t i = 0; !bad && i < statev.size(); ++i)
    if (!std::isfinite(statev[i])) bad = "STATEV";
  if (bad) throw MaterialError(fmt::format("{}: returned a non-finite {}", where, bad), "", in.point);
  if (!std::isfinite(f.pnewdt)) throw MaterialError(fmt::format("{}: returned PNEWDT = {}", where, f.pnewdt), "", in.point);
  out.stress = from_voigt(f.stress);
  for (int col = 0; col < 6; ++col)
    for (int row = 0; row < 6; ++row) out.tangent(row, col) = f.ddsdde[row + 6 * col] * (col < 3 ? 1.0 : 2.0);
  out.variables.resize(own + 15);
  for (std::size_t i = 0, j = 0; i < statev.size(); ++i)
    if (static_cast<int>(i) + 1 != s_.void_ratio_statev) out.variables[j++] = statev[i];
  const Sym6 strain = to_components(stran + in.strain);
  for (int k = 0; k < 6; ++k) out.variables[own + static_cast<std::size_t>(k)] = strain[k];
  for (int k = 0; k < 9; ++k) out.variables[own + 6 + static_cast<std::size_t>(k)] = F1(k / 3, k % 3);
  out.suggested_ratio = f.pnewdt;
}

IncrementResult Umat::call(const Tensor& T, double e, std::span<const double> q, const Tensor& strain,
                           const Tensor& spin, double dt, int point, const AnalysisTime& t) const {
  Increment in;
  in.stress = T;
  in.void_ratio = e;
  in.variables = q;
  in.strain = strain;
  in.spin = spin;
  in.dt = dt;
  in.time = t;
  in.point = point;
  IncrementResult r;
  increment(in, r);
  return r;
}

Jacobian6 Umat::tangent(const Tensor& T, const Tensor& D, double e, const PointState& q, Tensor* H) const {
  if (!(q.dt > 0))
    throw std::logic_error(fmt::format("{}: an incremental law is evaluated over an increment; PointState::dt must be > 0",
                                       label()));
  const IncrementResult r = call(T, e, q.variables, D * q.dt, Tensor::Zero(), q.dt, q.point, time());
  if (r.suggested_ratio < 1)
    throw MaterialError(fmt::format("{}: asks for a shorter increment (PNEWDT = {:g})", at(q.point, time()),
                                    r.suggested_ratio),
                        "", q.point);
  if (H) *H = (r.stress - T) / q.dt;
  return r.tangent;
}

Tensor Umat::rate(const Tensor& T, const Tensor& D, double e, const PointState& q) const {
  Tensor H;
  tangent(T, D, e, q, &H);
  return H;
}

void Umat::advance_state(const Tensor& T, const Tensor& D, const Tensor& W, double e, const PointState& q,
                         std::span<double> next) const {
  const IncrementResult r = call(T, e, q.variables, D * q.dt, W * q.dt, q.dt, q.point, time());
  std::copy(r.variables.begin(), r.variables.end(), next.begin());
}

std::optional<MaterialError> Umat::inadmissible(const Tensor& T, double e, std::span<const double> q) const {
  if (auto base = Material::inadmissible(T, e, q)) return base;
  try {
    call(T, e, q, Tensor::Zero(), Tensor::Zero(), 1.0, 0, AnalysisTime{});
  } catch (const MaterialError& error) {
    return MaterialError(fmt::format("{} (the check of the initial state, with a zero strain increment)", error.what()),
                         "library", 0);
  }
  return std::nullopt;
}

LawInfo umat_law() {
  using K = ParameterInfo::Kind;
  const UmatSettings d;
  LawInfo law;
  law.name = "umat";
  law.summary = "an Abaqus/Standard UMAT from a shared library exporting umat_ (docs/materials.md, \"UMAT\")";
  law.parameters = {{"library", K::text, "path", "the shared library (.so) exporting umat_", std::nullopt},
                    {"umat_name", K::text, "-", "CMNAME, blank-padded to 80 characters", d.umat_name},
                    {"props", K::list, "-", "PROPS", std::vector<double>{}},
                    {"statev", K::list, "-", "STATEV at the start; NSTATV is its length", std::vector<double>{}},
                    {"void_ratio_statev", K::integer, "-", "1-based STATEV slot holding e (0: none)",
                     static_cast<double>(d.void_ratio_statev)},
                    {"isolation", K::text, "-", "\"process\" (a worker process) or \"none\" (in mfsoil's)", d.isolation}};
  law.state_variables = {
      {"e", StateVariable::Kind::scalar, "-", "void ratio, passed as STATEV(void_ratio_statev)",
       "initial.e0; then the mass balance e' = (1 + e) tr D", 1.0, true},
      {"statev_<i>", StateVariable::Kind::scalar, "-", "STATEV(i) but the void ratio's slot", "statev[i]", 1.0, false},
      {"stran", StateVariable::Kind::symmetric_tensor, "-", "STRAN, the strain so far", "0", 1.0, false},
      {"dfgrd", StateVariable::Kind::tensor, "-", "DFGRD0, the deformation gradient", "I", 1.0, false}};
  law.make = [](const Parameters& p) {
    UmatSettings s;
    s.library = text(p, "library");
    s.umat_name = text(p, "umat_name");
    s.props = list(p, "props");
    s.statev = list(p, "statev");
    s.void_ratio_statev = static_cast<int>(number(p, "void_ratio_statev"));
    s.isolation = text(p, "isolation");
    return std::make_unique<Umat>(std::move(s));
  };
  return law;
}

}  // namespace mfsoil
