// fe_reference [--nr N] [--nz N] [--plates rough|smooth] [--bbar] [--e0 E] [--strain-increment DE]
//              [--eps1-max E] [--out FILE.csv] [--fields FILE.csv]
//
// A program for developers, not a benchmark: an independent reference for the drained triaxial test of
// the shipped example (a cylinder 0.1 m high, 0.1 m across, barodesy "hostun" or --law, cell pressure 100 kPa)
// between rough (bonded) end plates, where the meshfree schemes' two balances disagree. It is a small
// axisymmetric finite-element program with the project's own law and SPARC's time integration, so that
// only the spatial discretisation differs from `mfsoil run`:
//
//   mesh   the half-section r in [0, R], z in [0, H] in nr x nz biquadratic (Q9) elements, 3 x 3 Gauss
//          points; updated Lagrangian: the nodes move with dt v after each step, the Gauss points keep
//          their natural coordinates (so they are material points carrying T and e).
//   step   as SPARC's, explicit in the state and implicit in the velocity: with L = grad v in (r, theta, z)
//              L = [[dvr/dr, 0, dvr/dz], [0, vr/r, 0], [dvz/dr, 0, dvz/dz]],  D = sym L, W = skew L,
//              T^{n+1} = T^n + dt (H(T^n, D, e^n) + W T^n - T^n W),  e^{n+1} = e^n + dt (1 + e^n) tr D,
//          and the quasi-static balance of T^{n+1} (no inertia, no gravity) solved for v by Newton with
//          the exact derivative dt dT'/dL (the law's dH/dD and the Jaumann terms, which are linear in L
//          at fixed T^n), a sparse LU and a backtracking line search.
//   geometry  like SPARC's stencils, everything of one step (the gradients, the balance's integrals, the
//          lateral surface on which the cell pressure acts) is taken on the configuration at the step's
//          start; the nodes then move. The cell pressure is a follower load (normal to the current
//          lateral surface), lagged by that one step: an error of the order of the strain increment.
//   plates bottom z = 0 fixed, top z = H driven at v_z = -plate_velocity; rough: v_r = 0 on both,
//          smooth: v_r free (the sample stays homogeneous and must follow the element test). Axis: v_r = 0.
//   --bbar the volumetric part of D at each Gauss point replaced by its L2 projection over the element onto
//          {1, xi, eta} (the Q9/P1 element's discontinuous linear pressure space, in natural coordinates),
//          against the locking of full integration when dilatancy acts as a volume constraint; the same
//          projected L is the virtual one of the balance (B-bar), so the Jacobian stays exact.
//
// CSV (--out): per step eps1 (= plate displacement / H0), q = F / A - sigma_c with F the top plate's
// reaction (internal minus external force of its nodes in z, compression positive) and A = V / h, the
// volume mean of -T_zz minus sigma_c, eps_v = (V0 - V) / V0 (compression positive) from the mesh's
// volume, the volume-weighted mean void ratio, Newton's iterations and scaled residual. F is the
// converged balance's, on the step's start configuration, and A that configuration's; the rest is on
// the end configuration (the moved nodes). V is exact for the mesh: 3 x 3 Gauss integrates r det J of
// a Q9 map exactly. --fields: r, z, e and the stresses of every Gauss point at the last step reached.
//
// What to expect between rough plates (dense sand, e0 = 0.67): q converges under refinement to about
// eps1 = 0.03; later the plates' rims, where the membrane meets a bonded plate, concentrate the
// dilatancy in a zone of the mesh's size, so the peak and what follows depend on the mesh, and a rim's
// Gauss point reaches tension (the law's domain ends: exit 1) the earlier the finer the mesh (at eps1
// 0.034 on 64 x 128 elements, 0.047 on 32 x 64). Exit 2: a malformed command line.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <fmt/format.h>

#include "material/material.hpp"
#include "scenario/kinematics.hpp"
#include "study_options.hpp"
#include "tensor/tensor.hpp"

