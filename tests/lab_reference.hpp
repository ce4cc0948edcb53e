// The element test of a lab test's path as the reference of a run on a point cloud, shared by the
// SPARC and FPM tests so that both are measured the same way.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "element/element_test.hpp"
#include "element/lab_tests.hpp"
#include "material/material.hpp"

namespace mfsoil::test {

// The element test, sampled every 1e-6 of axial strain (linear interpolation between samples errs by
// less than 1e-5 relative even on the stiff unloading branch), as (phase, eps1, value) rows.
struct Reference {
  std::vector<int> phase;
  std::vector<double> eps1, sigma1, q, eps_v;
  explicit Reference(const element::LabTest& test) {
    element::IntegrationSettings s;
    s.tolerance = 1e-10;
    s.output_interval = 1e-6;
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
    std::vector<std::pair<double, double>> branch;
    for (std::size_t k = 0; k < eps1.size(); ++k)
      if (phase[k] == p || (k + 1 < eps1.size() && phase[k + 1] == p)) branch.emplace_back(eps1[k], y[k]);
    std::sort(branch.begin(), branch.end());
    const auto it = std::lower_bound(branch.begin(), branch.end(), std::make_pair(e, -1e300));
    const std::size_t k = std::clamp<std::size_t>(static_cast<std::size_t>(it - branch.begin()), 1, branch.size() - 1);
    const double w = (e - branch[k - 1].first) / (branch[k].first - branch[k - 1].first);
    return (1 - w) * branch[k - 1].second + w * branch[k].second;
  }
};

}  // namespace mfsoil::test
