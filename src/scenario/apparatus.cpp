#include "scenario/apparatus.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include "cloud/neighbour_search.hpp"
#include "scenario/step_jacobian.hpp"
#include "scenario/material_fields.hpp"
#include "solve/petsc.hpp"
#include "wmls/boundary_correction.hpp"

namespace mfsoil::scenario {

Apparatus Apparatus::of(const Scenario& s) {
  Apparatus a;
  a.test = s.test;
  a.height0 = s.geometry.height;
  a.width_y = s.geometry.width_y;
  a.width_z = s.geometry.width_z;
  a.radius0 = s.geometry.diameter / 2;
  if (s.test == TestKind::triaxial) a.sigma_c = s.loading.sigma_c;
  if (s.initial.gravity) a.gravity = 9.81;
  return a;
}

namespace {
std::vector<wmls::DifferentialOperator> gradient_operators() {
  return {wmls::DifferentialOperator::first(0), wmls::DifferentialOperator::first(1),
          wmls::DifferentialOperator::first(2), wmls::DifferentialOperator::value()};
}
constexpr int kValueRow = 3;  // of the gradient stencils, for wmls::correct_boundary_gradient
}  // namespace

OperatorBuilder::OperatorBuilder(const WmlsSettings& settings)
    : settings_(settings), builder_(settings.builder(gradient_operators())) {}

Discretisation OperatorBuilder::build(cloud::PointCloud& c, bool every_point) {
  const solve::ProfiledEvent timed("Operators");
  const std::span<const Eigen::Vector3d> x(c.position);
  if (static_cast<std::size_t>(settings_.neighbours) > c.size())
    throw std::invalid_argument(fmt::format("key 'wmls.neighbours' = {}: the cloud has only {} points",
                                            settings_.neighbours, c.size()));
  const std::size_t n = c.size();
  cloud::NeighbourSearch search(x);
  Discretisation d;
  d.fit = settings_;
  // The points whose operators are built: every point, or this rank's equation_points and then their
  // stencils' neighbours, whose stencils the step reads too; each point with the smoothing length and
  // the stencil a build of every point gives it.
  const solve::Rows first = every_point ? solve::Rows{0, static_cast<Eigen::Index>(n)} : equation_points(n);
  std::vector<std::size_t> at, beyond;
  for (Eigen::Index i = first.begin; i < first.end; ++i) at.push_back(static_cast<std::size_t>(i));
  std::vector<double> h(n, 0.0);
  std::vector<char> grown(n, 0);
  const auto build_at = [&](std::span<const std::size_t> points) {
    cloud::adapt_smoothing_length_at(search, x, points, 0.0, settings_.neighbours, settings_.margin, h);
    const int plate_neighbours = std::min(settings_.plate_neighbours, static_cast<int>(n));
    if (plate_neighbours > settings_.neighbours) {  // half a ball (WmlsSettings::plate_neighbours)
      std::vector<std::size_t> on_plates;
      for (const std::size_t i : points)
        if (c.surfaces[i] & cloud::surface::plates) on_plates.push_back(i);
      cloud::adapt_smoothing_length_at(search, x, on_plates, 0.0, plate_neighbours, settings_.margin, h);
    }
    std::vector<double> adapted(points.size());
    for (std::size_t k = 0; k < points.size(); ++k) adapted[k] = h[points[k]];
    try {
      cloud::build_stencils_at(search, x, points, h, builder_, 1.25, 4, settings_.condition_bound, d.stencils);
    } catch (const wmls::StencilError& e) {
      throw StepFailure(e.point(), e.what());
    }
    for (std::size_t k = 0; k < points.size(); ++k) grown[points[k]] = h[points[k]] > adapted[k] ? 1 : 0;
  };
  told_to_every_rank([&] {  // a point without a stencil may be one rank's alone
    build_at(at);
    for (const std::size_t i : states_read(d, at))
      if (!std::binary_search(at.begin(), at.end(), i)) beyond.push_back(i);
    build_at(beyond);
    // Boundary points: the outward normal of the governing surface, at an edge the bisector of the two
    // (the neighbourhood is one-sided towards both).
    for (const std::span<const std::size_t> points : {std::span<const std::size_t>(at), std::span<const std::size_t>(beyond)})
      for (const std::size_t i : points) {
        if (c.surfaces[i] == 0) continue;
        const Vector3 normal = (c.normal[i] + c.secondary_normal[i]).normalized();
        wmls::correct_boundary_gradient(d.stencils[i], static_cast<wmls::PointIndex>(i), normal, h[i],
                                        settings_.boundary_correction, Discretisation::gradient_rows, kValueRow);
      }
    build_second_derivatives(x, at, d);
  });
  d.neighbours.offsets.reserve(n + 1);
  for (const wmls::Stencil& s : d.stencils) {
    d.neighbours.indices.insert(d.neighbours.indices.end(), s.neighbours.begin(), s.neighbours.end());
    d.neighbours.offsets.push_back(d.neighbours.indices.size());
  }
  // What the rest of the program reads of every point: its smoothing length (in the cloud, for the
  // outputs and checkpoints) and the figures of the quality line, each rank's share sent to all.
  struct Figures {
    double h, condition, neighbours, grown;
  };
  const solve::Rows mine = own_share(n);
  std::vector<Figures> figures(n);
  for (auto i = static_cast<std::size_t>(mine.begin); i < static_cast<std::size_t>(mine.end); ++i)
    figures[i] = {h[i], d.stencils[i].condition, static_cast<double>(d.stencils[i].neighbours.size()),
                  static_cast<double>(grown[i])};
  gather_points(figures, mine);
  std::vector<double> condition(n);
  c.smoothing_length.resize(n);
  d.neighbours_min = n > 0 ? std::numeric_limits<std::size_t>::max() : 0;
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    c.smoothing_length[i] = figures[i].h;
    condition[i] = figures[i].condition;
    const auto count = static_cast<std::size_t>(figures[i].neighbours);
    d.neighbours_min = std::min(d.neighbours_min, count);
    d.neighbours_max = std::max(d.neighbours_max, count);
    sum += figures[i].neighbours;
    d.grown += figures[i].grown > 0.0 ? 1 : 0;
  }
  d.neighbours_mean = n > 0 ? sum / static_cast<double>(n) : 0.0;
  if (!condition.empty()) {
    const auto p99 = condition.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(condition.size() - 1));
    std::nth_element(condition.begin(), p99, condition.end());
    d.condition_p99 = *p99;
    d.condition_max = *std::max_element(p99, condition.end());
  }
  return d;
}

