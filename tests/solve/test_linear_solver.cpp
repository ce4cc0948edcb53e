// The PETSc solver layer on the systems the schemes give it, against Eigen's sparse LU: FPM's
// velocity-pressure matrix (direct and iterative), SPARC's exact Jacobian given as an operator and
// preconditioned from its compact matrix; and the layer's own contract: options in order, PETSc's
// reasons in the reports, one-line errors for bad settings, options nobody used reported.
#include <gtest/gtest.h>

#include <Eigen/SparseLU>

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "../general_state.hpp"
#include "fpm/fpm.hpp"
#include "material/material.hpp"
#include "scenario/point_conditions.hpp"
#include "solve/linear_solver.hpp"
#include "solve/petsc.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;

Eigen::VectorXd lu_solve(const solve::SparseMatrix& a, const Eigen::VectorXd& b) {
  using Columns = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;  // Eigen's sparse LU wants columns
  Eigen::SparseLU<Columns, Eigen::COLAMDOrdering<int>> lu;
  lu.compute(Columns(a));
  EXPECT_EQ(lu.info(), Eigen::Success);
  return lu.solve(b);
}

solve::SolverSettings settings(const std::string& preset, const std::string& options = "") {
  solve::SolverSettings s;
  s.preset = preset;
  s.options = options;
  s.tolerance = 1e-12;
  return s;
}

// The LU solution x* and an iterative x differ by at most cond(A) |A x - b| / |b| relative, but the
// 2-norm condition numbers here (6.5e9 SPARC, 8e11 FPM, by a dense SVD) measure the scaling of the
// unknowns (m/s against kPa) more than the error: the measured differences are below 1e-7. A wrong
// solution differs by O(1): 1e-5 separates the two.
constexpr double kAgreement = 1e-5;

// SPARC's first Newton system of one step of the benchmarks' state on the regular cylinder.
struct SparcSystem {
  test_support::GeneralState s;
  sparc::StepSystem sys;
  Eigen::MatrixXd modes;
  solve::LinearOperator jq;
  Eigen::VectorXd b;
};
SparcSystem sparc_system(test_support::GeneralState s, double dt) {
  SparcSystem out{std::move(s), {}, {}, {}, {}};
  const auto material = make_material("hostun");
  Eigen::VectorXd v(3 * static_cast<Eigen::Index>(out.s.cloud.size()));
  std::vector<scenario::PointConditions> conditions;
  for (std::size_t i = 0; i < out.s.cloud.size(); ++i) {
    conditions.push_back(scenario::point_conditions(out.s.cloud, i, out.s.bc));
    v.segment<3>(3 * static_cast<Eigen::Index>(i)) = scenario::with_prescribed_velocity(out.s.cloud.velocity[i], conditions.back());
  }
  out.sys = sparc::step_system(*material, sparc::SparcSettings{}, out.s.cloud, out.s.ops, out.s.bc, dt, v);
  out.modes = scenario::rigid_body_modes(out.s.cloud, conditions);
  out.b = -out.sys.residual;
  return out;
}

TEST(LinearSolver, DirectSolveOfAnFpmSystemIsEigensLu) {
  auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
  const auto material = make_material("hostun");
  const auto sys = fpm::step_system(*material, fpm::FpmSettings{}, s.cloud, s.ops, s.bc, 0.5);
  const Eigen::VectorXd reference = lu_solve(sys.matrix, sys.rhs);
  solve::LinearSolver solver(solve::System::velocity_pressure, settings("direct"));
  EXPECT_TRUE(solver.direct(s.cloud.size()));
  EXPECT_EQ(solver.describe(s.cloud.size()), "preonly + lu (superlu)");
  solver.set_matrix(sys.matrix);
  Eigen::VectorXd x;
  const solve::SolveReport report = solver.solve(sys.rhs, x);
  ASSERT_TRUE(report.ok) << report.message;
  EXPECT_EQ(report.reason, "CONVERGED_ITS");
  EXPECT_EQ(report.iterations, 0);
  // Two LUs of the same matrix that pivot differently agree to cond(A) times the rounding (kAgreement),
  // and leave residuals of the same size.
  const double residual = (sys.matrix * x - sys.rhs).norm(), lu_residual = (sys.matrix * reference - sys.rhs).norm();
  std::printf("%zu points: difference to Eigen's LU %.2e, residual %.2e (Eigen's %.2e) of |b|\n", s.cloud.size(),
              (x - reference).norm() / reference.norm(), residual / sys.rhs.norm(), lu_residual / sys.rhs.norm());
  EXPECT_LE((x - reference).norm(), kAgreement * reference.norm());
  EXPECT_LE(residual, 10.0 * lu_residual);
  // The factors are kept: a second right-hand side is solved without a new setup.
  const solve::SolveReport again = solver.solve(2.0 * sys.rhs, x);
  ASSERT_TRUE(again.ok);
  EXPECT_LT(again.setup_seconds, 0.1 * std::max(report.setup_seconds, 1e-3));
  EXPECT_LE((sys.matrix * x - 2.0 * sys.rhs).norm(), 20.0 * lu_residual);
}

