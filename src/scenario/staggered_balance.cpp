#include "scenario/staggered_balance.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

#include "wmls/differential_operator.hpp"

namespace mfsoil::scenario {
namespace {

// cloud::make_stress_points's floor of edges a point: the stress points are remade when a point has
// fewer (a point added or merged by point management).
constexpr std::size_t kFewestEdges = 14;

// The share of an edge's own volume change u . d in its trace (cloud::edge_velocity_gradient). With
// none (the ends' mean trace alone) the volume change of a velocity alternating point by point is seen
// by no edge, since the ends' central gradients skip it: on the regular lattice a loose sample between
// smooth plates then grew alternating layers (void ratio 0.82 to 0.89) and q left the element test
// after eps1 = 0.045, 353 against 229 kPa at 0.1 (2e-4 a step). With a tenth it follows the element test
// (228.875 kPa at 0.1; the element test 228.865), and the nearly incompressible elastic sample between
// rough plates does not lock (q_virial 284.4 kPa on 273 points, the finite elements' 296.5; the whole
// own trace gives 520.6). Not enough on every cloud: on a lattice jittered by 0.35 (seed 3, loose sand)
// the step's Jacobian turned singular at eps1 = 0.0325 in a smooth sideways shear of the sample, soft
// because of the plate points' half-ball neighbourhoods; the share moves it but does not remove it (at
// that strain its singular value is 6e-6, 0.33, 9.0 and 33 for shares 0, 0.1, 0.15 and 0.3), 40
// neighbours at the plate points do (286: WmlsSettings::plate_neighbours; docs/sparc.md, "A singular
// step on irregular clouds"). u . d vanishes for quadratic velocities: the gradient stays exact for them.
constexpr double kOwnVolumeChange = 0.1;

// The cloud's stress points, or new ones on the current neighbours when it has none or a point has
// fewer than the floor of edges: an edge that stays keeps its state, a new one takes the mean of its
// ends' (stress, void ratio, the law's state variables).
cloud::StressPointFields current_stress_points(const Material& material, const cloud::PointCloud& c,
                                               const Discretisation& ops) {
  const cloud::StressPointFields& old = c.stress_points;
  if (ops.stencils.size() != c.size()) throw std::logic_error("the staggered balance needs the stencils of every point");
  std::vector<std::size_t> count(c.size(), 0);
  for (const auto& e : old.ends) ++count[static_cast<std::size_t>(e[0])], ++count[static_cast<std::size_t>(e[1])];
  if (old.size() > 0 && *std::min_element(count.begin(), count.end()) >= kFewestEdges) return old;

  // The operators' neighbours where they have them (the framework's), else a search within h.
  const cloud::NeighbourLists neighbours =
      ops.neighbours.size() == c.size() ? ops.neighbours : cloud::NeighbourSearch(c.position).radius_all(c.smoothing_length);
  const cloud::StressPoints made = cloud::make_stress_points(c.position, neighbours, 1.5, kFewestEdges);
  std::map<std::array<int, 2>, std::size_t> kept;
  for (std::size_t k = 0; k < old.size(); ++k) kept.emplace(old.ends[k], k);
  cloud::StressPointFields s;
  const std::size_t m = made.size();
  s.ends.assign(m, {});
  s.stress.assign(m, Tensor::Zero());
  s.void_ratio.assign(m, 0.0);
  for (const StateVariable& v : material.own_state_variables()) {
    if (v.kind == StateVariable::Kind::scalar)
      s.scalar_fields[v.name].resize(m);
    else
      s.tensor_fields[v.name].resize(m);
  }
  for (std::size_t k = 0; k < m; ++k) {
    const std::array<int, 2> ends{made.ends[k][0], made.ends[k][1]};
    s.ends[k] = ends;
    const auto found = kept.find(ends);
    const auto a = static_cast<std::size_t>(ends[0]), b = static_cast<std::size_t>(ends[1]);
    const auto take = [&](const auto& from_old, const auto& from_point, auto& to) {
      to[k] = found != kept.end() ? from_old[found->second] : 0.5 * (from_point[a] + from_point[b]);
    };
    take(old.stress, c.stress, s.stress);
    take(old.void_ratio, c.void_ratio, s.void_ratio);
    const auto carry = [&](auto& fields, const auto& old_fields, const auto& point_fields) {
      for (auto& [name, f] : fields) {
        const auto o = old_fields.find(name);
        if (found != kept.end() && o != old_fields.end())
          f[k] = o->second[found->second];
        else
          f[k] = 0.5 * (point_fields.at(name)[a] + point_fields.at(name)[b]);
      }
    };
    carry(s.scalar_fields, old.scalar_fields, c.scalar_fields);
    carry(s.tensor_fields, old.tensor_fields, c.tensor_fields);
  }
  return s;
}

}  // namespace

bool read_staggered_balance(const io::Config& table, bool fallback) {
  const std::string balance = table.string("balance", fallback ? "staggered" : "collocated");
  if (balance != "staggered" && balance != "collocated") table.fail("balance", "must be \"staggered\" or \"collocated\"");
  return balance == "staggered";
}

StaggeredBalance::StaggeredBalance(const Material& material, const cloud::PointCloud& cloud, const Discretisation& ops,
                                   std::span<const PointConditions> conditions, const MaterialStates& point_states,
                                   const OwnedPoints& owned, double dt, bool jaumann, VoidRatioRule void_ratio)
    : material_(material), ops_(ops), dt_(dt), jaumann_(jaumann), void_ratio_(void_ratio), fields_(current_stress_points(material, cloud, ops)),
      geometry_(cloud::stress_points_of(cloud.position, fields_.ends)), states_(material, fields_, point_states), own_(owned.own) {
  const std::size_t n = cloud.size(), m = fields_.size();
  d_.resize(m);
  for (std::size_t k = 0; k < m; ++k)
    d_[k] = cloud.position[static_cast<std::size_t>(fields_.ends[k][1])] - cloud.position[static_cast<std::size_t>(fields_.ends[k][0])];
  row_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    row_[i] = conditions[i].balance == PointConditions::Balance::momentum && conditions[i].kinematic < 3;
  // A point with its whole velocity prescribed (a rough plate's) has no equation with which to balance a
  // volume change, so its one-sided trace must not constrain its edges: an edge to it takes the other
  // end's trace alone. With the ends' mean the edges next to a bonded plate added one volume constraint
  // per plate point and a nearly incompressible elastic sample between rough plates locked: q 451.9 kPa
  // on 273 points against the finite elements' 296.5, 291.8 with the other end's trace (294.5 with
  // kOwnVolumeChange too, 284.4 with the plate points their edges' mean; docs/sparc.md).
  trace_share_.assign(m, 0.5);
  for (std::size_t k = 0; k < m; ++k) {
    const bool held0 = conditions[static_cast<std::size_t>(fields_.ends[k][0])].kinematic == 3;
    const bool held1 = conditions[static_cast<std::size_t>(fields_.ends[k][1])].kinematic == 3;
    if (held0 != held1) trace_share_[k] = held0 ? 0.0 : 1.0;
  }
  std::vector<char> at(n, 0);
  for (const std::size_t i : owned.equations) at[i] = row_[i];
  using wmls::DifferentialOperator;
  const std::vector<DifferentialOperator> divergence{DifferentialOperator::first(0), DifferentialOperator::first(1),
                                                     DifferentialOperator::first(2)};
  // A fit the edges' midpoints condition badly (beyond the run's bound, as a gradient stencil would be
  // grown) or not at all is made linear there: first order at that point. A point that point
  // management put into a hole had 8e11 (3e12, degenerate, in the sanitizers' build), and Newton stalled
  // on the quadratic fit's rounding above its target.
  wmls::StencilBuilder builder = ops.fit.builder(divergence), linear = ops.fit.builder(divergence, 1);
  try {
    divergence_ = cloud::stress_point_stencils(builder, cloud.position, geometry_, at, &linear, ops.fit.condition_bound);
  } catch (const wmls::StencilError& e) {
    throw StepFailure(e.point(), fmt::format("the divergence over the stress points of point {}: {}", e.point(), e.what()));
  }
  // The edges of this rank's staggered rows, and those whose first end it owns (sent to the others).
  edge_read_.assign(m, 0);
  for (const std::size_t i : owned.equations)
    if (at[i])
      for (const wmls::PointIndex k : geometry_.of_point[i]) edge_read_[static_cast<std::size_t>(k)] = 1;
  const auto [first, last] = owned_edges();
  for (std::size_t k = first; k < last; ++k) edge_read_[k] = 1;
  std::vector<char> read(n, 0);
  for (std::size_t k = 0; k < m; ++k)
    if (edge_read_[k]) read[static_cast<std::size_t>(fields_.ends[k][0])] = read[static_cast<std::size_t>(fields_.ends[k][1])] = 1;
  for (std::size_t i = 0; i < n; ++i)
    if (read[i]) points_read_.push_back(i);
}

std::pair<std::size_t, std::size_t> StaggeredBalance::owned_edges() const {
  const auto first_end_below = [&](Eigen::Index point) {
    return static_cast<std::size_t>(std::lower_bound(fields_.ends.begin(), fields_.ends.end(), point,
                                                     [](const std::array<int, 2>& e, Eigen::Index p) { return e[0] < p; }) -
                                    fields_.ends.begin());
  };
  return {first_end_below(own_.begin), first_end_below(own_.end)};
}

void StaggeredBalance::evaluate(const Eigen::VectorXd& x, int stride, std::span<const Tensor> point_gradient,
                                bool derivatives, EdgeIterate& it) const {
  const std::size_t m = fields_.size();
  const auto velocity = [&](int k) -> Vector3 { return x.segment<3>(stride * static_cast<Eigen::Index>(k)); };
  it.velocity_gradient.resize(m);
  it.stress.resize(m);
  if (derivatives) it.stress_by_gradient.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    if (!edge_read_[k]) continue;
    const auto [i, j] = fields_.ends[k];
    const Tensor l = cloud::edge_velocity_gradient(point_gradient[static_cast<std::size_t>(i)],
                                                   point_gradient[static_cast<std::size_t>(j)], velocity(i), velocity(j), d_[k],
                                                   trace_share_[k], kOwnVolumeChange);
    const Tensor& t = fields_.stress[k];
    double e = fields_.void_ratio[k];
    if (void_ratio_.law_at_end) {
      e = void_ratio_.next(e, l.trace(), dt_);
      if (!(e > 0.0 && std::isfinite(e)))
        throw StepFailure(i, fmt::format("the void ratio would fall to {:.3g} at the stress point between points {} and {} "
                                         "(step too long?)", e, i, j));
    }
    Jacobian6 dh_dd;
    const Tensor rate =
        material_stress_rate(material_, t, l, states_.law_void_ratio(k, e), states_.at(k, dt_), jaumann_, &dh_dd);
    it.velocity_gradient[k] = l;
    it.stress[k] = t + dt_ * rate;
    if (!it.stress[k].allFinite())
      throw StepFailure(i, fmt::format("non-finite stress at the stress point between points {} and {}", i, j));
    if (derivatives) it.stress_by_gradient[k] = dt_ * stress_rate_by_velocity_gradient(dh_dd, t, jaumann_);
  }
  it.divergence = divergence_of(it.stress);
}