namespace {

using namespace mfsoil;
using Vec = Eigen::VectorXd;
using Sparse = Eigen::SparseMatrix<double>;
// dL (its 9 components 3a + c, scenario::nine_components) / d(the element's 18 nodal velocities, node k's
// v_r at 2k and v_z at 2k + 1).
using Gradient = Eigen::Matrix<double, 9, 18>;

constexpr const char* kUsage =
    "fe_reference [--nr N] [--nz N] [--plates rough|smooth] [--bbar] [--e0 E] [--strain-increment DE] "
    "[--eps1-max E] [--law NAME [--E KPA] [--nu NU]] [--out FILE.csv] [--fields FILE.csv]";

[[noreturn]] void usage(const std::string& why) { bench::usage_error("fe_reference", kUsage, why); }

// The developer programs' number (bench::study_number, >= 0), here also finite and not 0.
double positive_number(const std::string& text, const std::string& what) {
  const double x = bench::study_number("fe_reference", kUsage, text, what);
  if (!(x > 0) || !std::isfinite(x)) usage(what + " '" + text + "' is not a number > 0");
  return x;
}

// The shipped example's sample and loading (examples/triaxial.toml).
constexpr double kRadius = 0.05, kHeight = 0.1;  // m
constexpr double kCellPressure = 100.0;          // kPa
constexpr double kPlateVelocity = 1e-4;          // m/s
// Newton: every free equation's residual below this share of the force a stress of the stress scale
// would put on that degree of freedom (SPARC's 1e-9 of the stress scale, in the FE's units).
constexpr double kTolerance = 1e-9;
constexpr int kMaxIterations = 30, kMaxHalvings = 10;

struct Options {
  int nr = 4, nz = 8;
  bool rough = true;
  bool bbar = false;
  double e0 = 0.67;
  double strain_increment = 2e-4;
  double eps1_max = 0.1;
  std::string out = "fe_reference.csv";
  std::string fields;  // the Gauss points' state at the last step reached, if given
  std::string law = "hostun";  // a law or preset of the registry (mfsoil materials)
  Parameters parameters;       // --E, --nu: a linear-elastic law's Young's modulus and Poisson's ratio
};

Options read_options(int argc, char** argv) {
  Options o;
  const std::vector<std::string> args(argv + 1, argv + argc);
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    if (a == "--bbar") {
      o.bbar = true;
      continue;
    }
    if (k + 1 >= args.size()) usage(a + " without its value");
    const std::string& v = args[++k];
    if (a == "--nr" || a == "--nz") {
      const double n = positive_number(v, a);
      if (n != std::floor(n) || n > 1024) usage(a + " '" + v + "' is not a whole number in 1..1024");
      (a == "--nr" ? o.nr : o.nz) = static_cast<int>(n);
    } else if (a == "--plates") {
      if (v != "rough" && v != "smooth") usage("--plates '" + v + "' is not rough or smooth");
      o.rough = v == "rough";
    } else if (a == "--e0") {
      o.e0 = positive_number(v, a);
    } else if (a == "--strain-increment") {
      o.strain_increment = positive_number(v, a);
    } else if (a == "--eps1-max") {
      o.eps1_max = positive_number(v, a);
    } else if (a == "--law") {
      o.law = v;
    } else if (a == "--E" || a == "--nu") {
      o.parameters[a.substr(2)] = bench::study_number("fe_reference", kUsage, v, a);
    } else if (a == "--out") {
      o.out = v;
    } else if (a == "--fields") {
      o.fields = v;
    } else {
      usage("unknown option " + a);
    }
  }
  return o;
}

// Quadratic Lagrange polynomials on the nodes -1, 0, 1 and their derivatives.
std::array<double, 3> lagrange(double s) { return {0.5 * s * (s - 1), 1 - s * s, 0.5 * s * (s + 1)}; }
std::array<double, 3> lagrange_derivative(double s) { return {s - 0.5, -2 * s, s + 0.5}; }

constexpr std::array<double, 3> kGaussPoint{-0.7745966692414834, 0.0, 0.7745966692414834};  // sqrt(3/5)
constexpr std::array<double, 3> kGaussWeight{5.0 / 9, 8.0 / 9, 5.0 / 9};

// A structured mesh of Q9 elements: (2 nr + 1) x (2 nz + 1) nodes, node (i, j) at i + (2 nr + 1) j;
// element (er, ez)'s local node a + 3 b (a along r, b along z) is node (2 er + a, 2 ez + b).
struct Mesh {
  int nr, nz;
  std::vector<Eigen::Vector2d> x;  // (r, z), m