// SPARC's Newton system with J given by its action, the compact matrix as the preconditioner's (its LU,
// "gmres-lu", which converges on the jittered general state): the solution of the assembled J. GMRES's
// own residual estimate falls below the true residual here; the solver checks the true one.
TEST(LinearSolver, SolvesASparcJacobianGivenAsAnOperator) {
  SparcSystem p = sparc_system(test_support::general_state(0.0167, scenario::Plates::smooth), 0.5);
  const solve::SparseMatrix& q = p.sys.rotation;
  p.jq = [&](const Eigen::VectorXd& u, Eigen::VectorXd& y) { p.sys.action(q * u, y); };
  const Eigen::VectorXd reference = lu_solve(p.sys.jacobian, p.b);
  solve::LinearSolver solver(solve::System::velocity, settings("gmres-lu"));
  EXPECT_FALSE(solver.direct(p.s.cloud.size()));
  solver.set_near_null_space(p.modes);
  solver.set_operator(p.jq, p.sys.compact * q);
  solver.set_tolerance(1e-9);
  Eigen::VectorXd u;
  const solve::SolveReport report = solver.solve(p.b, u);
  const Eigen::VectorXd dv = q * u;
  std::printf("%zu points: %s, %d iterations, relative residual %.2e, difference to LU %.2e\n", p.s.cloud.size(),
              report.reason.c_str(), report.iterations, report.relative_residual, (dv - reference).norm() / reference.norm());
  ASSERT_TRUE(report.ok) << report.message;
  EXPECT_GT(report.iterations, 0);
  // The true residual, independent of PETSc's bookkeeping: with the action the solver was given, and
  // with the assembled Jacobian, which differs from the action by rounding. On this system that rounding
  // is large (measured 9.5e-10 of |b| for the staggered balance): the rigid motions are resisted by
  // inertia alone, about 1e-7 of the stiffness, so J dv is the difference of terms some 1e7 times |b|
  // and rounds to 1e-16 of those. The assembled residual's bar adds it, computed here for dv.
  Eigen::VectorXd jdv;
  p.sys.action(dv, jdv);
  const double rounding = (p.sys.jacobian * dv - jdv).norm();
  std::printf("true residual %.3g with the action, %.3g with the assembled J, which differ by %.3g of |b|\n",
              (jdv - p.b).norm() / p.b.norm(), (p.sys.jacobian * dv - p.b).norm() / p.b.norm(), rounding / p.b.norm());
  EXPECT_LE((jdv - p.b).norm(), 1.0001e-9 * p.b.norm());
  EXPECT_LE((p.sys.jacobian * dv - p.b).norm(), 1.0001e-9 * p.b.norm() + rounding);
  EXPECT_LE((dv - reference).norm(), kAgreement * reference.norm());
}

