// The constitutive interface: a material gives the objective stress rate H(T, D, e, q) and its
// derivative with respect to the stretching D, the evolution of its state variables q, and an
// increment of its state under a strain increment (the form a UMAT has). It knows nothing of points,
// neighbours or time steps: whoever evaluates it passes the state of one material point.
//
// Conventions (docs/materials.md): T is the Cauchy stress, tension positive, in kPa; D is the
// stretching, negative in compression, in 1/s; e is the void ratio V_pores / V_solids.
//
// Two kinds of law share the interface. A rate law (barodesy, hypoplasticity, linear elasticity) has
// H and q' in closed form; its increment is one explicit Euler step of them. An incremental law (a
// UMAT) has only the increment; its stress rate over an increment of length dt is the secant
// (T(dt) - T) / dt and its tangent the increment's dT/d(D dt).
#pragma once

#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "tensor/tensor.hpp"

namespace mfsoil {

// A parameter set or state that makes no physical sense, or a law that failed on a state. key(): the
// parameter (or input: "e0", "stress") it concerns, empty when none; point(): the 0-based material
// point where the law was evaluated, -1 when none. A config reader maps key() to the key's line.
class MaterialError : public std::invalid_argument {
 public:
  explicit MaterialError(const std::string& what, std::string key = {}, int point = -1)
      : std::invalid_argument(what), key_(std::move(key)), point_(point) {}
  const std::string& key() const { return key_; }
  int point() const { return point_; }

 private:
  std::string key_;
  int point_;
};

// A parameter's value as a config file gives it: a number (whole numbers too), a switch, a text (a
// path, a name) or a list of numbers.
using ParameterValue = std::variant<double, bool, std::string, std::vector<double>>;
using Parameters = std::map<std::string, ParameterValue>;

// A state variable of a law besides the stress. The void ratio is one (void_ratio = true): it is kept
// as the point's void ratio and updated by the mass balance e' = (1 + e) tr D by whoever integrates
// the state, never by the law; the others are the law's own, kept in the flat state vector q in the
// order of declaration (a symmetric tensor as its six components 11 22 33 12 13 23, a tensor as its
// nine components row by row).
struct StateVariable {
  enum class Kind { scalar, symmetric_tensor, tensor };
  std::string name;     // the field's name in the cloud, the VTUs and the CSV columns: [A-Za-z0-9_]
  Kind kind = Kind::scalar;
  std::string unit;     // "-", "kPa", ...
  std::string meaning;  // one line, for `mfsoil materials`
  std::string initial;  // how it is set at the start, in words
  double scale = 1.0;   // its size, against which the element test's error control measures it
  bool void_ratio = false;
};
int components(StateVariable::Kind kind);  // 1, 6, 9
// The void ratio as every law declares it.
StateVariable void_ratio_variable();

// The law's state variables of one point (all but e) and the increment they are evaluated for.
struct PointState {
  std::span<const double> variables;  // state_size() values, in the order of state_variables()
  double dt = 0.0;                    // the increment's length, s: an incremental law's DTIME; rate laws ignore it
  int point = -1;                     // 0-based point, for messages and a UMAT's NOEL (point + 1)
};

// When an increment happens in the analysis, for an incremental law (a UMAT's TIME, JSTEP(1), KINC):
// set by whoever drives the law (the run loop, the element test) before the increment's evaluations.
struct AnalysisTime {
  double step_time = 0.0;   // time within the current phase at the start of the increment, s
  double total_time = 0.0;  // time since the start of the test, s
  int step = 1;             // the phase of the loading program, 1-based
  int increment = 1;        // the increment (time step) number, 1-based
};

// One increment of a material point's state, the form of a UMAT call: from (stress, e, q) under the
// strain increment D dt (and the rotation increment of W dt, for tensorial state variables) over dt.
struct Increment {
  Tensor stress = Tensor::Zero();
  double void_ratio = 0.0;
  std::span<const double> variables;
  Tensor strain = Tensor::Zero();     // D dt, the stretching times the increment's length
  Tensor spin = Tensor::Zero();       // W dt
  double dt = 0.0;                    // s
  AnalysisTime time;
  int point = -1;
};
struct IncrementResult {
  Tensor stress = Tensor::Zero();     // T at the end of the increment (corotational: without W T - T W)
  std::vector<double> variables;      // q at the end of the increment
  Jacobian6 tangent = Jacobian6::Zero();  // d(stress)/d(strain) in the independent components (DDSDDE)
  // The law's suggestion for the ratio of the next increment to this one (a UMAT's PNEWDT); below 1
  // the increment was refused and must be repeated shorter.
  double suggested_ratio = std::numeric_limits<double>::infinity();
};

class Material {
 public:
  virtual ~Material() = default;
  virtual std::string name() const = 0;
  // Every parameter by name, defaults filled in, as a config file would set them.
  virtual Parameters parameters() const = 0;

  // The state variables, the void ratio first; the flat size of the law's own (all but e).
  virtual std::vector<StateVariable> state_variables() const;
  std::vector<StateVariable> own_state_variables() const;  // without the void ratio: the layout of q
  std::size_t state_size() const;
  // q at the start of a test from the initial stress and void ratio (state_size() values).
  virtual void initial_state(const Tensor& T, double e, std::span<double> q) const;

