// Sparse assembly: the assembled matrix is the stencils, row by row; the divergence of linear vector
// and tensor fields is exact.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <random>
#include <vector>

#include "wmls/sparse_operator.hpp"

using namespace mfsoil::wmls;

namespace {

struct Cloud {
  std::vector<Eigen::Vector3d> p;
  std::vector<Stencil> stencils;
};

// A jittered 5^3 lattice, all stencils with value, gradient and Laplacian (degree 2, h = 2.6 spacings).
Cloud cloud() {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  Cloud c;
  const int n = 5;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) c.p.emplace_back(i + u(rng), j + u(rng), k + u(rng));
  StencilBuilder builder(MonomialBasis(3, 2), {DifferentialOperator::value(), DifferentialOperator::first(0),
                                               DifferentialOperator::first(1), DifferentialOperator::first(2),
                                               DifferentialOperator::laplacian(3)});
  const double h = 2.6;
  for (std::size_t i = 0; i < c.p.size(); ++i) {
    std::vector<PointIndex> nb;
    for (std::size_t j = 0; j < c.p.size(); ++j)
      if ((c.p[j] - c.p[i]).norm() < h) nb.push_back(static_cast<PointIndex>(j));
    c.stencils.push_back(builder.build(c.p, static_cast<PointIndex>(i), nb, h));
  }
  return c;
}

TEST(SparseOperator, AssembledMatrixTimesFieldEqualsStencilApplication) {
  const Cloud c = cloud();
  const auto n = static_cast<PointIndex>(c.p.size());
  Eigen::VectorXd f(n);
  for (PointIndex i = 0; i < n; ++i) f[i] = std::sin(c.p[static_cast<std::size_t>(i)].sum());
  for (int k = 0; k < 5; ++k) {
    const SparseOperator a = assemble(c.stencils, k, n);
    EXPECT_EQ(a.rows(), n);
    EXPECT_EQ(a.cols(), n);
    std::size_t nnz = 0;
    for (const Stencil& s : c.stencils) nnz += static_cast<std::size_t>(s.size());
    EXPECT_EQ(static_cast<std::size_t>(a.nonZeros()), nnz);
    const Eigen::VectorXd direct = apply(c.stencils, k, f);
    const Eigen::VectorXd product = a * f;
    // Same products summed in another order: a few eps of the magnitude (sum |c f| <= ~100 here).
    EXPECT_LT((product - direct).cwiseAbs().maxCoeff(), 1e-12) << "operator " << k;
  }
}

TEST(SparseOperator, DivergenceOfLinearVectorFieldIsExact) {
  const Cloud c = cloud();
  const auto n = static_cast<Eigen::Index>(c.p.size());
  Eigen::Matrix3d g;
  g << 1.0, -2.0, 0.5, 0.3, 4.0, -1.0, 2.0, 0.0, -3.5;  // v = g x + b, div v = tr g = 1.5
  Eigen::MatrixX3d v(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) v.row(i) = (g * c.p[static_cast<std::size_t>(i)] + Eigen::Vector3d(1, 2, 3)).transpose();
  const Eigen::VectorXd div = divergence(c.stencils, {1, 2, 3}, v);
  // Rounding on values of size ~20 with condition < 1e3: 1e-10.
  EXPECT_LT((div.array() - 1.5).abs().maxCoeff(), 1e-10);
  const SparseOperator d = assemble_divergence(c.stencils, {1, 2, 3}, static_cast<PointIndex>(n));
  Eigen::VectorXd interleaved(3 * n);
  for (Eigen::Index i = 0; i < n; ++i) interleaved.segment<3>(3 * i) = v.row(i).transpose();
  EXPECT_LT(((d * interleaved).array() - 1.5).abs().maxCoeff(), 1e-10);
}

// A degree-2 basis reproduces quadratics, so their first derivatives, hence divergences, are exact too,
// at the one-sided boundary stencils as well: v_a = sum_bc Q_abc x_b x_c gives
// div v = sum_ab (Q_aab + Q_aba) x_b. Rounding: values up to ~100 on this 5^3 cloud, condition < 1e3:
// 1e-9 absolute.
TEST(SparseOperator, DivergenceOfQuadraticVectorFieldIsExact) {
  const Cloud c = cloud();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  double q[3][3][3];
  for (auto& a : q)
    for (auto& b : a)
      for (double& x : b) x = u(rng);
  const auto n = static_cast<Eigen::Index>(c.p.size());
  Eigen::MatrixX3d v(n, 3);
  Eigen::VectorXd expected = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d& x = c.p[static_cast<std::size_t>(i)];
    for (int a = 0; a < 3; ++a) {
      v(i, a) = 0.0;
      for (int b = 0; b < 3; ++b) {
        expected[i] += (q[a][a][b] + q[a][b][a]) * x[b];
        for (int cc = 0; cc < 3; ++cc) v(i, a) += q[a][b][cc] * x[b] * x[cc];
      }
    }
  }
  EXPECT_LT((divergence(c.stencils, {1, 2, 3}, v) - expected).cwiseAbs().maxCoeff(), 1e-9);
}

// (div T)_a = sum_c d_c T_ac for a quadratic symmetric T, as the momentum balance uses it.
TEST(SparseOperator, DivergenceOfQuadraticTensorFieldIsExact) {
  const Cloud c = cloud();
  std::vector<Eigen::Matrix3d> t;
  std::vector<Eigen::Vector3d> expected;
  for (const Eigen::Vector3d& x : c.p) {
    Eigen::Matrix3d m;  // symmetric: T_xy = x y, T_xz = z^2, T_yz = x z, diagonal x^2, y^2 + x, z^2 - y
    m << x[0] * x[0], x[0] * x[1], x[2] * x[2], x[0] * x[1], x[1] * x[1] + x[0], x[0] * x[2], x[2] * x[2], x[0] * x[2],
        x[2] * x[2] - x[1];
    t.push_back(m);
    // row a: d_x T_ax + d_y T_ay + d_z T_az
    expected.emplace_back(2 * x[0] + x[0] + 2 * x[2], x[1] + 2 * x[1] + x[0], 0.0 + 0.0 + 2 * x[2]);
  }
  const std::vector<Eigen::Vector3d> div = divergence(c.stencils, {1, 2, 3}, t);
  for (std::size_t i = 0; i < div.size(); ++i) {
    EXPECT_LT((div[i] - expected[i]).cwiseAbs().maxCoeff(), 1e-9) << "point " << i;
  }
}

TEST(SparseOperator, DivergenceOfLinearTensorFieldIsExact) {
  const Cloud c = cloud();
  // T_ab(x) = A_ab + sum_c G_abc x_c; (div T)_a = sum_c G_acc
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  double gr[3][3][3];
  for (auto& a : gr)
    for (auto& b : a)
      for (double& x : b) x = u(rng);
  std::vector<Eigen::Matrix3d> t;
  for (const Eigen::Vector3d& x : c.p) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Constant(0.7);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int cc = 0; cc < 3; ++cc) m(a, b) += gr[a][b][cc] * x[cc];
    t.push_back(m);
  }
  const std::vector<Eigen::Vector3d> div = divergence(c.stencils, {1, 2, 3}, t);
  const Eigen::Vector3d expected(gr[0][0][0] + gr[0][1][1] + gr[0][2][2], gr[1][0][0] + gr[1][1][1] + gr[1][2][2],
                                 gr[2][0][0] + gr[2][1][1] + gr[2][2][2]);
  for (const Eigen::Vector3d& d : div) EXPECT_LT((d - expected).cwiseAbs().maxCoeff(), 1e-10);
}

}  // namespace