// GAMG on the regular cloud's Newton system (J as an operator, the compact matrix for the hierarchy):
// with the rigid-body motions as its near-null space it needs far fewer iterations than without (measured
// 45 and 78), since the rotations are resisted by inertia alone (1e-6 of the stiffness) and aggregation
// builds its coarse space from the constants (the translations) only.
TEST(LinearSolver, GamgWithTheRigidBodyNearNullSpace) {
  SparcSystem p = sparc_system(test_support::regular_state(0.0125), 0.1);
  const solve::SparseMatrix& q = p.sys.rotation;
  p.jq = [&](const Eigen::VectorXd& u, Eigen::VectorXd& y) { p.sys.action(q * u, y); };
  auto solve_with = [&](bool near_null_space) {
    solve::LinearSolver solver(solve::System::velocity, settings("gamg", "-ksp_max_it 400"));
    if (near_null_space) solver.set_near_null_space(p.modes);
    solver.set_operator(p.jq, p.sys.compact * q);
    solver.set_tolerance(1e-8);
    Eigen::VectorXd u;
    const solve::SolveReport report = solver.solve(p.b, u);
    Eigen::VectorXd ju;
    p.jq(u, ju);
    std::printf("%zu points, near-null space %d: %s after %d iterations, residual %.2e\n", p.s.cloud.size(),
                static_cast<int>(near_null_space), report.reason.c_str(), report.iterations, (ju - p.b).norm() / p.b.norm());
    if (report.ok) {
      EXPECT_LE((ju - p.b).norm(), 1.0001e-8 * p.b.norm());
    }
    return report;
  };
  const solve::SolveReport with = solve_with(true);
  const solve::SolveReport without = solve_with(false);
  ASSERT_TRUE(with.ok) << with.message;
  EXPECT_LT(3 * with.iterations, 2 * without.iterations);
}

// On a distorted cloud beyond the direct solve, "gamg" does not converge (the membrane rows' one-sided
// stencils lose their own coefficient); "auto" then falls back to the LU of the compact matrix, which
// does, and keeps it.
TEST(LinearSolver, AutoFallsBackWhereGamgDoesNotConverge) {
  SparcSystem p = sparc_system(test_support::general_state(0.0125, scenario::Plates::smooth), 0.5);
  ASSERT_GT(p.s.cloud.size(), solve::kDirectPoints);
  const solve::SparseMatrix& q = p.sys.rotation;
  p.jq = [&](const Eigen::VectorXd& u, Eigen::VectorXd& y) { p.sys.action(q * u, y); };
  auto solve_with = [&](const char* preset, solve::LinearSolver& solver) {
    solver.set_near_null_space(p.modes);
    solver.set_operator(p.jq, p.sys.compact * q);
    solver.set_tolerance(1e-8);
    solver.set_max_iterations(1500);
    Eigen::VectorXd u;
    const solve::SolveReport report = solver.solve(p.b, u);
    Eigen::VectorXd ju;
    p.jq(u, ju);
    std::printf("%zu points, %s: %s after %d iterations, residual %.2e; %s\n", p.s.cloud.size(), preset,
                report.reason.c_str(), report.iterations, (ju - p.b).norm() / p.b.norm(), report.fallback.c_str());
    if (report.ok) {
      EXPECT_LE((ju - p.b).norm(), 1.01e-8 * p.b.norm());
    }
    return report;
  };
  solve::LinearSolver gamg(solve::System::velocity, settings("gamg"));
  EXPECT_FALSE(solve_with("gamg", gamg).ok);
  solve::LinearSolver automatic(solve::System::velocity, settings("auto"));
  const solve::SolveReport report = solve_with("auto", automatic);
  ASSERT_TRUE(report.ok) << report.message;
  EXPECT_NE(report.fallback.find("gmres + gamg"), std::string::npos) << report.fallback;
  EXPECT_EQ(automatic.describe(p.s.cloud.size()), "gmres + lu (superlu)");
}