std::vector<Vector3> StaggeredBalance::divergence_of(std::span<const Tensor> t) const {
  std::vector<Vector3> div(divergence_.size(), Vector3::Constant(std::nan("")));
  for (std::size_t i = 0; i < divergence_.size(); ++i) {
    const wmls::Stencil& s = divergence_[i];
    if (s.neighbours.empty()) continue;
    Vector3 sum = Vector3::Zero();  // (div T)_a = sum_c d T_ac / d x_c
    for (int kk = 0; kk < s.size(); ++kk) {
      const Tensor& tk = t[static_cast<std::size_t>(s.neighbours[static_cast<std::size_t>(kk)])];
      for (int c = 0; c < 3; ++c) sum += s.coefficients(c, kk) * tk.col(c);
    }
    div[i] = sum;
  }
  return div;
}

std::vector<Vector3> StaggeredBalance::divergence_change(const EdgeIterate& it, const Eigen::VectorXd& x, int stride,
                                                         std::span<const Tensor> point_gradient_change) const {
  const auto velocity = [&](int k) -> Vector3 { return x.segment<3>(stride * static_cast<Eigen::Index>(k)); };
  std::vector<Tensor> change(fields_.size(), Tensor::Zero());
  for (std::size_t k = 0; k < fields_.size(); ++k) {
    if (!edge_read_[k]) continue;
    const auto [i, j] = fields_.ends[k];
    const Tensor dl = cloud::edge_velocity_gradient(point_gradient_change[static_cast<std::size_t>(i)],
                                                    point_gradient_change[static_cast<std::size_t>(j)], velocity(i),
                                                    velocity(j), d_[k], trace_share_[k], kOwnVolumeChange);
    change[k] = from_nine_components(it.stress_by_gradient[k] * nine_components(dl));
  }
  return divergence_of(change);
}

