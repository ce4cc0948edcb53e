// A jittered cylinder in a general state (shear stresses, a velocity field with spin) with its gradient
// stencils: the systems of SPARC and FPM on it have every kind of row (interior, plates, membrane, rim).
#pragma once

#include <algorithm>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "cloud/generators.hpp"
#include "cloud/neighbour_search.hpp"
#include "scenario/apparatus.hpp"
#include "scenario/point_conditions.hpp"
#include "scenario/scheme.hpp"
#include "wmls/stencil.hpp"

namespace mfsoil::test_support {

struct GeneralState {
  cloud::PointCloud cloud;
  scenario::Discretisation ops;
  scenario::BoundaryConditions bc;
};

// The framework's gradient stencils (quadratic WMLS) of s's cloud, on its smoothing lengths.
inline void build_gradient_stencils(GeneralState& s) {
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2),
                               {wmls::DifferentialOperator::first(0), wmls::DifferentialOperator::first(1),
                                wmls::DifferentialOperator::first(2)});
  cloud::NeighbourSearch search(s.cloud.position);
  std::vector<double> h = s.cloud.smoothing_length;
  s.ops.stencils = cloud::build_all_stencils(search, s.cloud.position, h, builder);
  std::vector<std::size_t> every(s.cloud.size());
  for (std::size_t i = 0; i < every.size(); ++i) every[i] = i;
  scenario::build_second_derivatives(s.cloud.position, every, s.ops);
}

inline GeneralState general_state(double spacing, scenario::Plates plates, unsigned seed = 7) {
  cloud::CylinderSpec spec;
  spec.height = spec.diameter = 0.1;
  spec.spacing = spacing;
  spec.jitter = 0.2;
  spec.smoothing_ratio = 2.2;
  GeneralState s{cloud::make_cylinder(spec), {}, {}};
  cloud::PointCloud& c = s.cloud;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t i = 0; i < c.size(); ++i) {
    Tensor t;
    t << -150 + 20 * u(rng), 10 * u(rng), 5 * u(rng), 0, -90 + 10 * u(rng), 8 * u(rng), 0, 0, -100 + 10 * u(rng);
    t(1, 0) = t(0, 1);
    t(2, 0) = t(0, 2);
    t(2, 1) = t(1, 2);
    c.stress[i] = t;
    c.void_ratio[i] = 0.7;
    c.density[i] = 1.6;
    c.velocity[i] = Vector3(-1e-3 * c.position[i][0], 1e-4 * u(rng), 1e-4 * u(rng));
  }
  s.bc.plate_velocity = -1e-3;
  s.bc.confining_pressure = 100;
  s.bc.plates = plates;
  s.bc.gravity = Vector3(-9.81, 0, 0);
  build_gradient_stencils(s);
  return s;
}

// The benchmarks' state on s's cloud: dense Hostun sand at rest under 100 kPa all round, moving with the
// homogeneous field of the top plate (v_p = -1e-4 m/s, no gravity): a step Newton solves from v^n.
inline void moving_with_the_plate(GeneralState& s) {
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    s.cloud.stress[i] = -100.0 * Tensor::Identity();
    s.cloud.void_ratio[i] = 0.67;
    s.cloud.density[i] = 2.65 / 1.67;
    const Vector3& x = s.cloud.position[i];
    s.cloud.velocity[i] = Vector3(-1e-3 * x[0], 0.3e-3 * x[1], 0.3e-3 * x[2]);
  }
  s.bc.plate_velocity = -1e-4;
  s.bc.gravity = Vector3::Zero();
}

// The benchmarks' cylinder on a regular lattice (no jitter), at rest under 100 kPa and moving with the
// plate (moving_with_the_plate), with its gradient stencils: the cloud on which BoomerAMG converges.
inline GeneralState regular_state(double spacing) {
  cloud::CylinderSpec spec;
  spec.height = spec.diameter = 0.1;
  spec.spacing = spacing;
  spec.smoothing_ratio = 2.2;
  GeneralState s{cloud::make_cylinder(spec), {}, {}};
  s.bc.confining_pressure = 100;
  s.bc.plates = scenario::Plates::smooth;
  moving_with_the_plate(s);
  build_gradient_stencils(s);
  return s;
}

// One step of `scheme` from s (s itself unchanged): the cloud after it.
inline cloud::PointCloud stepped(const GeneralState& s, scenario::Scheme& scheme, double dt, scenario::StepReport& report) {
  cloud::PointCloud c = s.cloud;
  report = scheme.step(c, s.ops, s.bc, dt);
  return c;
}

// How far two clouds after the same step (e.g. by two linear solvers) lie apart: the largest velocity
// difference over the reference's largest velocity, and the largest relative stress difference. The
// velocity difference is also split into the rigid-body motion that fits it best (least squares over the
// points) and the rest, the deformation: a residual-based Newton target hardly determines the rigid
// motions that only inertia resists (a sample between smooth plates), so the two parts are held to
// different bounds.
struct StepDifference {
  double velocity = 0.0, stress = 0.0;
  double rigid = 0.0, deformation = 0.0;  // largest of each part, over the reference's largest velocity
};
inline StepDifference step_difference(const cloud::PointCloud& reference, const cloud::PointCloud& other) {
  const std::size_t n = reference.size();
  double worst = 0.0, scale = 0.0, stress = 0.0;
  Vector3 centre = Vector3::Zero();
  for (const Vector3& x : reference.position) centre += x;
  centre /= static_cast<double>(n);
  // dv_i ~ a + w x r_i: the 6 x 6 normal equations.
  auto motion = [&](std::size_t i) { return scenario::rigid_body_motion(reference.position[i] - centre); };
  Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vector3 dv = other.velocity[i] - reference.velocity[i];
    worst = std::max(worst, dv.norm());
    scale = std::max(scale, reference.velocity[i].norm());
    stress = std::max(stress, (other.stress[i] - reference.stress[i]).norm() / reference.stress[i].norm());
    const auto m = motion(i);
    normal += m.transpose() * m;
    rhs += m.transpose() * dv;
  }
  const Eigen::Matrix<double, 6, 1> fit = normal.ldlt().solve(rhs);
  double rigid = 0.0, deformation = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vector3 r = motion(i) * fit;
    rigid = std::max(rigid, r.norm());
    deformation = std::max(deformation, (other.velocity[i] - reference.velocity[i] - r).norm());
  }
  return {worst / scale, stress, rigid / scale, deformation / scale};
}

}  // namespace mfsoil::test_support