const Discretisation& OperatorBuilder::current(cloud::PointCloud& c, bool every_point) {
  const bool unmoved = last_ && every_point == built_every_point_ && c.position == built_on_.position &&
                       c.normal == built_on_.normal && c.secondary_normal == built_on_.secondary_normal &&
                       c.surfaces == built_on_.surfaces;
  if (unmoved) {
    c.smoothing_length = built_on_.smoothing_length;
    return *last_;
  }
  last_.reset();
  last_ = build(c, every_point);
  built_every_point_ = every_point;
  built_on_.position = c.position;
  built_on_.normal = c.normal;
  built_on_.secondary_normal = c.secondary_normal;
  built_on_.surfaces = c.surfaces;
  built_on_.smoothing_length = c.smoothing_length;
  return *last_;
}

void build_second_derivatives(std::span<const Vector3> x, std::span<const std::size_t> points, Discretisation& d) {
  using wmls::DifferentialOperator;
  wmls::StencilBuilder builder = d.fit.builder({DifferentialOperator::second(0, 0), DifferentialOperator::second(1, 1),
                                                DifferentialOperator::second(2, 2), DifferentialOperator::second(0, 1),
                                                DifferentialOperator::second(0, 2), DifferentialOperator::second(1, 2)});
  d.second_derivatives.resize(d.stencils.size());
  for (const std::size_t i : points) {
    const auto& nb = d.stencils[i].neighbours;
    double reach = 0.0;
    for (const auto k : nb) reach = std::max(reach, (x[static_cast<std::size_t>(k)] - x[i]).norm());
    try {
      builder.build(x, x[i], static_cast<wmls::PointIndex>(i), nb, 1.2 * reach, d.second_derivatives[i]);
    } catch (const wmls::StencilError& e) {
      throw StepFailure(e.point(), e.what());
    }
  }
}

