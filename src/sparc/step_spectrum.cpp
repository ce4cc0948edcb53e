#include "sparc/step_spectrum.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

namespace mfsoil::sparc {
namespace {

// The sample's height: its extent along e1.
double height(const cloud::PointCloud& c) {
  double lo = 0, hi = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    lo = i == 0 ? c.position[i].x() : std::min(lo, c.position[i].x());
    hi = i == 0 ? c.position[i].x() : std::max(hi, c.position[i].x());
  }
  return hi - lo;
}

// The eigenvalues of m, largest modulus first.
std::vector<std::complex<double>> eigenvalues(const Eigen::MatrixXd& m) {
  const Eigen::EigenSolver<Eigen::MatrixXd> solver(m, false);
  std::vector<std::complex<double>> all(solver.eigenvalues().begin(), solver.eigenvalues().end());
  std::sort(all.begin(), all.end(), [](auto a, auto b) { return std::abs(a) > std::abs(b); });
  return all;
}

}  // namespace

StepSpectrum step_spectrum(const Eigen::MatrixXd& amplification, double strain_increment, int leading) {
  StepSpectrum s;
  s.strain_increment = strain_increment;
  const Eigen::Index size = amplification.rows();
  std::vector<std::complex<double>> all = eigenvalues(amplification);
  all.resize(std::min(all.size(), static_cast<std::size_t>(leading)));
  s.eigenvalues = all;
  s.growth = std::log(std::abs(all.front())) / strain_increment;

  std::vector<Eigen::Index> stress_entries;
  for (Eigen::Index i = 0; i < size; ++i)
    if (i % kStateEntries < 6) stress_entries.push_back(i);
  const Eigen::MatrixXd stress_only = amplification(stress_entries, stress_entries);
  s.growth_without_void_ratio = std::log(std::abs(eigenvalues(stress_only).front())) / strain_increment;

  // The leading mode by inverse iteration, shifted a little off the eigenvalue so that the factors stay
  // finite: a few iterations settle it, the other eigenvalues being 1e9 times farther.
  const std::complex<double> shift = all.front() * (1.0 + 1e-9);
  const Eigen::MatrixXcd shifted =
      amplification.cast<std::complex<double>>() - shift * Eigen::MatrixXcd::Identity(size, size);
  const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(shifted);
  Eigen::VectorXcd x = Eigen::VectorXcd::Ones(size);
  for (int k = 0; k < 4; ++k) x = lu.solve(x).normalized();
  Eigen::Index largest = 0;
  x.cwiseAbs().maxCoeff(&largest);
  x /= x(largest);  // the phase of a complex mode fixed at its largest entry
  s.mode = x.real();

  // The homogeneous perturbations: T11 alike at every point, e alike at every point.
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(size, 2);
  for (Eigen::Index i = 0; i < size; i += kStateEntries) {
    u(i, 0) = 1.0;
    u(i + 6, 1) = 1.0;
  }
  const Eigen::MatrixXd mu = amplification * u;
  const Eigen::Matrix2d restricted = (u.transpose() * u).inverse() * (u.transpose() * mu);
  s.homogeneous_leak = (mu - u * restricted).norm() / mu.norm();
  const Eigen::Vector2cd mus = restricted.eigenvalues();
  s.homogeneous_growth = std::log(std::max(std::abs(mus(0)), std::abs(mus(1)))) / strain_increment;
  return s;
}

double element_growth(const Material& material, const Tensor& stress, const Tensor& stretching, double e) {
  // Central differences of H in T11 and e; the tangent dH/dD is the law's own.
  const double dt_11 = 1e-6 * stress.norm(), de = 1e-6;
  const Tensor axial = unit_component(0);
  const Sym6 by_t11 = to_components(material.stress_rate(stress + dt_11 * axial, stretching, e) -
                                    material.stress_rate(stress - dt_11 * axial, stretching, e)) /
                      (2 * dt_11);
  const Sym6 by_e = to_components(material.stress_rate(stress, stretching, e + de) -
                                  material.stress_rate(stress, stretching, e - de)) /
                    (2 * de);
  const Jacobian6 k = material.stress_rate_tangent(stress, stretching, e);
  // The five held stress components (22, 33, 12, 13, 23) fix the five free stretchings of the same
  // components: du = -K_uu^{-1} (dH_u/dT11 dT11 + dH_u/de de).
  const Eigen::Matrix<double, 5, 5> kuu = k.bottomRightCorner<5, 5>();
  const Eigen::PartialPivLU<Eigen::Matrix<double, 5, 5>> lu(kuu);
  Eigen::Matrix<double, 5, 2> rhs;
  rhs << by_t11.tail<5>(), by_e.tail<5>();
  const Eigen::Matrix<double, 5, 2> du = -lu.solve(rhs);
  Eigen::Matrix2d rate;
  rate.row(0) = Eigen::RowVector2d(by_t11(0), by_e(0)) + k.block<1, 5>(0, 1) * du;
  // e' = (1 + e) tr D: its change by the lateral stretchings and by e itself.
  rate.row(1) = (1.0 + e) * (du.row(0) + du.row(1));
  rate(1, 1) += stretching.trace();
  const Eigen::Vector2cd mus = rate.eigenvalues();
  return std::max(mus(0).real(), mus(1).real()) / std::abs(stretching(0, 0));
}

double affine_misfit(const cloud::PointCloud& c) {
  const auto n = static_cast<Eigen::Index>(c.size());
  Eigen::MatrixXd a(n, 4), v(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    a.row(i) << c.position[static_cast<std::size_t>(i)].transpose(), 1.0;
    v.row(i) = c.velocity[static_cast<std::size_t>(i)].transpose();
  }
  const double largest = v.cwiseAbs().maxCoeff();
  if (!(largest > 0)) return 0;
  const Eigen::MatrixXd fit = a * a.colPivHouseholderQr().solve(v);
  return (v - fit).cwiseAbs().maxCoeff() / largest;
}

SpectrumProbe::SpectrumProbe(std::unique_ptr<Sparc> sparc, std::vector<double> at, Report report, double perturbation)
    : sparc_(std::move(sparc)), at_(std::move(at)), report_(std::move(report)), perturbation_(perturbation) {}

scenario::StepReport SpectrumProbe::step(cloud::PointCloud& cloud, const scenario::Discretisation& operators,
                                         const scenario::BoundaryConditions& bc, double dt) {
  if (height0_ == 0) height0_ = height(cloud);
  const double eps1 = 1.0 - height(cloud) / height0_;
  std::optional<cloud::PointCloud> before;
  if (next_ < at_.size() && eps1 >= at_[next_]) before = cloud;
  const scenario::StepReport report = sparc_->step(cloud, operators, bc, dt);
  if (!before) return report;
  Eigen::VectorXd v(3 * static_cast<Eigen::Index>(cloud.size()));
  for (std::size_t i = 0; i < cloud.size(); ++i) v.segment<3>(3 * static_cast<Eigen::Index>(i)) = cloud.velocity[i];
  const StepLinearisation linear = step_amplification(sparc_->material(), sparc_->settings(), *before, operators, bc,
                                                      dt, v, perturbation_);
  StepSpectrum s = step_spectrum(linear.amplification, std::abs(bc.plate_velocity) * dt / height0_);
  s.jacobian_singular_ratio = linear.jacobian_singular_ratio;
  s.eps1 = eps1;
  while (next_ < at_.size() && eps1 >= at_[next_]) ++next_;
  report_(s, *before, operators);
  return report;
}

}  // namespace mfsoil::sparc
