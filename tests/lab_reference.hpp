// The element test of a lab test's path as the reference of a run on a point cloud, and the runs of the
// shipped examples measured against it, shared by the SPARC and FPM tests so that both are measured
// the same way.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "app/cli.hpp"

#include "element/element_test.hpp"
#include "element/lab_tests.hpp"
#include "material/material.hpp"
#include "sanitizer_scale.hpp"

namespace mfsoil::test {

// The element test, sampled every 1e-6 of axial strain (linear interpolation between samples errs by
// less than 1e-5 relative even on the stiff unloading branch), as (phase, eps1, value) rows. Under the
// sanitizers every 1e-5: the samples, which bound the integrator's steps, were most of a short run's
// time there, and the errors measured against them below change in none of their printed digits.
struct Reference {
  std::vector<int> phase;
  std::vector<double> eps1, sigma1, q, eps_v;
  explicit Reference(const element::LabTest& test) {
    element::IntegrationSettings s;
    s.tolerance = 1e-10;
    s.output_interval = plain_or_sanitize(1e-6, 1e-5);
    const auto m = make_material("hostun");
    const auto r = element::run_element_test(*m, test.initial, test.phases, s);
    EXPECT_TRUE(r.ok()) << r.failure;
    for (const auto& st : r.states) {
      const auto row = element::observe(st);
      phase.push_back(st.phase);
      eps1.push_back(row.eps1);
      sigma1.push_back(row.sigma[0]);
      q.push_back(row.q);
      eps_v.push_back(row.eps_v);
    }
  }
  // The quantity at axial strain e within phase p (0-based), interpolated along that phase's branch.
  double at(const std::vector<double>& y, int p, double e) const {
    const auto& branch = branch_of(y, p);
    const auto it = std::lower_bound(branch.begin(), branch.end(), std::make_pair(e, -1e300));
    const std::size_t k = std::clamp<std::size_t>(static_cast<std::size_t>(it - branch.begin()), 1, branch.size() - 1);
    const double w = (e - branch[k - 1].first) / (branch[k].first - branch[k - 1].first);
    return (1 - w) * branch[k - 1].second + w * branch[k].second;
  }

