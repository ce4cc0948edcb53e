// The "homogeneous" scheme: what the sample would do if it stayed homogeneous. Every point moves with
// the affine velocity field the apparatus imposes on a homogeneous sample; stress, void ratio and density
// are then updated from the WMLS velocity gradient with SPARC's printed explicit updates (Sect. 6.1).
// It is the framework's check case (every point must follow the element test of the same program, the
// stencils being exact for a linear field) and a user-visible method. No momentum balance is solved.
#pragma once

#include "material/material.hpp"
#include "scenario/resources.hpp"
#include "scenario/scheme.hpp"

namespace mfsoil::homogeneous {

class HomogeneousScheme final : public scenario::Scheme {
 public:
  // material: must outlive the scheme. jaumann: include the spin terms W T - T W (they vanish here, since
  // the imposed fields have no spin, up to the rounding of the stencils).
  explicit HomogeneousScheme(const Material& material, bool jaumann = true) : material_(material), jaumann_(jaumann) {}
  std::string_view name() const override { return "homogeneous"; }
  // 8 kB a point: the cloud, its stencils and the outputs' buffers (docs/scenarios.md, "Resources").
  double step_memory(double points) const override { return scenario::StepMemory{8e3, 1.0}(points); }

  // Oedometer (a cloud without membrane points): v = (v_p x1 / h, 0, 0), h the current height (the x of
  // the top-plate points). Triaxial (membrane points present, axis on y = z = 0): v = (v_p x1 / h,
  // lambda y, lambda z), the lateral stretching lambda found by a scalar Newton on the material rate so
  // that the lateral stress of the mean state ends the step at -sigma_c: T22^{n+1} = -sigma_c with
  // T^{n+1} = T^n + dt H(T^n, diag(v_p/h, lambda, lambda), e^n), the same condition the element-test
  // driver imposes at a point. Then at every point, with L from the stencils:
  //   T^{n+1} = T^n + dt (W T^n - T^n W + H(T^n, D, e^n)),  e^{n+1} = e^n + dt (1 + e^n) tr D,
  //   rho^{n+1} = rho^n (1 - dt tr D)                                               (Sect. 6.1)
  // Throws StepFailure (the cloud unchanged) if the Newton fails, a value is not finite or e <= 0.
  scenario::StepReport step(cloud::PointCloud& cloud, const scenario::Discretisation& operators,
                            const scenario::BoundaryConditions& bc, double dt) override;

 private:
  const Material& material_;
  bool jaumann_;
};

}  // namespace mfsoil::homogeneous