  Mesh(int nr_, int nz_) : nr(nr_), nz(nz_) {
    for (int j = 0; j <= 2 * nz; ++j)
      for (int i = 0; i <= 2 * nr; ++i) x.emplace_back(kRadius * i / (2.0 * nr), kHeight * j / (2.0 * nz));
  }
  int columns() const { return 2 * nr + 1; }
  int node(int i, int j) const { return i + columns() * j; }
  int elements() const { return nr * nz; }
  std::array<int, 9> element_nodes(int element) const {
    const int er = element % nr, ez = element / nr;
    std::array<int, 9> n{};
    for (int b = 0; b < 3; ++b)
      for (int a = 0; a < 3; ++a) n[static_cast<std::size_t>(a + 3 * b)] = node(2 * er + a, 2 * ez + b);
    return n;
  }
};

// One element's Gauss points on the current configuration: dL/dv (with the B-bar projection when asked),
// the volume 2 pi r detJ w each stands for, and where they are.
struct ElementKinematics {
  std::array<Gradient, 9> gradient;
  std::array<double, 9> volume;
  std::array<Eigen::Vector2d, 9> position;
};

ElementKinematics element_kinematics(const Mesh& mesh, int element, bool bbar) {
  const std::array<int, 9> nodes = mesh.element_nodes(element);
  ElementKinematics k;
  std::array<Eigen::Matrix<double, 1, 18>, 9> dilatation;  // tr L per nodal velocity
  std::array<Eigen::Vector3d, 9> basis;                    // {1, xi, eta} at the Gauss point
  for (int gb = 0; gb < 3; ++gb)
    for (int ga = 0; ga < 3; ++ga) {
      const int g = ga + 3 * gb;
      const double xi = kGaussPoint[static_cast<std::size_t>(ga)], eta = kGaussPoint[static_cast<std::size_t>(gb)];
      const auto la = lagrange(xi), lb = lagrange(eta), da = lagrange_derivative(xi), db = lagrange_derivative(eta);
      std::array<double, 9> n{}, n_xi{}, n_eta{};
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a) {
          const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b), l = ua + 3 * ub;
          n[l] = la[ua] * lb[ub];
          n_xi[l] = da[ua] * lb[ub];
          n_eta[l] = la[ua] * db[ub];
        }
      Eigen::Matrix2d jac = Eigen::Matrix2d::Zero();  // d(r, z)/d(xi, eta)
      Eigen::Vector2d at = Eigen::Vector2d::Zero();
      for (std::size_t l = 0; l < 9; ++l) {
        const Eigen::Vector2d& p = mesh.x[static_cast<std::size_t>(nodes[l])];
        jac.col(0) += n_xi[l] * p;
        jac.col(1) += n_eta[l] * p;
        at += n[l] * p;
      }
      const double r = at.x();
      k.position[static_cast<std::size_t>(g)] = at;
      const double det = jac.determinant();
      if (!(det > 0) || !(r > 0)) throw std::runtime_error(fmt::format("element {} inverted", element));
      const Eigen::Matrix2d inv = jac.inverse();  // d(xi, eta)/d(r, z)
      Gradient& gr = k.gradient[static_cast<std::size_t>(g)];
      gr.setZero();
      for (std::size_t l = 0; l < 9; ++l) {
        const double dr = n_xi[l] * inv(0, 0) + n_eta[l] * inv(1, 0);
        const double dz = n_xi[l] * inv(0, 1) + n_eta[l] * inv(1, 1);
        const auto cr = static_cast<Eigen::Index>(2 * l), cz = cr + 1;
        // (r, theta, z) are the law's axes (0, 1, 2); L(a, c) = dv_a/dx_c at row 3a + c.
        gr(0, cr) = dr;        // dvr/dr
        gr(2, cr) = dz;        // dvr/dz
        gr(4, cr) = n[l] / r;  // vr/r, the hoop stretching
        gr(6, cz) = dr;        // dvz/dr
        gr(8, cz) = dz;        // dvz/dz
      }
      k.volume[static_cast<std::size_t>(g)] = 2 * std::numbers::pi * r * det *
                                              kGaussWeight[static_cast<std::size_t>(ga)] *
                                              kGaussWeight[static_cast<std::size_t>(gb)];
      dilatation[static_cast<std::size_t>(g)] = gr.row(0) + gr.row(4) + gr.row(8);
      basis[static_cast<std::size_t>(g)] = Eigen::Vector3d(1, xi, eta);
    }
  if (bbar) {
    // The projection of tr L onto {1, xi, eta} in the volume's inner product: M c = sum w P tr L.
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    Eigen::Matrix<double, 3, 18> rhs = Eigen::Matrix<double, 3, 18>::Zero();
    for (std::size_t g = 0; g < 9; ++g) {
      m += k.volume[g] * basis[g] * basis[g].transpose();
      rhs += k.volume[g] * basis[g] * dilatation[g];
    }
    const Eigen::Matrix<double, 3, 18> coefficients = m.ldlt().solve(rhs);
    for (std::size_t g = 0; g < 9; ++g) {
      const Eigen::Matrix<double, 1, 18> change = (basis[g].transpose() * coefficients - dilatation[g]) / 3.0;
      for (int d : {0, 4, 8}) k.gradient[g].row(d) += change;
    }
  }
  return k;
}

