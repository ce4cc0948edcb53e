#include "wmls/sparse_operator.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>
#include <vector>

namespace mfsoil::wmls {

SparseOperator assemble(std::span<const Stencil> stencils, int k, PointIndex n_points) {
  SparseOperator m(static_cast<PointIndex>(stencils.size()), n_points);
  Eigen::Index nnz = 0;
  for (const Stencil& s : stencils) nnz += s.size();
  m.reserve(nnz);
  for (std::size_t i = 0; i < stencils.size(); ++i) {
    m.startVec(static_cast<PointIndex>(i));
    const Stencil& s = stencils[i];
    // insertBack needs increasing columns within a row; neighbour lists come in distance order.
    std::vector<std::pair<PointIndex, double>> row;
    row.reserve(s.neighbours.size());
    for (int j = 0; j < s.size(); ++j) row.emplace_back(s.neighbours[static_cast<std::size_t>(j)], s.coefficients(k, j));
    std::sort(row.begin(), row.end());
    for (std::size_t j = 0; j < row.size(); ++j) {
      if (j > 0 && row[j].first == row[j - 1].first) {
        throw std::invalid_argument("assemble: a stencil lists the same neighbour twice");
      }
      m.insertBack(static_cast<PointIndex>(i), row[j].first) = row[j].second;
    }
  }
  m.finalize();
  return m;
}

Eigen::VectorXd constraint_terms(std::span<const Stencil> stencils, int k, std::span<const Eigen::VectorXd> g) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(stencils.size()));
  for (std::size_t i = 0; i < stencils.size(); ++i) {
    const Eigen::MatrixXd& c = stencils[i].constraint_coefficients;
    if (c.cols() == 0) continue;
    out[static_cast<Eigen::Index>(i)] = c.row(k).dot(g[i]);
  }
  return out;
}

Eigen::VectorXd apply(std::span<const Stencil> stencils, int k, const Eigen::VectorXd& f) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(stencils.size()));
  const std::span<const double> values(f.data(), static_cast<std::size_t>(f.size()));
  for (std::size_t i = 0; i < stencils.size(); ++i) out[static_cast<Eigen::Index>(i)] = stencils[i].apply(k, values);
  return out;
}

Eigen::VectorXd divergence(std::span<const Stencil> stencils, const std::array<int, 3>& gradient,
                           const Eigen::MatrixX3d& v) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(stencils.size()));
  for (int c = 0; c < 3; ++c) {
    if (gradient[static_cast<std::size_t>(c)] < 0) continue;
    const Eigen::VectorXd component = v.col(c);
    out += apply(stencils, gradient[static_cast<std::size_t>(c)], component);
  }
  return out;
}

std::vector<Eigen::Vector3d> divergence(std::span<const Stencil> stencils, const std::array<int, 3>& gradient,
                                        std::span<const Eigen::Matrix3d> t) {
  std::vector<Eigen::Vector3d> out(stencils.size(), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < stencils.size(); ++i) {
    const Stencil& s = stencils[i];
    for (int j = 0; j < s.size(); ++j) {
      const Eigen::Matrix3d& tj = t[static_cast<std::size_t>(s.neighbours[static_cast<std::size_t>(j)])];
      for (int c = 0; c < 3; ++c) {
        const int k = gradient[static_cast<std::size_t>(c)];
        if (k >= 0) out[i] += s.coefficients(k, j) * tj.col(c);
      }
    }
  }
  return out;
}

SparseOperator assemble_divergence(std::span<const Stencil> stencils, const std::array<int, 3>& gradient,
                                   PointIndex n_points) {
  std::vector<Eigen::Triplet<double, PointIndex>> entries;
  for (std::size_t i = 0; i < stencils.size(); ++i) {
    const Stencil& s = stencils[i];
    for (int j = 0; j < s.size(); ++j) {
      for (int c = 0; c < 3; ++c) {
        const int k = gradient[static_cast<std::size_t>(c)];
        if (k < 0) continue;
        entries.emplace_back(static_cast<PointIndex>(i), 3 * s.neighbours[static_cast<std::size_t>(j)] + c,
                             s.coefficients(k, j));
      }
    }
  }
  SparseOperator m(static_cast<PointIndex>(stencils.size()), 3 * n_points);
  m.setFromTriplets(entries.begin(), entries.end());
  return m;
}

}  // namespace mfsoil::wmls