namespace {

// The lateral stretching lambda of the homogeneous triaxial step: g(lambda) = T22 + dt H22 + sigma_c = 0
// (with H22 the mean of H22 and H33, equal by symmetry), by Newton with the analytic tangent and halving.
double lateral_stretching(const Material& m, const Tensor& T, double e, const PointState& q, double d1, double sigma_c,
                          double dt, int& iterations, double& residual) {
  const auto D_of = [&](double lambda) {
    Tensor D = Tensor::Zero();
    D.diagonal() << d1, lambda, lambda;
    return D;
  };
  const auto g_of = [&](double lambda, double* slope) {
    const Tensor D = D_of(lambda);
    Tensor H;
    const Jacobian6 J = m.stress_rate_tangent(T, D, e, q, &H);
    if (slope) *slope = dt * 0.5 * (J(1, 1) + J(1, 2) + J(2, 1) + J(2, 2));
    return 0.5 * (T(1, 1) + T(2, 2)) + dt * 0.5 * (H(1, 1) + H(2, 2)) + sigma_c;
  };
  // Start from the elastic guess of a Poisson ratio of about 0.3: lateral expansion under axial compression.
  double lambda = -0.4 * d1, slope = 0;
  double g = g_of(lambda, &slope);
  const double scale = std::max(sigma_c, norm(T));
  for (iterations = 0; iterations < 50; ++iterations) {
    if (std::abs(g) <= 1e-12 * scale) break;
    if (!(slope != 0) || !std::isfinite(slope)) break;
    double step = -g / slope, trial = lambda + step, gt = g_of(trial, nullptr);
    for (int halving = 0; halving < 30 && !(std::abs(gt) < std::abs(g)); ++halving) {
      step *= 0.5;
      trial = lambda + step;
      gt = g_of(trial, nullptr);
    }
    lambda = trial;
    g = g_of(lambda, &slope);
  }
  residual = std::abs(g);
  if (!(residual <= 1e-9 * scale) || !std::isfinite(lambda))
    throw StepFailure(-1, fmt::format("homogeneous triaxial: no lateral stretching keeps the lateral stress at "
                                      "{:g} kPa (Newton residual {:.3g} kPa after {} iterations)",
                                      sigma_c, residual, iterations));
  return lambda;
}

}  // namespace

Tensor homogeneous_velocity_gradient(const Material& material, const cloud::PointCloud& c, const BoundaryConditions& bc,
                                     double dt, int* iterations, double* residual) {
  const std::size_t n = c.size();
  double height = 0;
  bool triaxial = false;
  Tensor mean_T = Tensor::Zero();
  double mean_e = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (c.surfaces[i] & cloud::surface::top) height = std::max(height, c.position[i][cloud::kAxial]);
    triaxial = triaxial || (c.surfaces[i] & cloud::surface::membrane);
    mean_T += c.stress[i];
    mean_e += c.void_ratio[i];
  }
  if (!(height > 0)) throw StepFailure(-1, "homogeneous: the cloud has no top-plate points");
  mean_T /= double(n);
  mean_e /= double(n);
  Tensor l = Tensor::Zero();
  l(0, 0) = bc.plate_velocity / height;
  int its = 0;
  double left = 0;
  if (triaxial) {
    // A rubber membrane adds its pressure, the same at every membrane point of a homogeneous sample.
    double lateral = bc.confining_pressure;
    if (!bc.membrane_pressure.empty()) {
      double sum = 0;
      int count = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (c.surfaces[i] & cloud::surface::membrane) sum += bc.membrane_pressure[i], ++count;
      lateral += sum / count;
    }
    // The points' state variables are alike, as their stresses: the mean state's are point 0's.
    const MaterialStates states(material, c);
    l(1, 1) = l(2, 2) = lateral_stretching(material, mean_T, mean_e, states.at(0, dt), l(0, 0), lateral, dt, its, left);
  }
  if (iterations) *iterations = its;
  if (residual) *residual = left;
  return l;
}

