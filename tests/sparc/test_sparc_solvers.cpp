// One SPARC step with the matrix-free Newton (the exact Jacobian as an operator, GMRES preconditioned
// from the compact matrix: by its LU, or by GAMG with the rigid-body motions as its near-null space)
// gives the velocities of the assembled Jacobian and the direct solve.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "../general_state.hpp"
#include "material/material.hpp"
#include "scenario/point_conditions.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;

double largest_velocity(const cloud::PointCloud& c) {
  double v = 0.0;
  for (const Vector3& x : c.velocity) v = std::max(v, x.norm());
  return v;
}

// The rigid velocity that no momentum row of Newton's test can see: target dt / (rho h), with the
// target 1e-9 of the stress scale (sparc::SparcSettings::tolerance) and the largest rho h.
double unresolved_rigid_velocity(const test_support::GeneralState& s, double dt) {
  double rho_h = 0.0;
  for (std::size_t i = 0; i < s.cloud.size(); ++i) rho_h = std::max(rho_h, s.cloud.density[i] * s.cloud.smoothing_length[i]);
  return sparc::SparcSettings{}.tolerance * scenario::stress_scale(s.cloud, s.bc) * dt / rho_h;
}

// One step from s with the direct solve and with the preset `kind` (solver.tolerance 1e-8, the default),
// checked against each other.
// Both Newton runs stop at the same residual target (1e-9 of the stress scale) on the same root, and
// each linear solve is inexact (Newton's forcing: its residual a tenth of that target). The deformation
// is pinned by the target: what differs there is the distance of two iterates inside it (measured
// below 1e-7 of the largest velocity); a wrong Jacobian action would give an
// O(1) difference or no convergence in 3 iterations. The rigid-body motions that only inertia resists
// (lateral translation and rotation about the axis between smooth plates) are not: a rigid velocity w
// changes each momentum row by h rho w / dt only, so any w below target dt / (rho h) passes Newton's test
// (1.7e-3 of the largest velocity here; the forcing's share of it).
scenario::StepReport check_against_lu(const test_support::GeneralState& s, const char* kind, const char* options = "") {
  const auto m = make_material("hostun");
  auto run = [&](const char* preset, scenario::StepReport& report) {
    sparc::SparcSettings settings;
    settings.solver.preset = preset;
    settings.solver.options = options;
    sparc::Sparc scheme(*m, settings);
    return test_support::stepped(s, scheme, 0.1, report);
  };
  scenario::StepReport lu_report, report;
  const cloud::PointCloud lu = run("direct", lu_report);
  const auto d = test_support::step_difference(lu, run(kind, report));
  std::printf("%zu points: Newton %d / %d iterations (direct / %s), %d linear iterations; largest velocity difference "
              "%.2e of the largest velocity (rigid %.2e, deformation %.2e), stress %.2e\n",
              lu.size(), lu_report.iterations, report.iterations, kind, report.linear_iterations, d.velocity, d.rigid,
              d.deformation, d.stress);
  EXPECT_GT(report.linear_iterations, 0);
  EXPECT_LT(d.deformation, 1e-6);
  EXPECT_LT(d.rigid, unresolved_rigid_velocity(s, 0.1) / largest_velocity(lu));
  EXPECT_LT(d.stress, 1e-8);
  // Quadratic convergence is kept: the matrix-free Newton takes the iterations of the exact one.
  EXPECT_LE(report.iterations, lu_report.iterations + 1);
  return report;
}

TEST(SparcSolvers, GmresLuStepGivesTheVelocitiesOfTheDirectSolve) {
  // The triaxial cylinder of the benchmarks, jittered, moving with the homogeneous field: a step that
  // Newton solves from v^n (the general state of the Jacobian tests is not one the step can reach).
  auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
  test_support::moving_with_the_plate(s);
  check_against_lu(s, "gmres-lu");
}

