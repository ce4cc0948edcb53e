#include "wmls/stencil.hpp"

#include <fmt/format.h>

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace mfsoil::wmls {
namespace {

std::string where(PointIndex index, const Eigen::Vector3d& x) {
  if (index < 0) return fmt::format("WMLS stencil at ({:g}, {:g}, {:g})", x[0], x[1], x[2]);
  return fmt::format("WMLS stencil at point {} ({:g}, {:g}, {:g})", index, x[0], x[1], x[2]);
}

// 1-norm condition number of an upper triangular R and its inverse, or infinity when R is singular
// to working precision (a zero or underflowing pivot). R^{-1} is formed because S = R^{-1} Q^T W needs
// it anyway (D^3/3 flops, small against the QR); its 1-norm is then exact, not an estimate.
double invert_triangular(const Eigen::Ref<const Eigen::MatrixXd>& r, Eigen::MatrixXd& rinv) {
  const Eigen::Index n = r.rows();
  if (n == 0) {
    rinv.resize(0, 0);
    return 1.0;
  }
  const double largest = r.diagonal().cwiseAbs().maxCoeff();
  if (!(r.diagonal().cwiseAbs().minCoeff() > largest * std::numeric_limits<double>::epsilon())) {
    return std::numeric_limits<double>::infinity();
  }
  // Column c of R^{-1} solves R x = e_c; by columns of R (contiguous), only the top c + 1 entries.
  rinv.setZero(n, n);
  for (Eigen::Index c = 0; c < n; ++c) {
    auto x = rinv.col(c);
    x[c] = 1.0;
    for (Eigen::Index j = c; j >= 0; --j) {
      x[j] /= r(j, j);
      x.head(j) -= x[j] * r.col(j).head(j);
    }
  }
  double norm_r = 0.0, norm_rinv = 0.0;  // max column sums of the upper triangles
  for (Eigen::Index c = 0; c < n; ++c) {
    norm_r = std::max(norm_r, r.col(c).head(c + 1).cwiseAbs().sum());
    norm_rinv = std::max(norm_rinv, rinv.col(c).head(c + 1).cwiseAbs().sum());
  }
  return norm_r * norm_rinv;
}

// Householder QR of the N x D matrix a in place (Golub & Van Loan, Sect. 5.2, with H_j = I - tau_j v_j v_j^T
// and v_j(0) = 1): R in the upper triangle, the rest of each v_j below the diagonal. Written out because
// at N ~ 45, D = 10 Eigen's HouseholderQR spends more time dispatching its general blocks (a gemv and a
// rank-1 update per reflector through dynamic-size expressions) than in arithmetic: this loop over
// contiguous column segments is the same algorithm with the same backward stability, and faster
// (docs/benchmarks.md).
void householder_qr(Eigen::MatrixXd& a, Eigen::VectorXd& tau) {
  const Eigen::Index n = a.rows(), d = a.cols();
  tau.resize(d);
  for (Eigen::Index j = 0; j < d; ++j) {
    const Eigen::Index below = n - j - 1;
    double* x = &a(j, j);
    Eigen::Map<Eigen::VectorXd> v(x + 1, below);
    const double alpha = x[0], sigma = v.squaredNorm();
    if (!(sigma > 0.0)) {  // nothing below the diagonal: H_j = I
      tau[j] = 0.0;
      continue;
    }
    const double norm = std::sqrt(alpha * alpha + sigma);
    const double beta = alpha <= 0.0 ? norm : -norm;  // sign opposite to alpha: no cancellation in alpha - beta
    tau[j] = (beta - alpha) / beta;
    v *= 1.0 / (alpha - beta);
    x[0] = beta;
    for (Eigen::Index c = j + 1; c < d; ++c) {
      double* col = &a(j, c);
      Eigen::Map<Eigen::VectorXd> tail(col + 1, below);
      const double s = tau[j] * (col[0] + v.dot(tail));
      col[0] -= s;
      tail -= s * v;
    }
  }
}

// y := Q y = H_0 H_1 ... H_{D-1} y for the reflectors stored by householder_qr (y: N x K).
void apply_q(const Eigen::MatrixXd& qr, const Eigen::VectorXd& tau, Eigen::MatrixXd& y) {
  const Eigen::Index n = qr.rows(), d = qr.cols();
  for (Eigen::Index j = d - 1; j >= 0; --j) {
    if (tau[j] == 0.0) continue;
    const Eigen::Index below = n - j - 1;
    const Eigen::Map<const Eigen::VectorXd> v(&qr(j, j) + 1, below);
    for (Eigen::Index c = 0; c < y.cols(); ++c) {
      double* col = &y(j, c);
      Eigen::Map<Eigen::VectorXd> tail(col + 1, below);
      const double s = tau[j] * (col[0] + v.dot(tail));
      col[0] -= s;
      tail -= s * v;
    }
  }
}

}  // namespace

double Stencil::apply(int k, std::span<const double> f) const {
  double s = 0.0;
  for (std::size_t j = 0; j < neighbours.size(); ++j) {
    s += coefficients(k, static_cast<Eigen::Index>(j)) * f[static_cast<std::size_t>(neighbours[j])];
  }
  return s;
}

double Stencil::apply(int k, std::span<const double> f, std::span<const double> g) const {
  double s = apply(k, f);
  for (Eigen::Index r = 0; r < constraint_coefficients.cols(); ++r) {
    s += constraint_coefficients(k, r) * g[static_cast<std::size_t>(r)];
  }
  return s;
}

StencilBuilder::StencilBuilder(MonomialBasis basis, std::vector<DifferentialOperator> operators,
                               StencilOptions options)
    : basis_(std::move(basis)), operators_(std::move(operators)), options_(options) {
  for (const DifferentialOperator& op : operators_) {
    for (const DifferentialOperator::Term& t : op.terms) {
      for (int c = basis_.dimension(); c < 3; ++c) {
        if (t.order[static_cast<std::size_t>(c)] != 0) {
          throw std::invalid_argument(fmt::format("operator '{}' differentiates along axis {}, but the basis is {}D",
                                                  op.name, c, basis_.dimension()));
        }
      }
      if (total_degree(t.order) > basis_.degree()) {
        throw std::invalid_argument(fmt::format("operator '{}' has order {}, above the basis degree {}", op.name,
                                                total_degree(t.order), basis_.degree()));
      }
    }
  }
  const Eigen::Index d = basis_.size(), k = static_cast<Eigen::Index>(operators_.size());
  b_.resize(d, k);
}

Stencil StencilBuilder::build(std::span<const Eigen::Vector3d> positions, PointIndex centre_index,
                              std::span<const PointIndex> neighbours, double h,
                              std::span<const Constraint> constraints) {
  Stencil s;
  build(positions, positions[static_cast<std::size_t>(centre_index)], centre_index, neighbours, h, s, constraints);
  return s;
}

void StencilBuilder::build(std::span<const Eigen::Vector3d> positions, const Eigen::Vector3d& centre,
                           PointIndex centre_index, std::span<const PointIndex> neighbours, double h, Stencil& out,
                           std::span<const Constraint> constraints) {
  const Eigen::Index d = basis_.size(), k = static_cast<Eigen::Index>(operators_.size());
  const Eigen::Index n = static_cast<Eigen::Index>(neighbours.size());
  const Eigen::Index m = static_cast<Eigen::Index>(constraints.size());
  if (!(h > 0.0) || !std::isfinite(h)) {
    throw StencilError(centre_index, fmt::format("{}: smoothing length h = {:g} must be positive and finite",
                                                 where(centre_index, centre), h));
  }
  if (m > d) {
    throw StencilError(centre_index, fmt::format("{}: {} constraints exceed the {} basis functions",
                                                 where(centre_index, centre), m, d));
  }

  // Weighted basis matrix A = W Phi in the shifted and scaled coordinate (4.1).
  a_.resize(n, d);
  w_.resize(n);
  Eigen::Index positive = 0;
  phi_.resize(d);
  double* row = phi_.data();
  const double inv_h = 1.0 / h;
  for (Eigen::Index j = 0; j < n; ++j) {  // distances first, so that the weights are one vectorised pass
    const Eigen::Vector3d xi =
        (positions[static_cast<std::size_t>(neighbours[static_cast<std::size_t>(j)])] - centre) * inv_h;
    w_[j] = xi.squaredNorm();
    basis_.evaluate(xi, row);
    for (Eigen::Index c = 0; c < d; ++c) a_(j, c) = row[c];
  }
  options_.weight.of_squared_ratios(std::span<double>(w_.data(), static_cast<std::size_t>(n)));
  for (Eigen::Index j = 0; j < n; ++j) positive += w_[j] > 0.0 ? 1 : 0;
  a_.array().colwise() *= w_.array();  // A = W Phi (4.1)
  if (positive < d - m) {
    throw StencilError(centre_index,
                       fmt::format("{}: {} neighbours with positive weight within h = {:g}; a degree-{} basis in "
                                   "{}D{} needs at least {}",
                                   where(centre_index, centre), positive, h, basis_.degree(), basis_.dimension(),
                                   m > 0 ? fmt::format(" with {} constraints", m) : std::string(), d - m));
  }
  for (Eigen::Index c = 0; c < k; ++c) operators_[static_cast<std::size_t>(c)].basis_derivatives(basis_, h, &b_(0, c));

  out.centre = centre_index;
  out.neighbours.assign(neighbours.begin(), neighbours.end());
  out.coefficients.resize(k, n);
  out.constraint_coefficients.setZero(k, m);

  auto degenerate = [&](double condition) {
    return StencilError(centre_index,
                        fmt::format("{}: degenerate neighbourhood of {} points, condition number {:.3g} > {:.3g} "
                                    "(too few distinct points, or all on a line or plane for a {}D basis)",
                                    where(centre_index, centre), positive, condition, options_.max_condition,
                                    basis_.dimension()));
  };

  if (m == 0) {
    // S = R^{-1} Q^T W (4.2), so the stencil row of operator b is (W Q [R^{-T} b; 0])^T.
    householder_qr(a_, tau_);  // a_ is not needed afterwards: factor it in place
    out.condition = invert_triangular(a_.topRows(d), rinv_);
    if (!(out.condition <= options_.max_condition)) throw degenerate(out.condition);
    y_.setZero(n, k);
    y_.topRows(d).noalias() = rinv_.transpose().lazyProduct(b_);  // D x K: too small for Eigen's GEMM
    apply_q(a_, tau_, y_);
    out.coefficients.noalias() = (w_.asDiagonal() * y_).transpose();
    return;
  }

  // Constrained fit: C a = g with C = [b_c1 ... b_cm]^T. With C^T = [Q1 Q2] [T; 0], a = Q1 T^{-T} g + Q2 z
  // and z minimises |A Q2 z - (W f - A Q1 T^{-T} g)|.
  // Each row of C is scaled to unit length first (row r of C a = g divided by |c_r|, undone in the
  // coefficients of g_r below): a value row has length 1 but a normal-derivative row 1/h, and unscaled
  // the condition of T would grow like 1/h and reject sound constraints on a fine cloud.
  Eigen::MatrixXd ct(d, m);
  Eigen::VectorXd row_scale(m);
  for (Eigen::Index r = 0; r < m; ++r) {
    constraints[static_cast<std::size_t>(r)].op.basis_derivatives(basis_, h, &ct(0, r));
    row_scale[r] = ct.col(r).norm();
    if (!(row_scale[r] > 0.0)) {
      throw StencilError(centre_index, fmt::format("{}: constraint {} ('{}') is zero on the degree-{} basis",
                                                   where(centre_index, centre), r,
                                                   constraints[static_cast<std::size_t>(r)].op.name, basis_.degree()));
    }
    ct.col(r) /= row_scale[r];
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qc(ct);
  const Eigen::MatrixXd qfull = qc.householderQ() * Eigen::MatrixXd::Identity(d, d);
  Eigen::MatrixXd tinv;
  const double tcond = invert_triangular(qc.matrixQR().topRows(m), tinv);
  if (!(tcond <= options_.max_condition)) {
    throw StencilError(centre_index, fmt::format("{}: the {} constraint rows are linearly dependent (condition {:.3g})",
                                                 where(centre_index, centre), m, tcond));
  }
  const auto q1 = qfull.leftCols(m);
  const auto q2 = qfull.rightCols(d - m);
  y_.setZero(n, k);  // v = Q' [R'^{-T} Q2^T b; 0]
  out.condition = tcond;
  if (d > m) {
    qr_.noalias() = a_ * q2;
    householder_qr(qr_, tau_);
    out.condition = std::max(tcond, invert_triangular(qr_.topRows(d - m), rinv_));
    if (!(out.condition <= options_.max_condition)) throw degenerate(out.condition);
    y_.topRows(d - m).noalias() = rinv_.transpose() * (q2.transpose() * b_);
    apply_q(qr_, tau_, y_);
  }
  out.coefficients.noalias() = (w_.asDiagonal() * y_).transpose();
  // b^T a = (b - A^T v)^T Q1 T^{-T} g + (W v)^T f
  const Eigen::MatrixXd residual = b_ - a_.transpose() * y_;
  out.constraint_coefficients.noalias() = (tinv * (q1.transpose() * residual)).transpose();
  out.constraint_coefficients *= row_scale.cwiseInverse().asDiagonal();
}

}  // namespace mfsoil::wmls
