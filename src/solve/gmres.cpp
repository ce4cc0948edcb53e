#include "solve/gmres.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mfsoil::solve {

SolveReport gmres(const LinearOperator& a, const LinearOperator& precondition, const Eigen::VectorXd& b,
                  Eigen::VectorXd& x, const GmresSettings& settings, std::string_view name) {
  SolveReport report;
  const Eigen::Index n = b.size();
  if (x.size() != n) x = Eigen::VectorXd::Zero(n);
  const int m = std::max(1, settings.restart);
  const double b_norm = b.norm();
  if (b_norm == 0.0) {
    x.setZero();
    report.ok = true;
    return report;
  }
  const double target = settings.tolerance * b_norm;
  Eigen::VectorXd r(n), w(n), z(n);
  a(x, w);
  r = b - w;
  double beta = r.norm();
  Eigen::MatrixXd v(n, m + 1);
  Eigen::MatrixXd zs(settings.flexible ? n : 0, settings.flexible ? m : 0);
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(m + 1, m);
  Eigen::VectorXd cs(m), sn(m), g(m + 1);
  int iterations = 0;
  while (std::isfinite(beta) && beta > target && iterations < settings.max_iterations) {
    v.col(0) = r / beta;
    g.setZero();
    h.setZero();
    g[0] = beta;
    int k = 0;
    while (k < m && iterations < settings.max_iterations) {
      precondition(v.col(k), z);
      if (settings.flexible) zs.col(k) = z;
      a(z, w);
      ++iterations;
      // Classical Gram-Schmidt twice: as orthogonal as modified Gram-Schmidt's (more, when the
      // preconditioner is far from A^{-1} and the Krylov basis nearly dependent), and two
      // matrix-vector products instead of k + 1 dot products.
      for (int pass = 0; pass < 2; ++pass) {
        const Eigen::VectorXd c = v.leftCols(k + 1).transpose() * w;
        w.noalias() -= v.leftCols(k + 1) * c;
        h.col(k).head(k + 1) += c;
      }
      h(k + 1, k) = w.norm();
      const bool breakdown = !(h(k + 1, k) > 1e-300);
      if (!breakdown) v.col(k + 1) = w / h(k + 1, k);
      for (int i = 0; i < k; ++i) {
        const double t = cs[i] * h(i, k) + sn[i] * h(i + 1, k);
        h(i + 1, k) = -sn[i] * h(i, k) + cs[i] * h(i + 1, k);
        h(i, k) = t;
      }
      const double rho = std::hypot(h(k, k), h(k + 1, k));
      cs[k] = rho > 0.0 ? h(k, k) / rho : 1.0;
      sn[k] = rho > 0.0 ? h(k + 1, k) / rho : 0.0;
      h(k, k) = rho;
      h(k + 1, k) = 0.0;
      g[k + 1] = -sn[k] * g[k];
      g[k] = cs[k] * g[k];
      ++k;
      if (std::abs(g[k]) <= target || breakdown || !std::isfinite(g[k])) break;
    }
    const Eigen::VectorXd y = h.topLeftCorner(k, k).triangularView<Eigen::Upper>().solve(g.head(k));
    if (settings.flexible) {
      x.noalias() += zs.leftCols(k) * y;
    } else {
      precondition(v.leftCols(k) * y, z);
      x += z;
    }
    a(x, w);
    r = b - w;
    const double previous = beta;
    beta = r.norm();
    // A whole cycle without progress: restarting again would repeat it.
    if (!(beta < previous)) break;
  }
  report.iterations = iterations;
  report.relative_residual = beta / b_norm;
  report.ok = beta <= target && x.allFinite();
  if (!report.ok) {
    report.message = fmt::format("{} did not converge in {} iterations (relative residual {:.3g})", name,
                                 iterations, report.relative_residual);
  }
  return report;
}

}  // namespace mfsoil::solve
