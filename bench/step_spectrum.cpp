// step_spectrum CONFIG [--set KEY=VALUE]... [--at EPS1,EPS1,...] [--every STEPS] [--mode PREFIX]
//               [--perturbation H]
//
// The linear stability of SPARC's step on a run's own cloud (docs/scenarios.md, "The spectrum of the
// step"): runs the scenario as `mfsoil run` would (without outputs; the [sparc] table's defaults) and,
// at the first step starting at or past each eps1 of --at, prints the leading eigenvalues of the step's
// amplification of a perturbation of the stress and void ratio (sparc::step_amplification), the growth
// of its leading mode per unit axial strain, that of the homogeneous perturbation (the element test's
// as the cloud takes it) and the element test's from the law alone. Every --every steps (default 10)
// it prints the velocity's misfit against its affine field (relative to the largest velocity), the
// quantity whose growth the runs measure. --mode PREFIX writes the leading mode of each analysis to
// PREFIX_<eps1>.csv (x, y, z, the six stress components, e; largest entry 1). --perturbation: the
// central differences' step, relative (sparc::step_amplification; default 1e-6).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "io/config.hpp"
#include "scenario/scenario.hpp"
#include "scenario/simulation.hpp"
#include "sparc/step_spectrum.hpp"
#include "study_options.hpp"

namespace {

using namespace mfsoil;

constexpr const char* kUsage =
    "step_spectrum CONFIG [--set KEY=VALUE]... [--at EPS1,...] [--every STEPS] [--mode PREFIX] [--perturbation H]";

[[noreturn]] void usage(const std::string& why) { bench::usage_error("step_spectrum", kUsage, why); }

double number(const std::string& text, const std::string& what) {
  return bench::study_number("step_spectrum", kUsage, text, what);
}

// How far the interior's gradient stencils are from a summation-by-parts pair: with volumes V, the
// divergence of the momentum rows (the same stencils) is the negative V-weighted adjoint of the gradient
// where V_i g_ik = -V_k g_ki for every pair of interior points i, k (g_ik the weights of k in i's
// stencil). The volumes that come nearest are found, not assumed: the smallest generalised eigenvalue of
// sum over pairs |V_i g_ik + V_k g_ki|^2 against sum |V_i g_ik|^2 + |V_k g_ki|^2; its square root is the
// defect (0: an exact pair; 1: no relation), with the spread max V / min V of the volumes found.
std::pair<double, double> adjoint_defect(const cloud::PointCloud& c, const scenario::Discretisation& ops) {
  std::vector<int> slot(c.size(), -1);
  int m = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.tag[i] == cloud::BoundaryTag::interior) slot[i] = m++;
  Eigen::MatrixXd num = Eigen::MatrixXd::Zero(m, m), den = Eigen::MatrixXd::Zero(m, m);
  const auto weight = [&](std::size_t i, std::size_t k) -> Vector3 {
    const wmls::Stencil& s = ops.stencils[i];
    for (int kk = 0; kk < s.size(); ++kk)
      if (static_cast<std::size_t>(s.neighbours[static_cast<std::size_t>(kk)]) == k)
        return {s.coefficients(0, kk), s.coefficients(1, kk), s.coefficients(2, kk)};
    return Vector3::Zero();
  };
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (slot[i] < 0) continue;
    for (const auto kp : ops.stencils[i].neighbours) {
      const auto k = static_cast<std::size_t>(kp);
      if (k == i || slot[k] < 0 || (k < i && weight(k, i) != Vector3::Zero())) continue;  // each pair once
      const Vector3 a = weight(i, k), b = weight(k, i);
      const int p = slot[i], q = slot[k];
      num(p, p) += a.squaredNorm();
      num(q, q) += b.squaredNorm();
      num(p, q) += a.dot(b);
      num(q, p) += a.dot(b);
      den(p, p) += a.squaredNorm();
      den(q, q) += b.squaredNorm();
    }
  }
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> solver(num, den);
  const Eigen::VectorXd v = solver.eigenvectors().col(0).cwiseAbs();
  return {std::sqrt(std::max(solver.eigenvalues()(0), 0.0)), v.maxCoeff() / v.minCoeff()};
}

}  // namespace