// Flexible GMRES accepts a preconditioner that changes from one application to the next (here: a
// number of Jacobi sweeps that grows); plain GMRES then converges to a wrong residual, or not at all.
TEST(LinearSolver, FlexibleKrylovAcceptsAPreconditionerThatChanges) {
  const int n = 200;
  solve::SparseMatrix a(n, n);
  std::vector<Eigen::Triplet<double, int>> entries;
  for (int i = 0; i < n; ++i) {
    entries.emplace_back(i, i, 4.0 + 0.01 * i);
    if (i > 0) entries.emplace_back(i, i - 1, -1.0);
    if (i + 1 < n) entries.emplace_back(i, i + 1, -1.5);
  }
  a.setFromTriplets(entries.begin(), entries.end());
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(4 * 50, 1.0, 2.0);
  const solve::LinearOperator op = [&](const Eigen::VectorXd& x, Eigen::VectorXd& y) { y = a * x; };
  int applications = 0;
  const solve::LinearOperator jacobi = [&](const Eigen::VectorXd& y, Eigen::VectorXd& z) {
    z = Eigen::VectorXd::Zero(n);
    for (int sweep = 0; sweep <= applications % 4; ++sweep) z += (y - a * z).cwiseQuotient(a.diagonal());
    ++applications;
  };
  for (const bool flexible : {false, true}) {
    applications = 0;
    solve::LinearSolver solver(solve::System::velocity_pressure,
                               settings("auto", flexible ? "-newton_ksp_type fgmres -newton_ksp_gmres_restart 50"
                                                         : "-newton_ksp_gmres_restart 50"),
                               solve::Role::newton);
    solver.set_operator(op, jacobi, n);
    solver.set_tolerance(1e-10);
    solver.set_max_iterations(200);
    Eigen::VectorXd x;
    const solve::SolveReport report = solver.solve(b, x);
    const double residual = (a * x - b).norm() / b.norm();
    std::printf("flexible %d: %s, %d iterations, reported %.2e, true residual %.2e\n", static_cast<int>(flexible),
                report.reason.c_str(), report.iterations, report.relative_residual, residual);
    if (flexible) {
      EXPECT_TRUE(report.ok) << report.message;
      EXPECT_LE(residual, 1.0001e-10);
    } else {
      EXPECT_FALSE(report.ok && residual <= 1e-10);
    }
  }
}

TEST(LinearSolver, ReportsPetscsReasonRatherThanThrowing) {
  auto s = test_support::general_state(0.025, scenario::Plates::smooth);
  const auto material = make_material("hostun");
  const auto sys = fpm::step_system(*material, fpm::FpmSettings{}, s.cloud, s.ops, s.bc, 0.5);
  solve::LinearSolver solver(solve::System::velocity_pressure, settings("gamg"));
  solver.set_matrix(sys.matrix * sys.rotation);
  solver.set_tolerance(1e-14);
  solver.set_max_iterations(2);
  Eigen::VectorXd x;
  solve::SolveReport report;
  EXPECT_NO_THROW(report = solver.solve(sys.rhs, x));
  EXPECT_FALSE(report.ok);
  EXPECT_EQ(report.iterations, 2);
  EXPECT_EQ(report.reason, "DIVERGED_ITS");
  EXPECT_NE(report.message.find("DIVERGED_ITS"), std::string::npos) << report.message;
  EXPECT_NE(report.message.find("gmres + gamg"), std::string::npos) << report.message;
}

// A singular matrix: the factorisation fails, the report names PETSc's reason and the solver stays usable.
TEST(LinearSolver, AFailedFactorisationIsReportedWithItsReason) {
  solve::SparseMatrix a(6, 6);
  std::vector<Eigen::Triplet<double, int>> entries;
  for (int i = 0; i < 3; ++i) entries.emplace_back(i, i, 1.0);  // rows 3-5 empty
  a.setFromTriplets(entries.begin(), entries.end());
  solve::LinearSolver solver(solve::System::velocity, settings("direct"));
  solver.set_matrix(a);
  Eigen::VectorXd x;
  const solve::SolveReport report = solver.solve(Eigen::VectorXd::Ones(6), x);
  std::printf("%s\n", report.message.c_str());
  EXPECT_FALSE(report.ok);
  EXPECT_NE(report.message.find("preonly + lu (superlu)"), std::string::npos) << report.message;
  EXPECT_NE(report.message.find("FACTOR_STRUCT_ZEROPIVOT: row 3 of the matrix has no entries"), std::string::npos)
      << report.message;
  solve::SparseMatrix identity(6, 6);
  identity.setIdentity();
  solver.set_matrix(identity);
  const solve::SolveReport fine = solver.solve(Eigen::VectorXd::Ones(6), x);
  EXPECT_TRUE(fine.ok) << fine.message;
  EXPECT_TRUE(x.isApproxToConstant(1.0));
}

// An exception from an operator given by its action reaches the caller through PETSc.
TEST(LinearSolver, AnOperatorsExceptionReachesTheCaller) {
  solve::SparseMatrix identity(6, 6);
  identity.setIdentity();
  solve::LinearSolver solver(solve::System::velocity, settings("gamg"));
  solver.set_operator([](const Eigen::VectorXd&, Eigen::VectorXd&) { throw std::runtime_error("no action"); }, identity);
  Eigen::VectorXd x;
  EXPECT_THROW(solver.solve(Eigen::VectorXd::Ones(6), x), std::runtime_error);
}