void StaggeredBalance::add_divergence_derivative(std::size_t i, const EdgeIterate& it, double scale,
                                                 BlockRow<Tensor>& row) const {
  const wmls::Stencil& s = divergence_[i];
  for (int kk = 0; kk < s.size(); ++kk) {
    const auto k = static_cast<std::size_t>(s.neighbours[static_cast<std::size_t>(kk)]);
    const Vector3 weight{s.coefficients(0, kk), s.coefficients(1, kk), s.coefficients(2, kk)};
    const StressByGradient& mk = it.stress_by_gradient[k];
    // L_k = Lbar + u d^T + (((s - 1/2) (tr L_i - tr L_j) - (1 - o) u . d) / 3) I with
    // u = (v_j - v_i - Lbar d) / |d|^2, s the first end's share of the trace and o the share of the edge's
    // own volume change (cloud::edge_velocity_gradient), Lbar(g, b) = sum_p v_p(g) wbar_p(b), wbar_p the
    // ends' mean gradient weights. So dL_k(a', b') / dv_p(g) = delta_a'g w_p(b') + delta_a'b' t_p(g) / 3
    // with, through the ends' gradients, w_p = (I - d d^T / |d|^2) wbar_p and
    // t_p = (1 - o) d (d . wbar_p) / |d|^2 +- (2 s - 1) wbar_p (+ for the first end's stencil), and through
    // the ends' velocities w_p = +-d / |d|^2, t_p = -+(1 - o) d / |d|^2 (+ for the second end); and
    // d(div)_a / dv_p(g) = sum_c weight_c sum_a'b' dT_k(a, c) / dL(a', b') dL(a', b') / dv_p(g).
    // The edge's part of every block, once: wt(a, 3g + b) = sum_c weight_c dT_k(a, c) / dL(g, b), and its
    // trace over (g, b), which the trace term of dL_k meets.
    Eigen::Matrix<double, 3, 9> wt = Eigen::Matrix<double, 3, 9>::Zero();
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) wt.row(a) += weight[c] * mk.row(3 * a + c);
    const Vector3 trace = wt.col(0) + wt.col(4) + wt.col(8);
    const auto add = [&](std::size_t p, const Vector3& w, const Vector3& t) {
      Tensor& block = row.at(p);
      for (int g = 0; g < 3; ++g) block.col(g) -= scale * (wt.middleCols<3>(3 * g) * w + trace * (t[g] / 3.0));
    };
    const Vector3& d = d_[k];
    const double d2 = d.squaredNorm();
    const Tensor across = Tensor::Identity() - d * d.transpose() / d2;
    const double unshared = 2.0 * trace_share_[k] - 1.0;
    for (const int end : {0, 1}) {
      const wmls::Stencil& se = ops_.stencils[static_cast<std::size_t>(fields_.ends[k][static_cast<std::size_t>(end)])];
      const double trace_part = end == 0 ? unshared : -unshared;
      for (int q = 0; q < se.size(); ++q) {
        const Vector3 wbar = 0.5 * gradient_weights(se, q);
        add(static_cast<std::size_t>(se.neighbours[static_cast<std::size_t>(q)]), across * wbar,
            d * ((1.0 - kOwnVolumeChange) * d.dot(wbar) / d2) + trace_part * wbar);
      }
    }
    const Vector3 along = d / d2;
    add(static_cast<std::size_t>(fields_.ends[k][1]), along, -(1.0 - kOwnVolumeChange) * along);
    add(static_cast<std::size_t>(fields_.ends[k][0]), -along, (1.0 - kOwnVolumeChange) * along);
  }
}

