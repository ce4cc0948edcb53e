// staggered_study CONFIG [--set KEY=VALUE]... [--edges F] [--divergence incident|M] [--spectrum DOFS]
//
// A study for developers, not a benchmark: the momentum balance of linear elasticity, div(C : grad u),
// on a run's initial cloud (its neighbours, smoothing lengths and gradient stencils as `mfsoil run` makes
// them), discretised three ways, to see which of them is free of the odd-even mode that the composed
// operator of SPARC and FPM has (docs/sparc.md, "What drives the layers' odd-even mode"):
//
//   composed  div_h(C : grad_h u): the point's stress from its central gradient, its divergence from
//             the neighbours' stresses (today's rows; blind to a mode that alternates point by point)
//   compact   C :: grad grad_h u on second-derivative stencils (SPARC's preconditioner matrix)
//   staggered the stress at the midpoints of the edges between close neighbours (a second, virtual
//             cloud of stress points), from the edge's velocity gradient
//                 L_e = Lbar - (Lbar d - (u_j - u_i)) (x) d / |d|^2,  Lbar = (L_i + L_j) / 2,
//             whose component along the edge is the difference of the two ends' values (so it sees a
//             point's own value, which a central gradient skips) and which is exact for quadratic u
//             (the midpoint rule); the divergence at a point is a WMLS fit over stress points around it.
//             The stored stress of such a scheme would live at the stress points, so the step's
//             operator and the stored stress's balance are the same one.
//
// For each it prints: the error on a quadratic field (all three are exact there: a check of this code),
// the truncation error on a smooth field, the error of the solved Dirichlet problem (u given on the
// boundary points, the balance at the interior ones) and the iterations of GMRES + GAMG on it; with
// --spectrum DOFS (clouds of at most DOFS interior unknowns: a dense eigensolve) the smallest eigenvalues
// of the interior block with the roughness of their modes (the share of a mode that the point's own fit
// of its neighbours does not reproduce: 0 smooth, 1 point by point). --edges F: edges join points closer
// than F times the mean distance to a point's six nearest (default 1.5: a lattice's axis and
// face-diagonal neighbours). --divergence: the stress points of a point's divergence fit, those of its
// own edges ("incident", the default) or its M nearest.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <fmt/format.h>

#include "cloud/neighbour_search.hpp"
#include "cloud/stress_points.hpp"
#include "io/config.hpp"
#include "scenario/apparatus.hpp"
#include "scenario/kinematics.hpp"
#include "scenario/scenario.hpp"
#include "solve/linear_solver.hpp"
#include "solve/petsc.hpp"
#include "study_options.hpp"