// The state at the Gauss points (element-major, 9 each).
struct State {
  std::vector<Tensor> stress;
  std::vector<double> void_ratio;
};

struct Problem {
  const Material& material;
  Options options;
  Mesh mesh;
  double dt;
  // Per degree of freedom (node n: v_r at 2n, v_z at 2n + 1): whether it is prescribed, and its value.
  std::vector<char> prescribed;
  Vec prescribed_value;
  std::vector<int> top;  // the top plate's nodes

  Problem(const Material& m, const Options& o)
      : material(m), options(o), mesh(o.nr, o.nz), dt(o.strain_increment * kHeight / kPlateVelocity) {
    const auto dofs = 2 * mesh.x.size();
    prescribed.assign(dofs, 0);
    prescribed_value = Vec::Zero(static_cast<Eigen::Index>(dofs));
    auto prescribe = [&](int dof, double value) {
      prescribed[static_cast<std::size_t>(dof)] = 1;
      prescribed_value[dof] = value;
    };
    for (int i = 0; i < mesh.columns(); ++i) {
      const int bottom = mesh.node(i, 0);
      top.push_back(mesh.node(i, 2 * mesh.nz));
      prescribe(2 * bottom + 1, 0);
      prescribe(2 * top.back() + 1, -kPlateVelocity);
      if (o.rough) {
        prescribe(2 * bottom, 0);
        prescribe(2 * top.back(), 0);
      }
    }
    for (int j = 0; j <= 2 * mesh.nz; ++j) prescribe(2 * mesh.node(0, j), 0);  // the axis
  }

  // The prescribed values in a velocity vector; the free entries are left alone.
  void impose(Vec& v) const {
    for (std::size_t i = 0; i < prescribed.size(); ++i)
      if (prescribed[i]) v[static_cast<Eigen::Index>(i)] = prescribed_value[static_cast<Eigen::Index>(i)];
  }

  // The cell pressure on the lateral surface r = R of the current mesh: -sigma_c n da with
  // n da = 2 pi r (dz/deta, -dr/deta) deta along the elements' edge xi = +1, traversed upwards.
  Vec external_force() const {
    Vec f = Vec::Zero(static_cast<Eigen::Index>(2 * mesh.x.size()));
    for (int ez = 0; ez < mesh.nz; ++ez) {
      std::array<int, 3> nodes{};
      for (int b = 0; b < 3; ++b) nodes[static_cast<std::size_t>(b)] = mesh.node(2 * mesh.nr, 2 * ez + b);
      for (std::size_t g = 0; g < 3; ++g) {
        const auto n = lagrange(kGaussPoint[g]), dn = lagrange_derivative(kGaussPoint[g]);
        Eigen::Vector2d p = Eigen::Vector2d::Zero(), t = Eigen::Vector2d::Zero();
        for (std::size_t b = 0; b < 3; ++b) {
          p += n[b] * mesh.x[static_cast<std::size_t>(nodes[b])];
          t += dn[b] * mesh.x[static_cast<std::size_t>(nodes[b])];
        }
        const Eigen::Vector2d area = 2 * std::numbers::pi * p.x() * kGaussWeight[g] * Eigen::Vector2d(t.y(), -t.x());
        for (std::size_t b = 0; b < 3; ++b) f.segment<2>(2 * nodes[b]) -= kCellPressure * n[b] * area;
      }
    }
    return f;
  }