  // True for a law that has only the increment (a UMAT): its stress rate is the secant over q.dt.
  virtual bool incremental() const { return false; }

  // Objective (Jaumann-Zaremba) stress rate T° = H(T, D, e, q).
  Tensor stress_rate(const Tensor& T, const Tensor& D, double e, const PointState& q = {}) const { return rate(T, D, e, q); }

  // dH/dD with respect to the six independent components of D (tensor/tensor.hpp), and H itself.
  // Rate-independent laws are not differentiable at D = 0; each law documents what it returns there.
  Jacobian6 stress_rate_tangent(const Tensor& T, const Tensor& D, double e, const PointState& q, Tensor* H = nullptr) const {
    return tangent(T, D, e, q, H);
  }
  Jacobian6 stress_rate_tangent(const Tensor& T, const Tensor& D, double e, Tensor* H = nullptr) const {
    return tangent(T, D, e, {}, H);
  }

  // q' of a rate law (state_size() values); a law without state variables writes nothing.
  virtual void state_rate(const Tensor& T, const Tensor& D, double e, const PointState& q, std::span<double> rate) const;

  // q at the end of an increment of length q.dt under constant D and W from (T, e, q): what a scheme
  // stores after its step. Rate laws: one Euler step of q' with the Jaumann terms of tensorial
  // variables (a law may substep); incremental laws: the increment's.
  virtual void advance_state(const Tensor& T, const Tensor& D, const Tensor& W, double e, const PointState& q,
                             std::span<double> next) const;

  // One increment (a UMAT call). Rate laws: one explicit Euler step of H and q'.
  virtual void increment(const Increment& in, IncrementResult& out) const;

  // Why the state (T, e, q) is not one the law admits (a void ratio outside its range, tension in a
  // sand, an incremental law that fails on it), naming what is wrong in key() ("e", "stress", a
  // variable's name), or nothing when it is admissible.
  // The base checks every state: finite values and e > 0.
  virtual std::optional<MaterialError> inadmissible(const Tensor& T, double e, std::span<const double> q) const;

  // The critical void ratio e_c(T) where the law has one (barodesy, hypoplasticity), for reporting.
  virtual std::optional<double> critical_void_ratio(const Tensor& /*T*/) const { return std::nullopt; }

  // Where in the analysis the next evaluations happen (an incremental law's TIME, JSTEP, KINC).
  void set_time(const AnalysisTime& t) const { time_ = t; }
  const AnalysisTime& time() const { return time_; }

 protected:
  virtual Tensor rate(const Tensor& T, const Tensor& D, double e, const PointState& q) const = 0;
  virtual Jacobian6 tangent(const Tensor& T, const Tensor& D, double e, const PointState& q, Tensor* H) const = 0;

 private:
  mutable AnalysisTime time_;  // set once before the evaluations of an increment, read during them
};

// Evolution of the state: e' = (1 + e) tr D (mass balance of the solid grains, Sect. 3).
inline double void_ratio_rate(const Tensor& D, double e) { return (1.0 + e) * D.trace(); }

// Material time derivative of the stress, T' = H(T, D, e, q) + W T - T W (Jaumann-Zaremba, Sect. 3),
// D and W taken from the velocity gradient L; jaumann = false drops the spin terms (T' = H). The one
// place where the schemes get T' from L; tangent, if given, receives dH/dD.
Tensor material_stress_rate(const Material& m, const Tensor& T, const Tensor& velocity_gradient, double e,
                            const PointState& q, bool jaumann, Jacobian6* tangent = nullptr);

// The Jaumann terms W A - A W of a tensorial quantity A under the spin W: what keeps T' and the rates
// of tensorial state variables objective.
inline Tensor spin_terms(const Tensor& W, const Tensor& A) { return W * A - A * W; }
// out += factor (W A - A W) for every tensorial variable A of the flat state q (variables: the law's own,
// without the void ratio, as Material::state_variables lists them).
void add_spin_terms(const std::vector<StateVariable>& variables, const Tensor& W, std::span<const double> q,
                    double factor, std::span<double> out);

// The tension a state may show, relative to |T|, before it counts as tension. The eigenvalues of T are
// computed to about 1e-15 |T| and the schemes' Newton solvers converge to 1e-9 of the stress scale by
// default, so noise never reaches it; and 1e-6 |T| is 0.1 Pa at 100 kPa, nothing a sand could carry,
// while a state that really enters tension passes it within the step that does.
constexpr double kTensionTolerance = 1e-6;

// A sand carries no tension: the largest principal stress of T above kTensionTolerance |T| names "stress".
std::optional<MaterialError> tension(const std::string& law, const Tensor& T);

// Builds the law or preset registered under `name` (material/registry.hpp) with the named parameters
// replacing its defaults. Throws MaterialError naming the parameter (key()) that is unknown, missing,
// of the wrong kind or out of range.
std::unique_ptr<Material> make_material(const std::string& name, const Parameters& parameters = {});

}  // namespace mfsoil