namespace {

using namespace mfsoil;
using Sparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;
using Triplets = std::vector<Eigen::Triplet<double>>;

constexpr const char* kUsage =
    "staggered_study CONFIG [--set KEY=VALUE]... [--edges F] [--divergence incident|M] [--spectrum DOFS]";

[[noreturn]] void usage(const std::string& why) { bench::usage_error("staggered_study", kUsage, why); }

double number(const std::string& text, const std::string& what) {
  return bench::study_number("staggered_study", kUsage, text, what);
}

constexpr double kLambda = 0.4, kMu = 0.4;  // E = 1, nu = 0.25

// sigma(a, c) = lambda tr(L) delta_ac + mu (L_ac + L_ca), on the 9 components 3a + c.
Eigen::Matrix<double, 9, 9> elasticity() {
  Eigen::Matrix<double, 9, 9> c = Eigen::Matrix<double, 9, 9>::Zero();
  for (int a = 0; a < 3; ++a)
    for (int q = 0; q < 3; ++q) {
      c(3 * a + q, 3 * a + q) += kMu;
      c(3 * a + q, 3 * q + a) += kMu;
      if (a == q)
        for (int b = 0; b < 3; ++b) c(3 * a + a, 3 * b + b) += kLambda;
    }
  return c;
}

Sparse block_diagonal(const Eigen::Matrix<double, 9, 9>& c, Eigen::Index blocks) {
  Triplets t;
  for (Eigen::Index k = 0; k < blocks; ++k)
    for (int r = 0; r < 9; ++r)
      for (int q = 0; q < 9; ++q)
        if (c(r, q) != 0) t.emplace_back(9 * k + r, 9 * k + q, c(r, q));
  Sparse m(9 * blocks, 9 * blocks);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

// The divergence rows at the interior points from a 9-component field at `sites`, with the derivative
// stencils s[i] (rows d/dx, d/dy, d/dz) over site indices.
Sparse divergence(const std::vector<wmls::Stencil>& s, const std::vector<char>& interior, Eigen::Index sites) {
  Triplets t;
  const auto n = static_cast<Eigen::Index>(s.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!interior[static_cast<std::size_t>(i)]) continue;
    const wmls::Stencil& si = s[static_cast<std::size_t>(i)];
    for (int jj = 0; jj < si.size(); ++jj) {
      const Eigen::Index j = si.neighbours[static_cast<std::size_t>(jj)];
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c) t.emplace_back(3 * i + a, 9 * j + 3 * a + c, si.coefficients(c, jj));
    }
  }
  Sparse m(3 * n, 9 * sites);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

// L_j(a, b) = sum_k g_jk(b) u_k(a) at every point.
Sparse point_gradient(const scenario::Discretisation& ops) {
  Triplets t;
  const auto n = static_cast<Eigen::Index>(ops.stencils.size());
  for (Eigen::Index j = 0; j < n; ++j) {
    const wmls::Stencil& s = ops.stencils[static_cast<std::size_t>(j)];
    for (int kk = 0; kk < s.size(); ++kk)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          t.emplace_back(9 * j + 3 * a + b, 3 * s.neighbours[static_cast<std::size_t>(kk)] + a, s.coefficients(b, kk));
  }
  Sparse m(9 * n, 3 * n);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

// L_e (cloud::edge_velocity_gradient) at every stress point as a map of the points' velocities: the
// function is linear, so its responses to a unit gradient component at an end and to a unit velocity
// component are the map's entries, composed with the ends' gradient stencils g.
Sparse edge_gradient(const cloud::PointCloud& c, const cloud::StressPoints& e, const Sparse& g) {
  Triplets t;
  const auto m = static_cast<Eigen::Index>(e.size());
  const Eigen::Matrix3d zero = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < m; ++k) {
    const auto [i, j] = e.ends[static_cast<std::size_t>(k)];
    const Vector3 d = c.position[static_cast<std::size_t>(j)] - c.position[static_cast<std::size_t>(i)];
    for (int a = 0; a < 3; ++a)
      for (int bp = 0; bp < 3; ++bp) {
        Eigen::Matrix3d unit = zero;
        unit(a, bp) = 1.0;
        const Eigen::Matrix3d by_end = cloud::edge_velocity_gradient(unit, zero, Vector3::Zero(), Vector3::Zero(), d);
        for (const int end : {i, j})
          for (Sparse::InnerIterator it(g, 9 * end + 3 * a + bp); it; ++it)
            for (int r = 0; r < 3; ++r)
              for (int q = 0; q < 3; ++q)
                if (by_end(r, q) != 0) t.emplace_back(9 * k + 3 * r + q, it.col(), it.value() * by_end(r, q));
      }
    for (int a = 0; a < 3; ++a) {
      const Eigen::Matrix3d by_velocity = cloud::edge_velocity_gradient(zero, zero, Vector3::Zero(), Vector3::Unit(a), d);
      for (int r = 0; r < 3; ++r)
        for (int q = 0; q < 3; ++q)
          if (by_velocity(r, q) != 0) {
            t.emplace_back(9 * k + 3 * r + q, 3 * j + a, by_velocity(r, q));
            t.emplace_back(9 * k + 3 * r + q, 3 * i + a, -by_velocity(r, q));
          }
    }
  }
  Sparse out(9 * m, 3 * static_cast<Eigen::Index>(c.size()));
  out.setFromTriplets(t.begin(), t.end());
  return out;
}

// The divergence stencils over the stress points: cloud::stress_point_stencils (a point's own edges),
// or with --divergence M its M nearest stress points.
std::vector<wmls::Stencil> stress_point_divergence(const cloud::PointCloud& c, const scenario::Discretisation& ops,
                                                   const cloud::StressPoints& e, const std::vector<char>& interior,
                                                   int nearest) {
  using wmls::DifferentialOperator;
  wmls::StencilBuilder builder =
      ops.fit.builder({DifferentialOperator::first(0), DifferentialOperator::first(1), DifferentialOperator::first(2)});
  if (nearest <= 0) return cloud::stress_point_stencils(builder, c.position, e, interior);
  const cloud::NeighbourSearch search(e.midpoint);
  std::vector<wmls::Stencil> out(c.size());
  std::vector<wmls::PointIndex> sites;
  std::vector<double> distance;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!interior[i]) continue;
    search.nearest(c.position[i], nearest, sites, distance);
    double farthest = 0;
    for (const auto k : sites) farthest = std::max(farthest, (e.midpoint[static_cast<std::size_t>(k)] - c.position[i]).norm());
    builder.build(e.midpoint, c.position[i], static_cast<wmls::PointIndex>(i), sites, 1.2 * farthest, out[i]);
  }
  return out;
}

