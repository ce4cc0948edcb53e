// One SPARC step with the matrix-free Newton ("gmres-ilut": the exact Jacobian as an operator, GMRES
// preconditioned by hypre's ILUT of the compact matrix) gives the velocities of the assembled Jacobian
// and the sparse LU.
#include <gtest/gtest.h>

#include <cstdio>

#include "../general_state.hpp"
#include "material/material.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;

TEST(SparcSolvers, GmresIlutStepGivesTheVelocitiesOfLu) {
  // The triaxial cylinder of the benchmarks, jittered, moving with the homogeneous field: a step that
  // Newton solves from v^n (the general state of the Jacobian tests is not one the step can reach).
  auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
  test_support::moving_with_the_plate(s);
  const auto m = make_material("hostun");
  auto run = [&](const char* kind, scenario::StepReport& report) {
    sparc::SparcSettings settings;
    settings.linear_solver = kind;
    // Above the accuracy GMRES reaches with ILUT on this cloud (tests/solve/test_gmres_amg.cpp).
    settings.linear_tolerance = 1e-8;
    sparc::Sparc scheme(*m, settings);
    return test_support::stepped(s, scheme, 0.1, report);
  };
  scenario::StepReport lu_report, ilut_report;
  const cloud::PointCloud lu = run("lu", lu_report);
  const auto d = test_support::step_difference(lu, run("gmres-ilut", ilut_report));
  std::printf("%zu points: Newton %d / %d iterations (lu / gmres-ilut), %d linear iterations; largest velocity "
              "difference %.2e of the largest velocity, stress %.2e\n",
              lu.size(), lu_report.iterations, ilut_report.iterations, ilut_report.linear_iterations, d.velocity, d.stress);
  // Both Newton runs stop at the same residual target (1e-9 of the stress scale) on the same root. An
  // inexact linear solve (linear_tolerance = 1e-8 relative) changes a Newton step by that fraction of
  // the correction, which the next iteration removes; it does not accumulate. What remains is the
  // distance of two iterates inside the Newton target (measured: 3.4e-9 of the largest velocity); a
  // wrong Jacobian action would give an O(1) difference or no convergence in 3 iterations.
  EXPECT_LT(d.velocity, 1e-6);
  EXPECT_LT(d.stress, 1e-8);
  // Quadratic convergence is kept: the matrix-free Newton takes the iterations of the exact one.
  EXPECT_LE(ilut_report.iterations, lu_report.iterations + 1);
}

}  // namespace
