// One FPM step with an iterative preset (no solve of A itself; GAMG of A, or its LU, preconditions the
// Newton-Krylov corrections from v^n) gives the velocities and stresses of the direct path (first solve,
// defect corrections): both stop at the same residual target on the same root of the step's equations
// with the law's stress.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "../general_state.hpp"
#include "fpm/fpm.hpp"
#include "material/material.hpp"

namespace {

using namespace mfsoil;

void check_against_lu(const test_support::GeneralState& s, const char* kind) {
  const auto m = make_material("hostun");
  auto run = [&](const char* preset, scenario::StepReport& report) {
    fpm::FpmSettings settings;
    settings.solver.preset = preset;
    // The lubricated plates leave the lateral translations and the rotation about the axis held only by
    // inertia (rho h / dt = 0.27 kPa s/m): at the default target (2e-7 kPa) two converged steps may
    // differ in them by 1e-6 m/s, 1 % of the largest velocity. 1e-12 of the stress scale pins them.
    settings.tolerance = 1e-12;
    fpm::Fpm scheme(*m, settings);
    return test_support::stepped(s, scheme, 0.1, report);
  };
  scenario::StepReport lu_report, report;
  const cloud::PointCloud lu = run("direct", lu_report);
  const auto d = test_support::step_difference(lu, run(kind, report));
  std::printf("%zu points: direct %d solves, %s %d Newton steps with %d GMRES iterations; largest velocity "
              "difference %.2e of the largest velocity, stress %.2e\n",
              lu.size(), lu_report.iterations, kind, report.iterations, report.linear_iterations, d.velocity, d.stress);
  EXPECT_GT(report.iterations, 0);
  EXPECT_GT(report.linear_iterations, 0);
  // Two iterates inside the residual target of the same root (measured 5e-9 and 3e-13); a wrong
  // preconditioned Newton would not converge, or to another state by O(1). Bars as SPARC's solver test.
  EXPECT_LT(d.velocity, 1e-6);
  EXPECT_LT(d.stress, 1e-8);
}

TEST(FpmSolvers, GmresLuStepGivesTheVelocitiesOfTheDirectSolve) {
  // The triaxial cylinder of the benchmarks, jittered, moving with the homogeneous field of the plate.
  auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
  test_support::moving_with_the_plate(s);
  check_against_lu(s, "gmres-lu");
}

TEST(FpmSolvers, GamgStepGivesTheVelocitiesOfTheDirectSolve) {
  check_against_lu(test_support::regular_state(0.0167), "gamg");
}

}  // namespace