cloud::StressPointFields StaggeredBalance::advanced(EdgeIterate it) const {
  const auto [first, last] = owned_edges();
  const solve::Rows mine{static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(last)};
  gather_points(it.velocity_gradient, mine);
  gather_points(it.stress, mine);
  cloud::StressPointFields next = fields_;
  states_.advance(next, it.velocity_gradient, dt_, jaumann_);
  for (std::size_t k = 0; k < next.size(); ++k) {
    next.stress[k] = 0.5 * (it.stress[k] + it.stress[k].transpose());
    next.void_ratio[k] = void_ratio_.next(next.void_ratio[k], it.velocity_gradient[k].trace(), dt_);
    if (!(next.void_ratio[k] > 0.0 && std::isfinite(next.void_ratio[k])))
      throw StepFailure(next.ends[k][0], fmt::format("the void ratio e = {:.6g} is not positive at the stress point "
                                                     "between points {} and {} (step too long?)",
                                                     next.void_ratio[k], next.ends[k][0], next.ends[k][1]));
  }
  return next;
}

void StaggeredBalance::accept(cloud::PointCloud& cloud, cloud::StressPointFields advanced) const {
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!row_[i] || geometry_.of_point[i].empty()) continue;
    Tensor sum = Tensor::Zero();
    for (const wmls::PointIndex k : geometry_.of_point[i]) sum += advanced.stress[static_cast<std::size_t>(k)];
    cloud.stress[i] = sum / static_cast<double>(geometry_.of_point[i].size());
  }
  cloud.stress_points = std::move(advanced);
}

}  // namespace mfsoil::scenario
