#include "scenario/deviatoric_strain.hpp"

#include <cmath>

#include "scenario/kinematics.hpp"
#include "scenario/step_jacobian.hpp"

namespace mfsoil::scenario {

void accumulate_deviatoric_strain(cloud::PointCloud& c, const Discretisation& operators, double dt) {
  std::vector<double>& eps_s = c.scalar_fields.at(kDeviatoricStrain);
  const double factor = dt * std::sqrt(2.0 / 3.0);
  // Each rank its share (whose stencils it has built), then sent to all.
  const solve::Rows mine = own_share(c.size());
  for (auto i = static_cast<std::size_t>(mine.begin); i < static_cast<std::size_t>(mine.end); ++i) {
    const Tensor l = velocity_gradient(operators.stencils[i], [&c](std::size_t k) { return c.velocity[k]; });
    eps_s[i] += factor * deviator(stretching(l)).norm();
  }
  gather_points(eps_s, mine);
}

}  // namespace mfsoil::scenario