Sparse compact(const scenario::Discretisation& ops, const std::vector<char>& interior) {
  Triplets t;
  const auto n = static_cast<Eigen::Index>(ops.stencils.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!interior[static_cast<std::size_t>(i)]) continue;
    const wmls::Stencil& s = ops.second_derivatives[static_cast<std::size_t>(i)];
    for (int kk = 0; kk < s.size(); ++kk) {
      const Eigen::Index k = s.neighbours[static_cast<std::size_t>(kk)];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          double w = (kLambda + kMu) * s.coefficients(scenario::kComponent[a][b], kk);
          if (a == b)
            for (int q = 0; q < 3; ++q) w += kMu * s.coefficients(scenario::kComponent[q][q], kk);
          t.emplace_back(3 * i + a, 3 * k + b, w);
        }
    }
  }
  Sparse m(3 * n, 3 * n);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

using Field = std::function<Vector3(const Vector3&)>;

// div(C : grad u) at x by central differences of fourth order (step delta).
Vector3 exact_balance(const Field& u, const Vector3& x, double delta) {
  const auto d1 = [&](const Field& f, int b, const Vector3& y) -> Vector3 {
    Vector3 e = Vector3::Zero();
    e[b] = delta;
    return (8.0 * (f(y + e) - f(y - e)) - (f(y + 2 * e) - f(y - 2 * e))) / (12.0 * delta);
  };
  Vector3 out = Vector3::Zero();
  for (int c = 0; c < 3; ++c) {
    // column c of sigma as a field, differentiated along c
    const Field column = [&](const Vector3& y) -> Vector3 {
      Eigen::Matrix3d l;
      for (int b = 0; b < 3; ++b) l.col(b) = d1(u, b, y);
      const Eigen::Matrix3d sigma = kLambda * l.trace() * Eigen::Matrix3d::Identity() + kMu * (l + l.transpose());
      return sigma.col(c);
    };
    out += d1(column, c, x);
  }
  return out;
}

Eigen::VectorXd sample(const cloud::PointCloud& c, const Field& u) {
  Eigen::VectorXd out(3 * static_cast<Eigen::Index>(c.size()));
  for (std::size_t i = 0; i < c.size(); ++i) out.segment<3>(3 * static_cast<Eigen::Index>(i)) = u(c.position[i]);
  return out;
}

// The share of v that the point's own fit (value row) of its neighbours does not reproduce.
double roughness(const scenario::Discretisation& ops, const std::vector<char>& interior, const Eigen::VectorXd& v) {
  double off = 0, all = 0;
  for (std::size_t i = 0; i < ops.stencils.size(); ++i) {
    if (!interior[i]) continue;
    const wmls::Stencil& s = ops.stencils[i];
    Vector3 fit = Vector3::Zero();
    for (int kk = 0; kk < s.size(); ++kk)
      fit += s.coefficients(3, kk) * v.segment<3>(3 * s.neighbours[static_cast<std::size_t>(kk)]);
    off += (v.segment<3>(3 * static_cast<Eigen::Index>(i)) - fit).squaredNorm();
    all += v.segment<3>(3 * static_cast<Eigen::Index>(i)).squaredNorm();
  }
  return std::sqrt(off / all);
}

}  // namespace