Vector3 advance_normal(const Vector3& n, const Tensor& l, double dt) {
  return (n + dt * (-l.transpose() * n + n.dot(l * n) * n)).normalized();
}

void lagrangian_update(cloud::PointCloud& c, const Apparatus& a, double dt, double top,
                       const Discretisation& operators) {
  namespace sf = cloud::surface;
  for (std::size_t i = 0; i < c.size(); ++i) {
    Vector3& x = c.position[i];
    x += dt * c.velocity[i];  // x^{n+1} = x^n + dt v^{n+1}
    const std::uint8_t s = c.surfaces[i];
    if (s & sf::bottom) x[0] = 0.0;
    if (s & sf::top) x[0] = top;
    if (s & sf::y_min) x[1] = 0.0;
    if (s & sf::y_max) x[1] = a.width_y;
    if (s & sf::z_min) x[2] = 0.0;
    if (s & sf::z_max) x[2] = a.width_z;
  }
  if (a.test != TestKind::triaxial) return;  // plates and walls keep their exact normals
  const auto& rows = Discretisation::gradient_rows;
  // Each rank its share of the membrane's points (whose stencils it has built), then sent to all.
  const solve::Rows mine = own_share(c.size());
  for (auto i = static_cast<std::size_t>(mine.begin); i < static_cast<std::size_t>(mine.end); ++i) {
    if (!(c.surfaces[i] & sf::membrane)) continue;
    const wmls::Stencil& s = operators.stencils[i];
    Tensor l = Tensor::Zero();  // L(a, q) = d v_a / d x_q at v^{n+1}, on the configuration of the step
    for (int k = 0; k < s.size(); ++k)
      for (int q = 0; q < 3; ++q)
        l.col(q) += s.coefficients(rows[static_cast<std::size_t>(q)], k) * c.velocity[static_cast<std::size_t>(s.neighbours[static_cast<std::size_t>(k)])];
    if (c.tag[i] == cloud::BoundaryTag::membrane) {
      c.normal[i] = advance_normal(c.normal[i], l, dt);
      std::tie(c.tangent_a[i], c.tangent_b[i]) = cloud::tangent_pair(c.normal[i]);
    } else {  // a rim point: the plate governs, the membrane's normal is the secondary one, in the plate
      Vector3 n = advance_normal(c.secondary_normal[i], l, dt);
      n[0] = 0.0;
      c.secondary_normal[i] = n.normalized();
    }
  }
  for (std::vector<Vector3>* field : {&c.normal, &c.tangent_a, &c.tangent_b, &c.secondary_normal}) gather_points(*field, mine);
}

namespace {
bool on_a_plate(const cloud::PointCloud& c, std::size_t i) {
  return (c.surfaces[i] & (cloud::surface::top | cloud::surface::bottom)) != 0;
}
}  // namespace

