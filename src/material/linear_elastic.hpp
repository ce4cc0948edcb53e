// Isotropic linear (hypo)elasticity, T° = lambda tr(D) I + 2 G D: the simplest check model for the
// solvers, with an exact constant tangent.
#pragma once

#include <map>
#include <string>

#include "material/material.hpp"

namespace mfsoil {

struct LinearElasticParameters {
  double youngs_modulus = 1.0e5;  // E in kPa (100 MPa: a stiff sand, order of magnitude only)
  double poisson_ratio = 0.25;    // nu, in (-1, 0.5)

  static LinearElasticParameters with(const std::map<std::string, double>& overrides);  // keys E, nu
  void validate() const;
  double lame_lambda() const;
  double shear_modulus() const;
};

class LinearElastic final : public Material {
 public:
  explicit LinearElastic(const LinearElasticParameters& p);  // validates p
  std::string name() const override { return "linear-elastic"; }
  Parameters parameters() const override { return {{"E", p_.youngs_modulus}, {"nu", p_.poisson_ratio}}; }

 protected:
  Tensor rate(const Tensor& T, const Tensor& D, double e, const PointState& q) const override;
  Jacobian6 tangent(const Tensor& T, const Tensor& D, double e, const PointState& q, Tensor* H) const override;

 private:
  LinearElasticParameters p_;
  Jacobian6 tangent_;
};

}  // namespace mfsoil