int main(int argc, char** argv) {
  const bench::StudyOptions o = bench::read_study_options(argc, argv, "staggered_study", kUsage);
  const std::string& config = o.config;
  double factor = 1.5;
  int nearest = 0;
  long spectrum_dofs = 0;
  for (const auto& [option, value] : o.options) {
    if (option == "--edges") {
      factor = number(value, "--edges");
    } else if (option == "--divergence") {
      nearest = value == "incident" ? 0 : static_cast<int>(number(value, "--divergence"));
    } else if (option == "--spectrum") {
      spectrum_dofs = static_cast<long>(number(value, "--spectrum"));
    } else {
      usage("unknown option " + option);
    }
  }
  try {
    io::Config cfg = bench::study_config(o);
    const scenario::Scenario s = scenario::read_scenario(cfg, std::filesystem::path(config).parent_path());
    cloud::PointCloud cloud = scenario::make_initial_cloud(s);
    scenario::OperatorBuilder builder(s.wmls);
    scenario::Discretisation ops = builder.build(cloud);
    const std::size_t n = cloud.size();
    std::vector<char> interior(n);
    std::size_t interior_count = 0;
    for (std::size_t i = 0; i < n; ++i) interior_count += (interior[i] = cloud.tag[i] == cloud::BoundaryTag::interior);
    const cloud::StressPoints edges = cloud::make_stress_points(cloud.position, ops.neighbours, factor);
    std::vector<double> per_point;
    for (std::size_t i = 0; i < n; ++i)
      if (interior[i]) per_point.push_back(static_cast<double>(edges.of_point[i].size()));
    std::sort(per_point.begin(), per_point.end());
    std::printf("%zu points (%zu interior), %zu edges (interior points: %g to %g, median %g each); divergence over %s\n",
                n, interior_count, edges.size(), per_point.front(), per_point.back(), per_point[per_point.size() / 2],
                nearest > 0 ? fmt::format("the {} nearest stress points", nearest).c_str() : "the point's own edges");

    const Sparse g = point_gradient(ops);
    const auto cn = static_cast<Eigen::Index>(n);
    const Sparse composed = divergence(ops.stencils, interior, cn) * block_diagonal(elasticity(), cn) * g;
    const std::vector<wmls::Stencil> edge_div = stress_point_divergence(cloud, ops, edges, interior, nearest);
    double worst_condition = 0;
    std::size_t worst_point = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (edge_div[i].condition > worst_condition) {
        worst_condition = edge_div[i].condition;
        worst_point = i;
      }
    std::printf("divergence fits over stress points: condition number up to %.3g (point %zu, %zu edges)\n",
                worst_condition, worst_point, edges.of_point[worst_point].size());
    const Sparse staggered = divergence(edge_div, interior, static_cast<Eigen::Index>(edges.size())) *
                             block_diagonal(elasticity(), static_cast<Eigen::Index>(edges.size())) *
                             edge_gradient(cloud, edges, g);
    const Sparse compact_rows = compact(ops, interior);
    const std::vector<std::pair<std::string, const Sparse*>> operators{
        {"composed", &composed}, {"compact", &compact_rows}, {"staggered", &staggered}};

    double height = 0, spacing = 0;
    for (std::size_t i = 0; i < n; ++i) {
      height = std::max(height, cloud.position[i][0]);
      spacing += cloud.smoothing_length[i];
    }
    spacing /= static_cast<double>(n);
    const double k = M_PI / height;
    const Field quadratic = [](const Vector3& x) -> Vector3 {
      return {x[0] * x[0] + 0.5 * x[1] * x[2], x[1] * x[1] - x[0] * x[2], 0.3 * x[2] * x[2] + x[0] * x[1]};
    };
    const Field smooth = [k](const Vector3& x) -> Vector3 {
      return {std::sin(k * x[0] + 0.3) * std::cos(k * x[1]) * std::cos(k * x[2]),
              std::cos(k * x[0]) * std::sin(k * x[1] + 0.2) * std::cos(k * x[2]),
              std::sin(k * x[0]) * std::sin(k * x[1]) * std::cos(k * x[2] + 0.1)};
    };
    Eigen::VectorXd exact_q(3 * cn), exact_s(3 * cn);
    for (std::size_t i = 0; i < n; ++i) {
      exact_q.segment<3>(3 * static_cast<Eigen::Index>(i)) = exact_balance(quadratic, cloud.position[i], 1e-3 * height);
      exact_s.segment<3>(3 * static_cast<Eigen::Index>(i)) = exact_balance(smooth, cloud.position[i], 1e-3 / k);
    }
    const Eigen::VectorXd uq = sample(cloud, quadratic), us = sample(cloud, smooth);
    const auto interior_max = [&](const Eigen::VectorXd& v) {
      double m = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (interior[i]) m = std::max(m, v.segment<3>(3 * static_cast<Eigen::Index>(i)).lpNorm<Eigen::Infinity>());
      return m;
    };
    std::printf("mean smoothing length %.4g m, height %.4g m\n", spacing, height);
    for (const auto& [name, op] : operators) {
      const double quad = interior_max(*op * uq - exact_q) / interior_max(exact_q);
      const double trunc = interior_max(*op * us - exact_s) / interior_max(exact_s);
      // The Dirichlet problem: the balance at interior points, u given at boundary points.
      Triplets t;
      Eigen::VectorXd rhs(3 * cn);
      for (Eigen::Index r = 0; r < 3 * cn; ++r) {
        if (interior[static_cast<std::size_t>(r / 3)]) {
          for (Sparse::InnerIterator it(*op, r); it; ++it) t.emplace_back(r, it.col(), it.value());
          rhs[r] = exact_s[r];
        } else {
          t.emplace_back(r, r, 1.0);
          rhs[r] = us[r];
        }
      }
      Eigen::SparseMatrix<double> a(3 * cn, 3 * cn);
      a.setFromTriplets(t.begin(), t.end());
      Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(a);
      std::string solved = "singular";
      if (lu.info() == Eigen::Success) {
        const Eigen::VectorXd u = lu.solve(rhs);
        solved = fmt::format("{:.3e}", (u - us).lpNorm<Eigen::Infinity>() / us.lpNorm<Eigen::Infinity>());
      }
      // GMRES + GAMG (smoothed aggregation on the rigid-body motions) on the same system: the
      // iterations a scalable solve needs with this operator.
      solve::SolverSettings settings;
      settings.preset = "gamg";
      settings.options = "-ksp_max_it 2000";
      solve::LinearSolver krylov(solve::System::velocity, settings);
      Eigen::MatrixXd modes = Eigen::MatrixXd::Zero(3 * cn, 6);
      for (std::size_t i = 0; i < n; ++i) {
        const auto r = 3 * static_cast<Eigen::Index>(i);
        const Vector3& x = cloud.position[i];
        modes.block<3, 3>(r, 0).setIdentity();
        modes.block<3, 3>(r, 3) << 0, -x[2], x[1], x[2], 0, -x[0], -x[1], x[0], 0;
      }
      krylov.set_near_null_space(modes);
      krylov.set_matrix(solve::SparseMatrix(a));
      krylov.set_tolerance(1e-8);
      Eigen::VectorXd x = Eigen::VectorXd::Zero(3 * cn);
      const solve::SolveReport its = krylov.solve(rhs, x);
      std::printf("%-9s quadratic %.1e  truncation %.3e  solution error %s  nonzeros/row %.1f  gamg %d its (%s)\n",
                  name.c_str(), quad, trunc, solved.c_str(), static_cast<double>(op->nonZeros()) / (3.0 * interior_count),
                  its.iterations, its.reason.c_str());
    }
    if (spectrum_dofs > 0 && static_cast<long>(3 * interior_count) <= spectrum_dofs) {
      std::vector<Eigen::Index> rows;
      for (std::size_t i = 0; i < n; ++i)
        if (interior[i])
          for (int a = 0; a < 3; ++a) rows.push_back(3 * static_cast<Eigen::Index>(i) + a);
      const auto m = static_cast<Eigen::Index>(rows.size());
      double reference = 0;
      for (const auto& [name, op] : operators) {
        const Eigen::MatrixXd dense = -Eigen::MatrixXd(*op);
        Eigen::MatrixXd block(m, m);
        for (Eigen::Index r = 0; r < m; ++r)
          for (Eigen::Index q = 0; q < m; ++q) block(r, q) = dense(rows[static_cast<std::size_t>(r)], rows[static_cast<std::size_t>(q)]);
        const Eigen::EigenSolver<Eigen::MatrixXd> eig(block);
        const Eigen::VectorXcd values = eig.eigenvalues();
        const Eigen::MatrixXcd vectors = eig.eigenvectors();  // computed by each call: once
        Eigen::VectorXi order = Eigen::VectorXi::LinSpaced(static_cast<int>(m), 0, static_cast<int>(m) - 1);
        std::sort(order.data(), order.data() + order.size(),
                  [&values](int x, int y) { return std::abs(values[x]) < std::abs(values[y]); });
        if (name == "compact") reference = std::abs(values[order[0]]);
        int negative = 0, complex = 0;
        double most_negative = 0;
        for (Eigen::Index r = 0; r < m; ++r) {
          const std::complex<double> l = values[r];
          if (l.real() < 0) ++negative;
          most_negative = std::min(most_negative, l.real());
          if (std::abs(l.imag()) > 1e-8 * std::abs(l)) ++complex;
        }
        std::printf("%-9s eigenvalues with Re < 0: %d (lowest %.3e), complex: %d; smallest |l|, roughness of the mode:\n  ",
                    name.c_str(), negative, most_negative, complex);
        for (int r = 0; r < 8 && r < m; ++r) {
          const Eigen::Index at = order[r];
          // The mode's real shape: each entry's modulus with the sign of its real part.
          Eigen::VectorXd mode = Eigen::VectorXd::Zero(3 * cn);
          for (Eigen::Index q = 0; q < m; ++q)
            mode[rows[static_cast<std::size_t>(q)]] = std::abs(vectors(q, at)) * (vectors(q, at).real() < 0 ? -1.0 : 1.0);
          std::printf(" %.3g%+.2gi (%.2f)", values[at].real(), values[at].imag(), roughness(ops, interior, mode));
        }
        std::printf("\n");
      }
      std::printf("(the compact operator's smallest |l|: %.4g)\n", reference);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "staggered_study: %s\n", e.what());
    return 2;
  }
  solve::finish_petsc();
  return 0;
}