std::vector<bool> extend_interior_to_rough_plates(cloud::PointCloud& c, const Discretisation& operators,
                                                  const AdmissibleState& admissible) {
  const auto on_plate = [&](std::size_t i) { return on_a_plate(c, i); };
  // Degree 1 at most: the plate point lies outside its neighbours off the plate, and a quadratic
  // extrapolated there made both methods fail within six steps (docs/wmls.md, Sect. 7).
  wmls::StencilBuilder fit = operators.fit.builder({wmls::DifferentialOperator::value()}, 1);
  wmls::StencilBuilder mean = operators.fit.builder({wmls::DifferentialOperator::value()}, 0);
  const std::span<const Eigen::Vector3d> x(c.position);
  std::vector<wmls::PointIndex> off_plate;
  std::vector<Tensor> stress = c.stress;
  std::vector<double> e = c.void_ratio;
  std::vector<bool> fell_back(c.size(), false);
  wmls::Stencil s;
  const auto extend = [&](wmls::StencilBuilder& builder, std::size_t i, double radius) {
    try {
      builder.build(x, x[i], static_cast<wmls::PointIndex>(i), off_plate, radius, s);
    } catch (const wmls::StencilError& error) {
      throw StepFailure(static_cast<wmls::PointIndex>(i),
                        fmt::format("rough plate point without a fit to its neighbours off the plate: {}", error.what()));
    }
    stress[i] = Tensor::Zero();
    e[i] = 0;
    for (int k = 0; k < s.size(); ++k) {
      const auto j = static_cast<std::size_t>(s.neighbours[static_cast<std::size_t>(k)]);
      stress[i] += s.coefficients(0, k) * c.stress[j];
      e[i] += s.coefficients(0, k) * c.void_ratio[j];
    }
  };
  // With stress points (the staggered balance) the edges from a plate point into the sample carry the
  // stress next to the plate, half a spacing inside: their mean is the plate point's, no extrapolation
  // (which from the edges' means at the points overshot at the rims: the plate's q 16 % above the
  // sample's virial on 1 045 points, 4.7 % with the edges' mean; docs/sparc.md). A mean of admissible
  // states is admissible (see above), so it needs no fallback.
  std::vector<int> edges(c.size(), 0);
  std::vector<Tensor> sum(c.size(), Tensor::Zero());
  std::vector<double> e_sum(c.size(), 0.0);
  for (std::size_t k = 0; k < c.stress_points.size(); ++k)
    for (int end = 0; end < 2; ++end) {
      const auto a = static_cast<std::size_t>(c.stress_points.ends[k][end]);
      const auto b = static_cast<std::size_t>(c.stress_points.ends[k][1 - end]);
      if (!on_plate(a) || on_plate(b)) continue;
      ++edges[a];
      sum[a] += c.stress_points.stress[k];
      e_sum[a] += c.stress_points.void_ratio[k];
    }
  for (std::size_t i = 0; i < c.size(); ++i)
    if (edges[i] > 0) {
      stress[i] = sum[i] / edges[i];
      e[i] = e_sum[i] / edges[i];
    }
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!on_plate(i) || edges[i] > 0) continue;
    off_plate.clear();
    double reach = 0;
    for (const wmls::PointIndex j : operators.neighbours.of(i))
      if (!on_plate(static_cast<std::size_t>(j))) {
        off_plate.push_back(j);
        reach = std::max(reach, (x[static_cast<std::size_t>(j)] - x[i]).norm());
      }
    // 1.5 x the farthest: every neighbour keeps a weight well above the Gaussian's cut-off.
    extend(fit, i, 1.5 * reach);
    if (admissible && !admissible(i, stress[i], e[i])) {
      extend(mean, i, 1.5 * reach);
      fell_back[i] = true;
    }
  }
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!on_plate(i)) continue;
    const double grain_density = c.density[i] * (1.0 + c.void_ratio[i]);
    c.density[i] = grain_density / (1.0 + e[i]);
  }
  c.stress = std::move(stress);
  c.void_ratio = std::move(e);
  return fell_back;
}

RoughPlateStress::RoughPlateStress(cloud::PointCloud& c, double dt, const AdmissibleState& admissible)
    : dt_(dt), shift_(c.size(), Tensor::Zero()) {
  const auto rate = c.tensor_fields.find(kPlateRateCorrection);
  if (rate == c.tensor_fields.end()) return;  // the first step: no rate yet
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!on_a_plate(c, i)) continue;
    const Tensor t = c.stress[i] + dt * rate->second[i];
    if (admissible && !admissible(i, t, c.void_ratio[i])) continue;
    shift_[i] = dt * rate->second[i];
    c.stress[i] = t;
  }
}

void RoughPlateStress::extend(cloud::PointCloud& c, const Discretisation& operators, const AdmissibleState& admissible) const {
  const std::vector<Tensor> own = c.stress;
  const std::vector<bool> fell_back = extend_interior_to_rough_plates(c, operators, admissible);
  if (!c.tensor_fields.count(kPlateRateCorrection)) c.add_tensor_field(kPlateRateCorrection);
  std::vector<Tensor>& rate = c.tensor_fields.at(kPlateRateCorrection);
  for (std::size_t i = 0; i < c.size(); ++i)
    rate[i] = on_a_plate(c, i) && !fell_back[i] ? Tensor((c.stress[i] - own[i] + shift_[i]) / dt_) : Tensor::Zero();
}

}  // namespace mfsoil::scenario