int main(int argc, char** argv) {
  const bench::StudyOptions o = bench::read_study_options(
      argc, argv, "step_spectrum", kUsage,
      {{"output.field_interval", "0"}, {"output.checkpoint_interval", "0"}, {"output.progress", "false"}});
  const std::string& config = o.config;
  const auto& sets = o.sets;
  std::vector<double> at;
  long every = 10;
  std::string mode_prefix;
  double perturbation = 1e-6;
  for (const auto& [option, value] : o.options) {
    if (option == "--at") {
      std::stringstream list(value);
      for (std::string item; std::getline(list, item, ',');) at.push_back(number(item, "--at"));
      std::sort(at.begin(), at.end());
    } else if (option == "--every") {
      every = static_cast<long>(number(value, "--every"));
    } else if (option == "--perturbation") {
      perturbation = number(value, "--perturbation");
      if (!(perturbation > 0)) usage("--perturbation must be positive");
    } else if (option == "--mode") {
      mode_prefix = value;
    } else {
      usage("unknown option " + option);
    }
  }
  try {
    io::Config cfg = bench::study_config(o);
    scenario::Scenario s = scenario::read_scenario(cfg, std::filesystem::path(config).parent_path());
    cfg.skip("sparc");
    cfg.skip("solver");
    cfg.check_all_keys_used();
    auto material = s.make_material();
    sparc::SparcSettings settings;
    settings.jaumann = s.jaumann;
    settings.staggered = false;  // the spectrum is of the collocated balance, whose state is the points'
    const Material& law = *material;
    auto probe = std::make_unique<sparc::SpectrumProbe>(
        std::make_unique<sparc::Sparc>(law, settings), at,
        [&](const sparc::StepSpectrum& spectrum, const cloud::PointCloud& before, const scenario::Discretisation& ops) {
          std::printf("spectrum at eps1 %.4f (increment %.2e):", spectrum.eps1, spectrum.strain_increment);
          for (const auto& l : spectrum.eigenvalues) std::printf(" %.6f%+.6fi", l.real(), l.imag());
          // Per unit eps1 = dh / h0, as the spectrum's.
          const double element = sparc::element_growth(law, before.stress[0], before.tensor_fields.at("stretching")[0],
                                                       before.void_ratio[0]) /
                                 (1.0 - spectrum.eps1);
          std::printf("\n  growth of the leading mode %.1f per unit strain (%.1f with e held); homogeneous "
                      "perturbation %.2f (leaves it by %.1e); element test from the law %.2f\n",
                      spectrum.growth, spectrum.growth_without_void_ratio, spectrum.homogeneous_growth,
                      spectrum.homogeneous_leak, element);
          const auto [defect, spread] = adjoint_defect(before, ops);
          double neighbours = 0, h = 0;
          for (std::size_t i = 0; i < before.size(); ++i) {
            neighbours += static_cast<double>(ops.stencils[i].size());
            h += before.smoothing_length[i];
          }
          const auto n = static_cast<double>(before.size());
          std::printf("  interior stencils off a summation-by-parts pair by %.3f (volumes found spread %.2f); mean "
                      "stencil %.2f points, mean h %.5f m; the Jacobian's singular values from %.2e of the largest\n",
                      defect, spread, neighbours / n, h / n, spectrum.jacobian_singular_ratio);
          if (mode_prefix.empty()) return;
          std::ofstream out(fmt::format("{}_{:.4f}.csv", mode_prefix, spectrum.eps1));
          out << "x,y,z,T11,T22,T33,T12,T13,T23,e\n";
          for (std::size_t i = 0; i < before.size(); ++i) {
            const Vector3& x = before.position[i];
            out << fmt::format("{:.6g},{:.6g},{:.6g}", x.x(), x.y(), x.z());
            for (int k = 0; k < sparc::kStateEntries; ++k)
              out << fmt::format(",{:.6g}", spectrum.mode(sparc::kStateEntries * static_cast<Eigen::Index>(i) + k));
            out << "\n";
          }
        },
        perturbation);
    const auto dir = std::filesystem::temp_directory_path() / fmt::format("mfsoil-step-spectrum-{}", getpid());
    std::filesystem::remove_all(dir);
    scenario::Simulation sim(scenario::RunInput{config, o.text, sets}, s, std::move(material), std::move(probe),
                             dir);
    scenario::RunOptions options;
    options.quiet = true;
    options.on_step = [&](const scenario::Simulation& run) {
      if (every > 0 && run.state().step % every == 0)
        std::printf("step %ld eps1 %.4f misfit %.3e\n", run.state().step, run.measurement().eps1,
                    sparc::affine_misfit(run.cloud()));
      std::fflush(stdout);
    };
    const scenario::RunResult r = sim.run(options);
    std::filesystem::remove_all(dir);
    std::printf("run %s after %ld steps%s%s\n", std::string(scenario::to_string(r.status)).c_str(), r.steps,
                r.message.empty() ? "" : ": ", r.message.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "step_spectrum: %s\n", e.what());
    return 2;
  }
  return 0;
}