// GAMG converges on the compact matrix of a regular cloud (on a jittered one the membrane rows lose
// their diagonal and it does not, docs/benchmarks.md): the benchmarks' cylinder, unjittered, moving
// with the plate.
TEST(SparcSolvers, GamgStepGivesTheVelocitiesOfTheDirectSolve) {
  const scenario::StepReport gamg = check_against_lu(test_support::regular_state(0.0167), "gamg");
  // A V-cycle per iteration and the preconditioner kept for the step: tens of iterations per Newton
  // step, not hundreds.
  EXPECT_LE(gamg.linear_iterations, 100 * gamg.iterations);
}

// "auto" beyond the direct solve's size on a jittered cloud between smooth plates: GAMG does not carry the
// centred solve there (the membrane rows, above), and the step takes the LU of the same compact matrix
// instead, for good, as the solver's own solves do (solve::LinearSolver::solve).
// The centred solve's iterations are capped at 400 here (the default 3000 costs GAMG's failure a minute):
// the LU's solve needs about 275 a Newton iteration.
TEST(SparcSolvers, AutoFallsBackToTheLuWhereGamgDoesNotCarryTheCentredSolve) {
  auto s = test_support::general_state(0.0125, scenario::Plates::smooth);
  ASSERT_GT(s.cloud.size(), solve::kDirectPoints);
  test_support::moving_with_the_plate(s);
  const char* cap = "-newton_ksp_max_it 400";
  const auto m = make_material("hostun");
  sparc::SparcSettings settings;
  settings.solver.preset = "gamg";
  settings.solver.options = cap;
  sparc::Sparc gamg(*m, settings);
  scenario::StepReport report;
  EXPECT_THROW(test_support::stepped(s, gamg, 0.1, report), scenario::StepFailure);
  check_against_lu(s, "auto", cap);
}

// The compact matrix's preconditioner kept from the step before (solve::PreconditionerReuse): the next
// step, on a state its matrix was not set up for, gets the velocities of a preconditioner set up on its
// own (the bounds of check_against_lu: the two are Newton solves to the same target, each linear solve
// inexact), and takes no longer to set up than a fresh one does.
TEST(SparcSolvers, AGamgPreconditionerKeptFromTheStepBeforeGivesTheVelocitiesOfAFreshOne) {
  const auto m = make_material("hostun");
  sparc::SparcSettings settings;
  settings.solver.preset = "gamg";
  test_support::GeneralState s = test_support::regular_state(0.0167);
  sparc::Sparc kept(*m, settings), fresh(*m, settings);
  scenario::StepReport first, reused, anew;
  test_support::GeneralState next = s;
  next.cloud = test_support::stepped(s, kept, 0.1, first);
  const cloud::PointCloud with_kept = test_support::stepped(next, kept, 0.1, reused);
  const cloud::PointCloud with_fresh = test_support::stepped(next, fresh, 0.1, anew);
  const auto d = test_support::step_difference(with_fresh, with_kept);
  std::printf("kept / fresh: Newton %d / %d, linear %d / %d iterations, setup %.2e / %.2e s; velocity difference "
              "%.2e (rigid %.2e, deformation %.2e), stress %.2e\n",
              reused.iterations, anew.iterations, reused.linear_iterations, anew.linear_iterations,
              reused.seconds["preconditioner setup"], anew.seconds["preconditioner setup"], d.velocity, d.rigid,
              d.deformation, d.stress);
  EXPECT_LT(d.deformation, 1e-6);
  EXPECT_LT(d.rigid, unresolved_rigid_velocity(next, 0.1) / largest_velocity(with_fresh));
  EXPECT_LT(d.stress, 1e-8);
  EXPECT_LE(reused.iterations, anew.iterations + 1);
  // Kept, not set up again: GAMG's set-up takes milliseconds here, applying a kept one microseconds.
  EXPECT_LT(reused.seconds["preconditioner setup"], 0.1 * anew.seconds["preconditioner setup"]);
}

}  // namespace
