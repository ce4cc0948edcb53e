// Kinematics on the WMLS stencils that both schemes need in the same form: the velocity gradient of a
// point from its gradient stencil, the rate of a material surface's normal (the membrane condition), and
// the derivative of the objective stress rate with respect to the velocity gradient. One definition, so
// that FPM and SPARC cannot differ in them.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

#include "scenario/scheme.hpp"
#include "tensor/tensor.hpp"

namespace mfsoil::scenario {

// Position of T(a, c) among the six independent components (tensor.hpp order 11, 22, 33, 12, 13, 23).
inline constexpr int kComponent[3][3] = {{0, 3, 4}, {3, 1, 5}, {4, 5, 2}};

// The weights (d/dx, d/dy, d/dz) of neighbour kk in the gradient stencil s.
inline Vector3 gradient_weights(const wmls::Stencil& s, int kk) {
  const auto& rows = Discretisation::gradient_rows;
  return {s.coefficients(rows[0], kk), s.coefficients(rows[1], kk), s.coefficients(rows[2], kk)};
}

// L(a, q) = d v_a / d x_q at the stencil's centre; velocity_of(k) gives v of cloud point k.
template <class VelocityOf>
Tensor velocity_gradient(const wmls::Stencil& s, VelocityOf&& velocity_of) {
  Tensor l = Tensor::Zero();
  for (int kk = 0; kk < s.size(); ++kk) {
    const Vector3 vk = velocity_of(static_cast<std::size_t>(s.neighbours[static_cast<std::size_t>(kk)]));
    l += vk * gradient_weights(s, kk).transpose();
  }
  return l;
}

// n' = -L^T n + (n . L n) n: the rate of the unit normal of a material surface under L (Sect. 6.2).
inline Vector3 normal_rate(const Tensor& l, const Vector3& n) { return -l.transpose() * n + n.dot(l * n) * n; }

// The 9 components of a second-order tensor in the order (3a + c) of stress_rate_by_velocity_gradient's
// rows and columns, and the tensor of such components.
inline Eigen::Matrix<double, 9, 1> nine_components(const Tensor& t) {
  Eigen::Matrix<double, 9, 1> out;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) out[3 * a + c] = t(a, c);
  return out;
}
inline Tensor from_nine_components(const Eigen::Matrix<double, 9, 1>& v) {
  Tensor t;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) t(a, c) = v[3 * a + c];
  return t;
}

// d(W T - T W + H)(a, c) / dL(p, q), entry (3a + c, 3p + q), from the material's dH/dD (six independent
// components of D) at stress T; jaumann = false leaves out the spin terms.
inline Eigen::Matrix<double, 9, 9> stress_rate_by_velocity_gradient(const Jacobian6& dh_dd, const Tensor& t,
                                                                     bool jaumann) {
  Eigen::Matrix<double, 9, 9> m;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c)
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) {
          // D_m = (L_pq + L_qp) / 2 for the off-diagonal components.
          double v = dh_dd(kComponent[a][c], kComponent[p][q]) * (p == q ? 1.0 : 0.5);
          if (jaumann) {
            // W = (L - L^T) / 2: d(W T)_ac/dL_pq = (d_ap T_qc - d_aq T_pc) / 2,
            // d(T W)_ac/dL_pq = (T_ap d_cq - T_aq d_cp) / 2.
            v += 0.5 * ((a == p ? t(q, c) : 0.0) - (a == q ? t(p, c) : 0.0));
            v -= 0.5 * ((c == q ? t(a, p) : 0.0) - (c == p ? t(a, q) : 0.0));
          }
          m(3 * a + c, 3 * p + q) = v;
        }
  return m;
}

// The blocks of one row of a matrix with a block per pair of points (the schemes' Jacobians), gathered
// by column point: at(k) is the block of point k, zero when first touched; columns() lists the points
// touched, in order, and block(t) the block of columns()[t]. A slot per cloud point makes at() O(1);
// clear() resets only the touched slots, so a row costs what it touches.
template <class Block>
class BlockRow {
 public:
  explicit BlockRow(std::size_t points) : slot_(points, -1) {}
  Block& at(std::size_t k) {
    if (slot_[k] < 0) {
      slot_[k] = static_cast<int>(blocks_.size());
      blocks_.push_back(Block::Zero());
      columns_.push_back(k);
    }
    return blocks_[static_cast<std::size_t>(slot_[k])];
  }
  const std::vector<std::size_t>& columns() const { return columns_; }
  const Block& block(std::size_t t) const { return blocks_[t]; }
  void clear() {
    for (std::size_t k : columns_) slot_[k] = -1;
    columns_.clear();
    blocks_.clear();
  }

 private:
  std::vector<int> slot_;
  std::vector<std::size_t> columns_;
  std::vector<Block> blocks_;
};

}  // namespace mfsoil::scenario