  // The internal force of T^{n+1}(v) and its derivative by v, the stresses and void ratios
  // at the step's end, and per degree of freedom the force a stress of `size` in every
  // component would put on it (the residual's scale).
  struct Evaluation {
    Vec internal, scale;
    std::vector<Eigen::Triplet<double>> jacobian;
    State end;
  };
  Evaluation evaluate(const State& start, const Vec& v, double size) const {
    Evaluation out;
    const auto dofs = static_cast<Eigen::Index>(2 * mesh.x.size());
    out.internal = Vec::Zero(dofs);
    out.scale = Vec::Zero(dofs);
    out.end = start;
    out.jacobian.reserve(static_cast<std::size_t>(mesh.elements()) * 18 * 18);
    for (int e = 0; e < mesh.elements(); ++e) {
      const std::array<int, 9> nodes = mesh.element_nodes(e);
      const ElementKinematics k = element_kinematics(mesh, e, options.bbar);
      Eigen::Matrix<double, 18, 1> ve;
      for (std::size_t l = 0; l < 9; ++l) ve.segment<2>(static_cast<Eigen::Index>(2 * l)) = v.segment<2>(2 * nodes[l]);
      Eigen::Matrix<double, 18, 1> fe = Eigen::Matrix<double, 18, 1>::Zero(), se = fe;
      Eigen::Matrix<double, 18, 18> ke = Eigen::Matrix<double, 18, 18>::Zero();
      for (std::size_t g = 0; g < 9; ++g) {
        const std::size_t p = 9 * static_cast<std::size_t>(e) + g;
        const Gradient& gr = k.gradient[g];
        const Tensor l = scenario::from_nine_components(gr * ve);
        const Tensor& t = start.stress[p];
        const double void_ratio = start.void_ratio[p];
        Jacobian6 dh_dd;
        const Tensor rate = material_stress_rate(material, t, l, void_ratio, {}, true, &dh_dd);
        out.end.stress[p] = t + dt * rate;
        out.end.void_ratio[p] = void_ratio + dt * void_ratio_rate(stretching(l), void_ratio);
        fe += k.volume[g] * gr.transpose() * scenario::nine_components(out.end.stress[p]);
        se += k.volume[g] * size * gr.cwiseAbs().colwise().sum().transpose();
        ke += k.volume[g] * dt * gr.transpose() * scenario::stress_rate_by_velocity_gradient(dh_dd, t, true) * gr;
      }
      for (std::size_t l = 0; l < 9; ++l) {
        out.internal.segment<2>(2 * nodes[l]) += fe.segment<2>(static_cast<Eigen::Index>(2 * l));
        out.scale.segment<2>(2 * nodes[l]) += se.segment<2>(static_cast<Eigen::Index>(2 * l));
      }
      for (std::size_t a = 0; a < 18; ++a)
        for (std::size_t b = 0; b < 18; ++b)
          out.jacobian.emplace_back(2 * nodes[a / 2] + static_cast<int>(a % 2),
                                    2 * nodes[b / 2] + static_cast<int>(b % 2),
                                    ke(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)));
    }
    return out;
  }
};

// max over the free degrees of freedom of |residual| / scale.
double scaled_residual(const Problem& pb, const Vec& residual, const Vec& scale) {
  double worst = 0;
  for (Eigen::Index i = 0; i < residual.size(); ++i)
    if (!pb.prescribed[static_cast<std::size_t>(i)]) worst = std::max(worst, std::abs(residual[i]) / scale[i]);
  return worst;
}

double stress_scale(const State& s) {
  double largest = 0;
  for (const Tensor& t : s.stress) largest = std::max(largest, norm(t));
  return std::max({largest / std::sqrt(3.0), kCellPressure, 1.0});
}