// The scenario's options come after the preset's, so they win; the preset "auto" follows the cloud.
TEST(LinearSolver, OptionsOverrideThePresetAndAutoFollowsTheCloud) {
  const solve::LinearSolver gamg(solve::System::velocity, settings("gamg", "-ksp_type bcgs"));
  EXPECT_EQ(gamg.describe(5000), "bcgs + gamg");
  const solve::LinearSolver automatic(solve::System::velocity, settings("auto"));
  EXPECT_TRUE(automatic.direct(solve::kDirectPoints));
  EXPECT_FALSE(automatic.direct(solve::kDirectPoints + 1));
  EXPECT_EQ(automatic.describe(100), "preonly + lu (superlu)");
  EXPECT_NE(automatic.describe(solve::kDirectPoints + 1).find("gamg"), std::string::npos);
}

TEST(LinearSolver, BadSettingsAreNamed) {
  auto message = [](const solve::SolverSettings& s) -> std::string {
    try {
      solve::check_settings(solve::System::velocity_pressure, s);
    } catch (const solve::SettingsError& e) {
      EXPECT_FALSE(e.command_line);
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message(settings("amg")).find("'amg'"), std::string::npos);
  EXPECT_NE(message(settings("gamg", "-pc_type gamgg")).find("gamgg"), std::string::npos);
  EXPECT_NE(message(settings("gamg", "-ksp_gmres_restart many")).find("many"), std::string::npos);
  EXPECT_EQ(message(settings("auto", "-ksp_type bcgs -pc_type fieldsplit")), "");
  EXPECT_EQ(message(settings("direct")), "");
}

// An option of a scenario's text that its solver never read (misspelt) is reported at the end; one
// it read is not.
TEST(LinearSolver, OptionsNobodyUsedAreReported) {
  auto unused = [](const std::string& name) {
    const auto all = solve::unused_petsc_options();
    return std::find(all.begin(), all.end(), name + " (solver.options)") != all.end();
  };
  {
    solve::SparseMatrix identity(6, 6);
    identity.setIdentity();
    solve::LinearSolver solver(solve::System::velocity, settings("gmres-lu", "-ksp_monitr -ksp_gmres_restart 20"));
    solver.set_matrix(identity);
    Eigen::VectorXd x;
    EXPECT_TRUE(solver.solve(Eigen::VectorXd::Ones(6), x).ok);
  }
  EXPECT_TRUE(unused("-ksp_monitr"));
  EXPECT_FALSE(unused("-ksp_gmres_restart"));
}

// A preconditioner kept from step to step (solve::PreconditionerReuse): while the linear iterations per
// Newton iteration stay within kGrowth (1.3) of those of the step that set it up (or, where that took
// one Newton iteration, of the next that took more); set up again beyond, after a failed step (due()
// without accepted()), for another system's size and after discard().
TEST(PreconditionerReuse, KeptWhileItsStepsIterationsHoldSetUpAgainOtherwise) {
  solve::PreconditionerReuse reuse;
  EXPECT_TRUE(reuse.due(30));  // none yet
  reuse.accepted(30, true, 20, 1);  // one Newton iteration: no reference
  EXPECT_FALSE(reuse.due(30));
  reuse.accepted(30, false, 100, 2);  // 50 a Newton iteration: the reference
  EXPECT_FALSE(reuse.due(30));
  reuse.accepted(30, false, 130, 2);  // 65: within 1.3 times
  EXPECT_FALSE(reuse.due(30));
  reuse.accepted(30, false, 132, 2);  // 66: beyond
  EXPECT_TRUE(reuse.due(30));
  reuse.accepted(30, true, 120, 3);  // 40, the new reference
  EXPECT_FALSE(reuse.due(30));
  reuse.accepted(30, false, 150, 3);  // 50: within 1.3 times 40
  EXPECT_TRUE(reuse.due(33));  // another size
  EXPECT_TRUE(reuse.due(30));  // the step before was not accepted
  reuse.accepted(30, true, 100, 2);
  reuse.discard();  // the points changed
  EXPECT_TRUE(reuse.due(30));
}

}  // namespace