 private:
  // The branch of y in phase p as (eps1, y), sorted by eps1, built once: every step of a run asks for it
  // (building it at each step took a sixth of a short oedometer test's time).
  const std::vector<std::pair<double, double>>& branch_of(const std::vector<double>& y, int p) const {
    auto& branch = branches[{&y, p}];
    if (branch.empty()) {
      for (std::size_t k = 0; k < eps1.size(); ++k)
        if (phase[k] == p || (k + 1 < eps1.size() && phase[k + 1] == p)) branch.emplace_back(eps1[k], y[k]);
      std::sort(branch.begin(), branch.end());
    }
    return branch;
  }
  mutable std::map<std::pair<const std::vector<double>*, int>, std::vector<std::pair<double, double>>> branches;
};

// `mfsoil run examples/<example> --method <method> <sets>` into a fresh folder; its curves.csv.
inline Csv run_example(const std::string& method, const std::string& example, const std::string& name,
                       const std::string& sets) {
  const auto dir = scratch(name);
  const auto r = mfsoil("run " + std::string(MFSOIL_SOURCE_DIR) + "/examples/" + example + " --method " + method +
                            " --quiet --out " + (dir / "out").string() + " " + sets,
                        dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return read_csv(dir / "out" / "curves.csv");
}

// Largest |sigma1 - reference| / reference over every step of an oedometer program.
inline double oedometer_error(const Csv& c, const Reference& ref) {
  const auto phase = c.column("phase"), eps1 = c.column("eps1"), sigma1 = c.column("sigma1");
  double worst = 0;
  for (const auto& row : c.rows) {
    const double expected = ref.at(ref.sigma1, static_cast<int>(row[phase]) - 1, row[eps1]);
    worst = std::max(worst, std::abs(row[sigma1] - expected) / expected);
  }
  return worst;
}

// Of a drained triaxial run: the largest relative error of q, and the largest error of eps_v relative to
// the largest |eps_v| of the reference (eps_v passes through zero for a dense sample, where a relative
// error means nothing), over every step.
struct TriaxialErrors {
  double q = 0, eps_v = 0;
};
inline TriaxialErrors triaxial_errors(const Csv& c, const Reference& ref) {
  const auto eps1 = c.column("eps1"), q = c.column("q"), eps_v = c.column("eps_v");
  double largest_eps_v = 0;
  for (double v : ref.eps_v) largest_eps_v = std::max(largest_eps_v, std::abs(v));
  TriaxialErrors worst;
  for (const auto& row : c.rows) {
    if (row[eps1] <= 0) continue;
    const double q_ref = ref.at(ref.q, 0, row[eps1]);
    worst.q = std::max(worst.q, std::abs(row[q] - q_ref) / q_ref);
    worst.eps_v = std::max(worst.eps_v, std::abs(row[eps_v] - ref.at(ref.eps_v, 0, row[eps1])) / largest_eps_v);
  }
  return worst;
}

// The oedometer program of the shipped example (10 kPa, e0 = 0.8, to 400, 100 and 800 kPa) run by
// `method` on a 27-point cloud with a slow plate at two strain increments, coarse and coarse / 2: the
// explicit stress update errs at first order, most after a reversal, where the unloading branch is stiff
// (a small strain offset is a large stress error). The bar: the worst sigma1 error over every step below
// 0.5 % at the finer increment, and halving with the step (ratio within 15 % of 2). Under the sanitizers
// both methods run 1.6e-4 and 8e-5 per step (a sixth to an eleventh of the steps), where the first-order
// error is 8 times that at 1e-5: the bar 4 %, measured 3.73 % (SPARC) and 3.43 % (FPM) at 8e-5, ratios
// 1.84.
inline void expect_oedometer_at_first_order(const std::string& method, double coarse_increment) {
  const Reference ref(element::oedometer_test(0.8, 10.0, 1.0,
                                              {element::StressTarget{400}, element::StressTarget{100},
                                               element::StressTarget{800}}));
  const std::string cloud = "--set geometry.spacing=0.034 --set loading.plate_velocity=1e-4 --set output.field_interval=0";
  const auto run = [&](double increment, const std::string& name) {
    return oedometer_error(run_example(method, "oedometer.toml", method + "-oed-" + name,
                                       cloud + " --set time.strain_increment=" + std::to_string(increment)),
                           ref);
  };
  const double coarse = run(coarse_increment, "1"), fine = run(coarse_increment / 2, "2");
  std::printf("%s oedometer: worst sigma1 error %.4f (%g per step), %.4f (%g), ratio %.3f\n", method.c_str(), coarse,
              coarse_increment, fine, coarse_increment / 2, coarse / fine);
  EXPECT_LT(fine, plain_or_sanitize(0.005, 0.04));
  EXPECT_GT(coarse / fine, 1.7);
  EXPECT_LT(coarse / fine, 2.3);
}

// The lubricated triaxial test (the shipped example on 100 points, slow plate) stays homogeneous, so a
// method must follow the drained element test: q within 2 % at every step and eps_v within 2 % of its
// largest magnitude (eps_v passes through zero for the dense sample, where a relative error means
// nothing), up to eps1_max. Under the sanitizers the runs take 100 steps each, 2.5 to 4 times the plain
// increments (kDense, kLoose), and the q error, of first order in the increment and largest in the
// first steps, grows with them: its bar 5 % there (measured up to 3.78 %); eps_v's stays.
struct TriaxialCase {
  double e0, eps1_max, strain_increment;
};
// Dense to the peak (eps1 = 0.04) at 1e-4 per step and loose to eps1 = 0.1 at 2e-4; under the sanitizers
// dense at 4e-4 and loose to eps1 = 0.05 at 5e-4, 100 steps each.
inline constexpr TriaxialCase kDense{0.67, 0.04, plain_or_sanitize(1e-4, 4e-4)};
inline constexpr TriaxialCase kLoose{0.9, plain_or_sanitize(0.1, 0.05), plain_or_sanitize(2e-4, 5e-4)};
inline void expect_drained_triaxial(const std::string& method, const TriaxialCase& tc) {
  const Reference ref(element::triaxial_test(tc.e0, 100.0, tc.eps1_max + 0.001));
  const Csv c = run_example(method, "triaxial.toml", method + "-tri-" + std::to_string(tc.e0),
                            "--set geometry.spacing=0.025 --set loading.plate_velocity=1e-4 --set output.field_interval=0"
                            " --set initial.e0=" + std::to_string(tc.e0) + " --set loading.eps1_max=" +
                                std::to_string(tc.eps1_max) + " --set time.strain_increment=" +
                                std::to_string(tc.strain_increment));
  const auto worst = triaxial_errors(c, ref);
  std::printf("%s triaxial e0 = %.2f to %.2f: worst q error %.4f, eps_v error %.4f of its largest\n", method.c_str(),
              tc.e0, tc.eps1_max, worst.q, worst.eps_v);
  ASSERT_FALSE(c.rows.empty());
  ASSERT_NEAR(c.rows.back()[c.column("eps1")], tc.eps1_max, 1e-9);
  EXPECT_LT(worst.q, plain_or_sanitize(0.02, 0.05));
  EXPECT_LT(worst.eps_v, 0.02);
}

// A run that had to fail: exit 1, one line naming step 1 and containing `why`, no curves.csv that looks
// complete, no NaN in any text output.
inline void expect_clean_failure(const Run& r, const std::filesystem::path& out, const std::string& why) {
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("step 1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(why), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out / "curves.csv"));
  for (const auto& f : std::filesystem::recursive_directory_iterator(out)) {
    const auto ext = f.path().extension();
    if (!f.is_regular_file() || (ext != ".csv" && ext != ".json" && ext != ".pvd")) continue;  // text files
    EXPECT_EQ(slurp(f.path()).find("nan"), std::string::npos) << f.path();
  }
}

}  // namespace mfsoil::test
