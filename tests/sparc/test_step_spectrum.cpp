// The spectrum of SPARC's step (sparc/step_spectrum.hpp, docs/scenarios.md "The spectrum of the step")
// on the lubricated triaxial example, loose sand: it must take the homogeneous perturbation as the
// element test does, find no growing mode on the regular lattice, and on the lattice jittered by 0.35
// (seed 2) predict the growth of the velocity's misfit that the same run shows.
#include <gtest/gtest.h>

#include <unistd.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "io/config.hpp"
#include "scenario/scenario.hpp"
#include "scenario/simulation.hpp"
#include "sparc/step_spectrum.hpp"

namespace mfsoil {
namespace {

struct Probed {
  sparc::StepSpectrum spectrum;
  double element = 0;                   // element_growth at the analysed step's start
  std::vector<double> eps1, misfit;  // of every accepted step
};

// examples/triaxial.toml, loose sand, with `sets`, analysed at the first step from eps1 = at.
Probed probe(std::vector<std::pair<std::string, std::string>> sets, double at) {
  std::ifstream in(std::filesystem::path(MFSOIL_SOURCE_DIR) / "examples" / "triaxial.toml");
  std::stringstream text;
  text << in.rdbuf();
  sets.insert(sets.begin(), {{"output.field_interval", "0"}, {"output.checkpoint_interval", "0"},
                             {"output.progress", "false"}, {"initial.e0", "0.9"}});
  io::Config cfg = io::Config::parse(text.str(), "triaxial.toml");
  for (const auto& [key, value] : sets) cfg.set(key, value);
  scenario::Scenario s = scenario::read_scenario(cfg);
  cfg.check_all_keys_used();
  auto material = s.make_material();
  sparc::SparcSettings settings;
  settings.jaumann = s.jaumann;
  settings.staggered = false;  // the spectrum is of the collocated balance, whose state is the points'
  Probed out;
  auto scheme = std::make_unique<sparc::SpectrumProbe>(
      std::make_unique<sparc::Sparc>(*material, settings), std::vector<double>{at},
      [&, &law = *material](const sparc::StepSpectrum& spectrum, const cloud::PointCloud& before,
                             const scenario::Discretisation&) {
        out.spectrum = spectrum;
        out.element = sparc::element_growth(law, before.stress[0], before.tensor_fields.at("stretching")[0],
                                            before.void_ratio[0]) /
                      (1.0 - spectrum.eps1);  // per unit eps1 = dh / h0, as the spectrum's
      });
  const auto dir = std::filesystem::temp_directory_path() / ("mfsoil-test-spectrum-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  scenario::Simulation sim(scenario::RunInput{"triaxial.toml", text.str(), sets}, s, std::move(material),
                           std::move(scheme), dir);
  scenario::RunOptions options;
  options.quiet = true;
  options.on_step = [&](const scenario::Simulation& run) {
    out.eps1.push_back(run.measurement().eps1);
    out.misfit.push_back(run.state().step > 0 ? sparc::affine_misfit(run.cloud()) : 0.0);
  };
  const scenario::RunResult r = sim.run(options);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(r.status, scenario::RunStatus::complete) << r.message;
  return out;
}

// Whole runs of 200 steps and a dense eigenproblem of order 1911: too long under the sanitizers.
#ifdef MFSOIL_SANITIZE
#define SKIP_UNDER_THE_SANITIZERS() GTEST_SKIP() << "too long under the sanitizers"
#else
#define SKIP_UNDER_THE_SANITIZERS() (void)0
#endif

// Growth per unit strain of the misfit between the steps nearest eps1 = from and to.
double measured_growth(const Probed& p, double from, double to) {
  auto nearest = [&](double e) {
    std::size_t best = 0;
    for (std::size_t k = 0; k < p.eps1.size(); ++k)
      if (std::abs(p.eps1[k] - e) < std::abs(p.eps1[best] - e)) best = k;
    return best;
  };
  const std::size_t a = nearest(from), b = nearest(to);
  return std::log(p.misfit[b] / p.misfit[a]) / (p.eps1[b] - p.eps1[a]);
}

// The homogeneous perturbation is the element test's: its growth as the cloud takes it equals the
// law's alone (element_growth, per unit eps1): measured -7.74 and -7.74 per unit eps1 at eps1 = 0.04
// (regular, jittered), the law's -7.43 per unit logarithmic strain over 1 - eps1 = 0.96, and from 0.01
// to 0.09 within 0.1 % on the regular cloud. The bar, 0.5 %, is that of the runs' q against the
// element test (docs/scenarios.md). The homogeneous perturbations stay homogeneous to 6e-7.
void expect_the_element_tests_growth(const Probed& p) {
  EXPECT_NEAR(p.spectrum.homogeneous_growth, p.element, 0.005 * std::abs(p.element));
  EXPECT_LT(p.spectrum.homogeneous_leak, 1e-4);
}

// Regular lattice, eps1 = 0.04 at the run's increment 2e-4: the leading mode grows by 0.7 per unit
// strain (a factor 1.07 to eps1 = 0.1: neutral; the misfit stays below 1e-12). The bar, 30, is 40
// times that and a tenth of the jittered cloud's 320.
TEST(StepSpectrum, FindsNoGrowingModeOnTheRegularLattice) {
  SKIP_UNDER_THE_SANITIZERS();
  const Probed p = probe({{"loading.eps1_max", "0.0404"}}, 0.04);
  std::printf("regular: leading growth %.2f per unit strain, homogeneous %.3f, element test %.3f\n",
              p.spectrum.growth, p.spectrum.homogeneous_growth, p.element);
  EXPECT_LT(p.spectrum.growth, 30.0);
  expect_the_element_tests_growth(p);
}

// Jittered by 0.35, seed 2, eps1 = 0.04: the spectrum's leading mode grows by 321 per unit strain (the
// element test's decays, -7.7), and the run's misfit grows by 362 per unit strain between eps1 = 0.035
// and 0.045 (from about 2e-9 to 6e-8, far above rounding and far below the percent level where the field
// is no longer homogeneous). The prediction holds the positions, which the run moves, the likely share
// of the 11 % between them (docs/scenarios.md, "The spectrum of the step"). Bars: the prediction within
// 25 % of the run's growth, and above 200 (the regular lattice's is 0.75). Measured with the plate
// points' neighbourhoods of the interior's size (`wmls.plate_neighbours = 30`), where the mode is
// strongest: with the default 40 it grows by 161 (the spectrum) and 244 (the run) per unit strain, a
// mode of its own at the plates being gone (docs/sparc.md, "A singular step on irregular clouds"), and
// what the test needs is a mode that grows clearly.
TEST(StepSpectrum, PredictsTheGrowthOfTheModeOnALatticeJitteredByAThirdOfTheSpacing) {
  SKIP_UNDER_THE_SANITIZERS();
  const Probed p = probe({{"geometry.jitter", "0.35"}, {"geometry.seed", "2"}, {"loading.eps1_max", "0.046"},
                          {"wmls.plate_neighbours", "30"}},
                         0.04);
  const double run = measured_growth(p, 0.035, 0.045);
  std::printf("jitter 0.35, seed 2: leading growth %.1f per unit strain, the run's %.1f; homogeneous %.3f, element "
              "test %.3f\n",
              p.spectrum.growth, run, p.spectrum.homogeneous_growth, p.element);
  EXPECT_GT(p.spectrum.growth, 200.0);
  EXPECT_NEAR(p.spectrum.growth, run, 0.25 * run);
  expect_the_element_tests_growth(p);
}

}  // namespace
}  // namespace mfsoil