// The test to o.eps1_max: 0, or 1 when a step fails (Newton, a state the law does not admit).
int run(const Options& o, const Material& material) {
  Problem pb(material, o);
  const auto points = static_cast<std::size_t>(9 * pb.mesh.elements());
  State state{std::vector<Tensor>(points, -kCellPressure * Tensor::Identity()), std::vector<double>(points, o.e0)};

  // Free degrees of freedom numbered for the reduced system.
  const auto dofs = static_cast<Eigen::Index>(pb.prescribed.size());
  std::vector<int> free_index(pb.prescribed.size(), -1);
  int free_count = 0;
  for (std::size_t i = 0; i < pb.prescribed.size(); ++i)
    if (!pb.prescribed[i]) free_index[i] = free_count++;

  // First guess: the homogeneous axial compression; later steps start from the last step's velocity.
  Vec v = Vec::Zero(dofs);
  for (std::size_t n = 0; n < pb.mesh.x.size(); ++n)
    v[static_cast<Eigen::Index>(2 * n + 1)] = -kPlateVelocity * pb.mesh.x[n].y() / kHeight;
  pb.impose(v);

  auto volume_of = [&](const Mesh& mesh) {
    double total = 0;
    for (int e = 0; e < mesh.elements(); ++e)
      for (double w : element_kinematics(mesh, e, false).volume) total += w;
    return total;
  };
  const double volume0 = volume_of(pb.mesh);

  std::ofstream csv(o.out);
  if (!csv) usage("cannot write " + o.out);
  csv << "step,eps1,q,q_mean,eps_v,e_mean,iterations,residual\n";
  csv << fmt::format("0,0,0,0,0,{},0,0\n", o.e0);
  std::fprintf(stderr, "fe_reference: %dx%d Q9, %s plates%s, e0 %g, dt %g s, %d free unknowns\n", o.nr, o.nz,
               o.rough ? "rough" : "smooth", o.bbar ? ", B-bar" : "", o.e0, pb.dt, free_count);

  // r, z, the void ratio, -T (compression positive) and q = sigma_zz - sigma_rr at every Gauss point.
  auto write_fields = [&] {
    if (o.fields.empty()) return;
    std::ofstream out(o.fields);
    out << "r,z,e,sigma_rr,sigma_tt,sigma_zz,sigma_rz,q\n";
    for (int e = 0; e < pb.mesh.elements(); ++e) {
      const ElementKinematics k = element_kinematics(pb.mesh, e, false);
      for (std::size_t g = 0; g < 9; ++g) {
        const std::size_t p = 9 * static_cast<std::size_t>(e) + g;
        const Tensor& t = state.stress[p];
        out << fmt::format("{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", k.position[g].x(),
                           k.position[g].y(), state.void_ratio[p], -t(0, 0), -t(1, 1), -t(2, 2), -t(0, 2),
                           t(0, 0) - t(2, 2));
      }
    }
  };

  Eigen::SparseLU<Sparse> lu;
  bool analysed = false;
  const int steps = static_cast<int>(std::lround(o.eps1_max / o.strain_increment));
  for (int step = 1; step <= steps; ++step) {
    const Vec external = pb.external_force();
    const double s = stress_scale(state);
    auto residual_of = [&](const Problem::Evaluation& ev) { return Vec(ev.internal - external); };
    // The 2-norm over the free equations (the prescribed ones' residuals are the reactions).
    auto free_norm = [&](const Vec& r) {
      double sum = 0;
      for (std::size_t i = 0; i < free_index.size(); ++i)
        if (free_index[i] >= 0) sum += r[static_cast<Eigen::Index>(i)] * r[static_cast<Eigen::Index>(i)];
      return std::sqrt(sum);
    };

    Problem::Evaluation ev = pb.evaluate(state, v, s);
    Vec residual = residual_of(ev);
    double res = scaled_residual(pb, residual, ev.scale);
    int iteration = 0;
    bool failed = false;
    while (res > kTolerance) {
      if (++iteration > kMaxIterations) {
        failed = true;
        break;
      }
      std::vector<Eigen::Triplet<double>> reduced;
      reduced.reserve(ev.jacobian.size());
      for (const auto& t : ev.jacobian) {
        const int r = free_index[static_cast<std::size_t>(t.row())], c = free_index[static_cast<std::size_t>(t.col())];
        if (r >= 0 && c >= 0) reduced.emplace_back(r, c, t.value());
      }
      Sparse k(free_count, free_count);
      k.setFromTriplets(reduced.begin(), reduced.end());
      if (!analysed) {
        lu.analyzePattern(k);  // the pattern is the mesh's, the same every iteration
        analysed = true;
      }
      lu.factorize(k);
      if (lu.info() != Eigen::Success) {
        std::fprintf(stderr, "fe_reference: step %d: the Jacobian is singular\n", step);
        failed = true;
        break;
      }
      Vec rhs(free_count);
      for (std::size_t i = 0; i < free_index.size(); ++i)
        if (free_index[i] >= 0) rhs[free_index[i]] = -residual[static_cast<Eigen::Index>(i)];
      const Vec dv = lu.solve(rhs);
      // Backtracking on the residual's 2-norm (each backtrack halves the step).
      const double norm0 = free_norm(residual);
      double alpha = 1;
      Vec trial;
      Problem::Evaluation next;
      for (int h = 0;; ++h) {
        trial = v;
        for (std::size_t i = 0; i < free_index.size(); ++i)
          if (free_index[i] >= 0) trial[static_cast<Eigen::Index>(i)] += alpha * dv[free_index[i]];
        next = pb.evaluate(state, trial, s);
        if (free_norm(residual_of(next)) <= (1 - 1e-4 * alpha) * norm0 || h == kMaxHalvings) break;
        alpha /= 2;
      }
      v = trial;
      ev = std::move(next);
      residual = residual_of(ev);
      res = scaled_residual(pb, residual, ev.scale);
    }
    if (failed) {
      std::fprintf(stderr,
                   "fe_reference: step %d (eps1 %.4f): Newton failed, scaled residual %.3g after %d iterations\n", step,
                   step * o.strain_increment, res, iteration - 1);
      write_fields();
      return 1;
    }

    // The plate's reaction, compression positive: what the plate adds to the external forces. It is
    // the balance's on the step's start configuration, so it is spread over that configuration's V / h.
    double force = 0;
    for (int n : pb.top) force -= residual[2 * n + 1];
    const double area = volume_of(pb.mesh) / pb.mesh.x[static_cast<std::size_t>(pb.top.front())].y();
    state = std::move(ev.end);
    for (std::size_t n = 0; n < pb.mesh.x.size(); ++n)
      pb.mesh.x[n] += pb.dt * v.segment<2>(static_cast<Eigen::Index>(2 * n));
    for (std::size_t p = 0; p < state.stress.size(); ++p)
      if (auto why = material.inadmissible(state.stress[p], state.void_ratio[p], {})) {
        const Eigen::Vector2d at = element_kinematics(pb.mesh, static_cast<int>(p / 9), false).position[p % 9];
        std::fprintf(stderr, "fe_reference: step %d (eps1 %.4f): the Gauss point at r %.4f z %.4f: %s\n", step,
                     step * o.strain_increment, at.x(), at.y(), why->what());
        write_fields();
        return 1;
      }

    double volume = 0, tzz = 0, e_sum = 0;
    for (int e = 0; e < pb.mesh.elements(); ++e) {
      const ElementKinematics k = element_kinematics(pb.mesh, e, false);
      for (std::size_t g = 0; g < 9; ++g) {
        const std::size_t p = 9 * static_cast<std::size_t>(e) + g;
        volume += k.volume[g];
        tzz += k.volume[g] * state.stress[p](2, 2);
        e_sum += k.volume[g] * state.void_ratio[p];
      }
    }
    const double height = pb.mesh.x[static_cast<std::size_t>(pb.top.front())].y();
    const double eps1 = (kHeight - height) / kHeight;
    const double q = force / area - kCellPressure;
    const double q_mean = -tzz / volume - kCellPressure;
    const double eps_v = (volume0 - volume) / volume0;
    csv << fmt::format("{},{:.6g},{:.8g},{:.8g},{:.8g},{:.8g},{},{:.3g}\n", step, eps1, q, q_mean, eps_v,
                       e_sum / volume, iteration, res);
    csv.flush();
    if (step % 25 == 0 || step == steps)
      std::fprintf(stderr, "step %d eps1 %.4f q %.2f (mean %.2f) eps_v %.5f, %d iterations, residual %.2g\n", step,
                   eps1, q, q_mean, eps_v, iteration, res);
  }
  write_fields();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = read_options(argc, argv);
  std::unique_ptr<Material> law;
  try {
    law = make_material(o.law, o.parameters);
  } catch (const MaterialError& e) {
    usage(e.what());
  }
  try {
    return run(o, *law);
  } catch (const std::exception& e) {  // an element turned inside out, a law's error
    std::fprintf(stderr, "fe_reference: %s\n", e.what());
    return 1;
  }
}
