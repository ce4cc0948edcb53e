// The constitutive interface: a material gives the objective stress rate H(T, D, e) and its
// derivative with respect to the stretching D. It knows nothing of points, neighbours or time steps.
//
// Conventions (docs/conventions.md): T is the Cauchy stress, tension positive, in kPa; D is the
// stretching, negative in compression, in 1/s; e is the void ratio V_pores / V_solids.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "tensor/tensor.hpp"

namespace mfsoil {

// A parameter set or state that makes no physical sense; the message names the parameter.
class MaterialError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class Material {
 public:
  virtual ~Material() = default;
  virtual std::string name() const = 0;

  // Objective (Jaumann-Zaremba) stress rate T° = H(T, D, e).
  virtual Tensor stress_rate(const Tensor& T, const Tensor& D, double e) const = 0;

  // dH/dD with respect to the six independent components of D (tensor/tensor.hpp), and H itself.
  // Rate-independent laws are not differentiable at D = 0; each law documents what it returns there.
  Jacobian6 stress_rate_tangent(const Tensor& T, const Tensor& D, double e, Tensor* H = nullptr) const {
    return tangent(T, D, e, H);
  }

  // Why (T, e) lies outside the states the law is defined for, as one line; nullopt for an admissible
  // state. The default admits every finite stress, tension included, with a finite void ratio e > 0 (at
  // e <= 0 no pores are left); a law with a narrower domain (barodesy: compression only) overrides it
  // and calls it. Schemes and the element test stop at the first state that is not admissible instead of
  // carrying on with numbers that mean nothing.
  virtual std::optional<std::string> inadmissible(const Tensor& T, double e) const;

  // The critical void ratio e_c(T) where the law has one (barodesy), for reporting.
  virtual std::optional<double> critical_void_ratio(const Tensor& /*T*/) const { return std::nullopt; }

  // Parameters by name, as a config file would set them.
  virtual std::map<std::string, double> parameters() const = 0;

 protected:
  // stress_rate_tangent, without a default argument on a virtual function.
  virtual Jacobian6 tangent(const Tensor& T, const Tensor& D, double e, Tensor* H) const = 0;
};

// Evolution of the state: e' = (1 + e) tr D (mass balance of the solid grains, Sect. 3).
inline double void_ratio_rate(const Tensor& D, double e) { return (1.0 + e) * D.trace(); }

// Material time derivative of the stress: T' = H(T, D, e) + W T - T W (Jaumann-Zaremba, Sect. 3),
// D and W taken from the velocity gradient L. The one place where the schemes get T' from L.
Tensor material_stress_rate(const Material& m, const Tensor& T, const Tensor& velocity_gradient, double e,
                            bool jaumann = true);

// Build a material by name ("hostun" barodesy, "barodesy" with all parameters given, "linear-elastic"),
// overriding named parameters. Throws MaterialError naming an unknown or invalid parameter.
std::unique_ptr<Material> make_material(const std::string& name, const std::map<std::string, double>& parameters = {});

}  // namespace mfsoil
