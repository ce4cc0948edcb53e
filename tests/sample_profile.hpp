// What a triaxial run does to the sample's shape, measured the same way for SPARC and FPM: where its
// centre lies across the axis (the plate points' centroid, the centre of mass), and the membrane's
// radius layer by layer with the smooth barrel through it; and a run of a shipped example in process,
// told of every step, for the tests that follow these over a run.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "cloud/point_cloud.hpp"
#include "fpm/fpm.hpp"
#include "io/config.hpp"
#include "scenario/measurement.hpp"
#include "scenario/scenario.hpp"
#include "scenario/simulation.hpp"
#include "scenario/staggered_balance.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil::test_support {

// `mfsoil run examples/<example> --method <method> <sets>` in process, without outputs (the folder is
// removed afterwards), on_step told after every accepted step and for the initial state. method:
// "sparc" or "fpm", with the scheme's default settings and the scenario's jaumann; wrap, if given, gets
// that scheme and returns the one the run takes (a test's scheme around it).
using SchemeWrap = std::function<std::unique_ptr<scenario::Scheme>(std::unique_ptr<scenario::Scheme>)>;
inline scenario::RunResult run_example_in_process(const std::string& method, const std::string& example,
                                                  std::vector<std::pair<std::string, std::string>> sets,
                                                  const std::function<void(const scenario::Simulation&)>& on_step,
                                                  const SchemeWrap& wrap = {}) {
  std::ifstream in(std::filesystem::path(MFSOIL_SOURCE_DIR) / "examples" / example);
  std::stringstream text;
  text << in.rdbuf();
  sets.insert(sets.begin(),
              {{"output.field_interval", "0"}, {"output.checkpoint_interval", "0"}, {"output.progress", "false"}});
  io::Config cfg = io::Config::parse(text.str(), example);
  for (const auto& [key, value] : sets) cfg.set(key, value);
  scenario::Scenario s = scenario::read_scenario(cfg);
  // The scheme's table: only its `balance` (the other keys keep their defaults here).
  const std::optional<io::Config> table = cfg.table(method);
  const bool staggered = !table || scenario::read_staggered_balance(*table, true);
  cfg.check_all_keys_used();
  auto material = s.make_material();
  std::unique_ptr<scenario::Scheme> scheme;
  if (method == "sparc") {
    sparc::SparcSettings settings;
    settings.jaumann = s.jaumann;
    settings.staggered = staggered;
    scheme = std::make_unique<sparc::Sparc>(*material, settings);
  } else {
    fpm::FpmSettings settings;
    settings.jaumann = s.jaumann;
    settings.staggered = staggered;
    scheme = std::make_unique<fpm::Fpm>(*material, settings);
  }
  if (wrap) scheme = wrap(std::move(scheme));
  const auto dir =
      std::filesystem::temp_directory_path() / ("mfsoil-test-" + method + "-in-process-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  scenario::Simulation sim(scenario::RunInput{example, text.str(), sets}, s, std::move(material), std::move(scheme),
                           dir);
  scenario::RunOptions options;
  options.quiet = true;
  options.on_step = on_step;
  const scenario::RunResult r = sim.run(options);
  std::filesystem::remove_all(dir);
  return r;
}

// The lateral position (x2, x3) of the centroid of the points with weights w (w_i < 0: left out).
inline Eigen::Vector2d lateral_centroid(const cloud::PointCloud& c, const std::vector<double>& w) {
  double sum = 0;
  Eigen::Vector2d at = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (w[i] < 0) continue;
    sum += w[i];
    at += w[i] * c.position[i].tail<2>();
  }
  return at / sum;
}

// How far that centroid moved across the axis from the cloud `initial` to `now` (the same points).
inline double lateral_shift(const cloud::PointCloud& initial, const cloud::PointCloud& now,
                            const std::vector<double>& w) {
  return (lateral_centroid(now, w) - lateral_centroid(initial, w)).norm();
}

// Weights of the lateral_centroid of the points on the plates, each the same: the centroid that the
// centring holds (through their velocities, scenario::Centring).
inline std::vector<double> plate_points(const cloud::PointCloud& c) {
  std::vector<double> w(c.size(), -1.0);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.surfaces[i] & cloud::surface::plates) w[i] = 1.0;
  return w;
}

// Weights of the sample's centre of mass: each point's solid volume (its grains' mass over their density).
inline const std::vector<double>& solid_mass(const cloud::PointCloud& c) {
  return c.scalar_fields.at(scenario::kSolidVolume);
}

// The layers of a regular cloud (the points that started at the same x1), bottom to top, the rim layers
// (on the plates) first and last: the membrane's mean radius at its mean x1 now, and the void ratio of
// the point on the axis.
struct Layer {
  double x = 0, radius = 0, axis_void_ratio = 0;
};
inline std::vector<Layer> layers(const cloud::PointCloud& initial, const cloud::PointCloud& now) {
  struct Sums {
    Layer layer;
    int membrane = 0;
  };
  std::map<long, Sums> by_x;  // by the initial x1 in units of 1e-9 m
  for (std::size_t i = 0; i < now.size(); ++i) {
    Sums& sums = by_x[std::lround(initial.position[i][0] * 1e9)];
    if (initial.position[i].tail<2>().norm() < 1e-9) sums.layer.axis_void_ratio = now.void_ratio[i];
    if (!(now.surfaces[i] & cloud::surface::membrane)) continue;
    sums.layer.x += now.position[i][0];
    sums.layer.radius += now.position[i].tail<2>().norm();
    ++sums.membrane;
  }
  std::vector<Layer> out;
  for (const auto& [key, sums] : by_x)
    out.push_back({sums.layer.x / sums.membrane, sums.layer.radius / sums.membrane, sums.layer.axis_void_ratio});
  return out;
}

// The RMS of y about its least-squares quadratic in x over the inner layers (all but the rim layers).
inline double rms_about_a_quadratic(const std::vector<Layer>& layers, double Layer::*y) {
  const auto inner = static_cast<Eigen::Index>(layers.size()) - 2;
  Eigen::MatrixXd a(inner, 3);
  Eigen::VectorXd b(inner);
  for (Eigen::Index k = 0; k < inner; ++k) {
    const Layer& l = layers[static_cast<std::size_t>(k + 1)];
    a.row(k) << 1.0, l.x, l.x * l.x;
    b(k) = l.*y;
  }
  return std::sqrt((b - a * a.colPivHouseholderQr().solve(b)).squaredNorm() / static_cast<double>(inner));
}

// How far the membrane strays from a smooth barrel: the RMS of the inner layers' radius about their
// quadratic, over the bulge, the largest inner layer's radius minus the initial radius r0.
inline double zig_zag(const std::vector<Layer>& layers, double r0) {
  double bulge = 0;
  for (std::size_t k = 1; k + 1 < layers.size(); ++k) bulge = std::max(bulge, layers[k].radius - r0);
  return rms_about_a_quadratic(layers, &Layer::radius) / bulge;
}

}  // namespace mfsoil::test_support
