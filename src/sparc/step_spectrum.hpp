// The spectrum of SPARC's step about the state of a run (docs/scenarios.md, "The spectrum of the step"):
// the eigenvalues of step_amplification, how fast its leading mode grows per unit axial strain, and
// the same for the homogeneous perturbation alone, which is the element test's own. A probe scheme takes
// SPARC's steps of a run and analyses those at the axial strains asked for, so that the state analysed
// is the run's own (the cloud, its stencils, the boundary rows of the step).
#pragma once

#include <complex>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "material/material.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil::sparc {

struct StepSpectrum {
  double eps1 = 0;              // axial strain at the step's start
  double strain_increment = 0;  // the step's increment of eps1
  // The leading eigenvalues of the amplification, largest modulus first.
  std::vector<std::complex<double>> eigenvalues;
  // ln |lambda| / strain_increment of the leading eigenvalue: the growth per unit eps1 = dh / h0 of the
  // fastest mode of the discrete step (a mode that decays has a negative growth).
  double growth = 0;
  // The same with the void ratio held (the stress's rows and columns alone): what the mode owes to e.
  double growth_without_void_ratio = 0;
  // The same of the amplification restricted to the homogeneous perturbations (T11 and e alike at every
  // point, which every cloud's stencils keep homogeneous): the element test's growth as the cloud takes it.
  double homogeneous_growth = 0;
  // How far the amplification takes a homogeneous perturbation out of the homogeneous ones (relative):
  // rounding where the stencils reproduce linear fields.
  double homogeneous_leak = 0;
  // StepLinearisation's: the step's Jacobian's smallest singular value over its largest.
  double jacobian_singular_ratio = 0;
  // The leading mode's stress and void ratio (kStateEntries per point, the real part, unit largest entry).
  Eigen::VectorXd mode;
};

// The spectrum of an amplification (kStateEntries per point) of a step that advanced eps1 by
// strain_increment; `leading` eigenvalues kept.
StepSpectrum step_spectrum(const Eigen::MatrixXd& amplification, double strain_increment, int leading = 8);

// The element test's growth per unit logarithmic axial strain (|D11| t; per unit eps1 = dh/h0 it is
// this over 1 - eps1) under triaxial control: the axial stretching D11 < 0
// prescribed, the lateral and the shear stresses held, the state (T11, e) perturbed; the largest real
// part of the eigenvalues of d(T11', e')/d(T11, e) over |D11|, at the stress T, stretching D and void
// ratio e (laws without state variables of their own). From the law alone.
double element_growth(const Material& material, const Tensor& stress, const Tensor& stretching, double e);

// The velocity's misfit against its least-squares affine field, relative to the largest velocity (0
// for a cloud at rest): how far a run's field has left the homogeneous one, whose growth over the
// strain is what the spectrum predicts.
double affine_misfit(const cloud::PointCloud& cloud);

// A scheme that takes SPARC's steps and, at the first step starting at or past each of `at` (eps1,
// ascending), also analyses it: report gets the spectrum of that step, at its converged velocity.
// eps1 is read from the cloud's height (its extent along e1), against the first step's.
class SpectrumProbe final : public scenario::Scheme {
 public:
  using Report = std::function<void(const StepSpectrum&, const cloud::PointCloud& before,
                                     const scenario::Discretisation& operators)>;
  // perturbation: step_amplification's.
  SpectrumProbe(std::unique_ptr<Sparc> sparc, std::vector<double> at, Report report, double perturbation = 1e-6);
  std::string_view name() const override { return sparc_->name(); }
  std::string linear_solver(std::size_t points) const override { return sparc_->linear_solver(points); }
  double step_memory(double points) const override { return sparc_->step_memory(points); }
  scenario::StepReport step(cloud::PointCloud& cloud, const scenario::Discretisation& operators,
                            const scenario::BoundaryConditions& bc, double dt) override;

 private:
  std::unique_ptr<Sparc> sparc_;
  std::vector<double> at_;
  std::size_t next_ = 0;
  double height0_ = 0;
  Report report_;
  double perturbation_;
};

}  // namespace mfsoil::sparc
