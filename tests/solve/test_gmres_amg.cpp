// The GMRES solvers with hypre's preconditioners on the systems the schemes give them, against the
// sparse LU: a SPARC Jacobian (given as an operator, preconditioned by the compact matrix) and FPM's
// velocity-pressure system, both on a jittered cloud in a general state and in the unknowns of the
// condition directions (Q), as the schemes call them. On these systems ILUT converges where BoomerAMG
// and ILU(0) do not (docs/benchmarks.md), so "gmres-ilut" is the one checked against LU; BoomerAMG is
// checked on the compact matrix of a regular cloud, where it converges.
#include <gtest/gtest.h>

#include <Eigen/SparseLU>

#include <cstdio>
#include <stdexcept>
#include <vector>

#include "fpm/fpm.hpp"
#include "../general_state.hpp"
#include "material/material.hpp"
#include "scenario/point_conditions.hpp"
#include "solve/gmres.hpp"
#include "solve/linear_solver.hpp"
#include "sparc/sparc.hpp"

namespace {

using namespace mfsoil;

// Above the floor that GMRES with these preconditioners reaches on the jittered cloud (1.5e-10 SPARC,
// 6e-10 FPM: rounding in the application of a preconditioner far from A^{-1}, docs/benchmarks.md).
constexpr double kTolerance = 1e-9;

Eigen::VectorXd lu_solve(const solve::SparseMatrix& a, const Eigen::VectorXd& b) {
  Eigen::SparseLU<solve::SparseMatrix, Eigen::COLAMDOrdering<int>> lu;
  lu.compute(a);
  EXPECT_EQ(lu.info(), Eigen::Success);
  return lu.solve(b);
}

// The LU solution x* and the iterative x differ by at most cond(A) |A x - b| / |b| relative, but the
// 2-norm condition numbers here (6.5e9 SPARC, 8e11 FPM, by a dense SVD) measure the scaling of the
// unknowns (m/s against kPa) more than the error: the measured differences are 3e-8 (SPARC), 2e-7 (FPM)
// and 2e-6 (the compact matrix). A wrong solution differs by O(1): 1e-5 separates the two.
constexpr double kAgreement = 1e-5;

TEST(GmresIlut, SolvesASparcJacobianGivenAsAnOperator) {
  auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
  const auto material = make_material("hostun");
  sparc::SparcSettings settings;
  Eigen::VectorXd v(3 * static_cast<Eigen::Index>(s.cloud.size()));
  for (std::size_t i = 0; i < s.cloud.size(); ++i) v.segment<3>(3 * static_cast<Eigen::Index>(i)) = s.cloud.velocity[i];
  const auto sys = sparc::step_system(*material, settings, s.cloud, s.ops, s.bc, 0.5, v);
  const Eigen::VectorXd b = -sys.residual;
  const Eigen::VectorXd reference = lu_solve(sys.jacobian, b);

  auto solver = solve::make_linear_solver("gmres-ilut", kTolerance, 3000, {.unknowns_per_point = 3});
  ASSERT_TRUE(solver->matrix_free());
  const solve::SparseMatrix& q = sys.rotation;
  Eigen::VectorXd x;
  const solve::LinearOperator jq = [&](const Eigen::VectorXd& u, Eigen::VectorXd& y) { sys.action(q * u, y); };
  Eigen::VectorXd u = Eigen::VectorXd::Zero(b.size());
  const solve::SolveReport report = solver->solve_operator(jq, b, u, sys.compact * q);
  const Eigen::VectorXd dv = q * u;
  std::printf("%zu points: %d iterations, relative residual %.2e, difference to LU %.2e\n", s.cloud.size(),
              report.iterations, report.relative_residual, (dv - reference).norm() / reference.norm());
  ASSERT_TRUE(report.ok) << report.message;
  EXPECT_GT(report.iterations, 0);
  // The residual with the assembled Jacobian, independent of the solver's own bookkeeping.
  EXPECT_LE((sys.jacobian * dv - b).norm(), 1.0001 * kTolerance * b.norm());
  EXPECT_LE((dv - reference).norm(), kAgreement * reference.norm());
}

TEST(GmresIlut, SolvesAnFpmSystem) {
  auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
  const auto material = make_material("hostun");
  const fpm::FpmSettings settings;
  const auto sys = fpm::step_system(*material, settings, s.cloud, s.ops, s.bc, 0.5);
  const Eigen::VectorXd reference = lu_solve(sys.matrix, sys.rhs);

  auto solver = solve::make_linear_solver("gmres-ilut", kTolerance, 3000, {.unknowns_per_point = 4});
  const solve::SparseMatrix aq = sys.matrix * sys.rotation;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(sys.rhs.size());
  const solve::SolveReport report = solver->solve(aq, sys.rhs, u);
  const Eigen::VectorXd x = sys.rotation * u;
  std::printf("%zu points: %d iterations, relative residual %.2e, difference to LU %.2e\n", s.cloud.size(),
              report.iterations, report.relative_residual, (x - reference).norm() / reference.norm());
  ASSERT_TRUE(report.ok) << report.message;
  EXPECT_LE((sys.matrix * x - sys.rhs).norm(), 1.0001 * kTolerance * sys.rhs.norm());
  EXPECT_LE((x - reference).norm(), kAgreement * reference.norm());
}

// The compact matrix of SPARC on the regular cylinder (no jitter, at rest in an isotropic state): the one
// system here on which BoomerAMG (three unknowns per point, the unknown-based approach) converges.
TEST(GmresAmg, SolvesTheCompactSparcMatrixOfARegularCloud) {
  const auto s = test_support::regular_state(0.0125);
  const auto material = make_material("hostun");
  Eigen::VectorXd v(3 * static_cast<Eigen::Index>(s.cloud.size()));
  for (std::size_t i = 0; i < s.cloud.size(); ++i) v.segment<3>(3 * static_cast<Eigen::Index>(i)) = s.cloud.velocity[i];
  const auto sys = sparc::step_system(*material, sparc::SparcSettings{}, s.cloud, s.ops, s.bc, 0.1, v);
  const solve::SparseMatrix a = sys.compact * sys.rotation;
  const Eigen::VectorXd b = -sys.residual;
  const Eigen::VectorXd reference = lu_solve(a, b);
  // BoomerAMG reaches 1e-10 on this matrix (the floor of the jittered systems does not arise).
  const double tolerance = 1e-10;
  auto solver = solve::make_linear_solver("gmres-amg", tolerance, 3000, {.unknowns_per_point = 3});
  Eigen::VectorXd u = Eigen::VectorXd::Zero(b.size());
  const solve::SolveReport report = solver->solve(a, b, u);
  std::printf("%zu points: %d iterations, relative residual %.2e, difference to LU %.2e\n", s.cloud.size(),
              report.iterations, report.relative_residual, (u - reference).norm() / reference.norm());
  ASSERT_TRUE(report.ok) << report.message;
  EXPECT_LE((a * u - b).norm(), 1.0001 * tolerance * b.norm());
  EXPECT_LE((u - reference).norm(), kAgreement * reference.norm());
}

// SPARC's Newton system on the regular cloud, J given as an operator and preconditioned from the
// compact matrix: one V-cycle leaves GMRES many iterations; the inner solve of the compact matrix with
// the rigid-body modes deflated (what sparc::Sparc sets up for "gmres-amg") leaves a few, because the
// compact matrix solved exactly is close to J (docs/benchmarks.md: 4-5 iterations with its LU).
TEST(GmresAmg, InnerSolvesWithDeflationLeaveFewOuterIterations) {
  const auto s = test_support::regular_state(0.0125);
  const auto material = make_material("hostun");
  Eigen::VectorXd v(3 * static_cast<Eigen::Index>(s.cloud.size()));
  std::vector<scenario::PointConditions> conditions;
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    conditions.push_back(scenario::point_conditions(s.cloud, i, s.bc));
    v.segment<3>(3 * static_cast<Eigen::Index>(i)) = scenario::with_prescribed_velocity(s.cloud.velocity[i], conditions.back());
  }
  const auto sys = sparc::step_system(*material, sparc::SparcSettings{}, s.cloud, s.ops, s.bc, 0.1, v);
  const solve::SparseMatrix& q = sys.rotation;
  const solve::LinearOperator jq = [&](const Eigen::VectorXd& u, Eigen::VectorXd& y) { sys.action(q * u, y); };
  const Eigen::VectorXd b = -sys.residual;
  const double tolerance = 1e-8;
  auto solve_with = [&](double inner_tolerance, bool deflate) {
    auto solver = solve::make_linear_solver("gmres-amg", tolerance, 3000,
                                            {.unknowns_per_point = 3, .inner_tolerance = inner_tolerance});
    if (deflate) solver->set_near_null_space(scenario::rigid_body_modes(s.cloud, conditions));
    Eigen::VectorXd u = Eigen::VectorXd::Zero(b.size());
    const solve::SolveReport report = solver->solve_operator(jq, b, u, sys.compact * q);
    Eigen::VectorXd ju;
    jq(u, ju);
    std::printf("%zu points, inner tolerance %g, deflation %d: %d outer, %d inner iterations, residual %.2e\n",
                s.cloud.size(), inner_tolerance, static_cast<int>(deflate), report.iterations,
                report.inner_iterations, (ju - b).norm() / b.norm());
    EXPECT_TRUE(report.ok) << report.message;
    EXPECT_LE((ju - b).norm(), 1.0001 * tolerance * b.norm());
    return report;
  };
  const solve::SolveReport cycle = solve_with(0.0, false);
  const solve::SolveReport inner = solve_with(1e-6, true);
  EXPECT_EQ(cycle.inner_iterations, 0);
  EXPECT_LE(inner.iterations, 10);
  EXPECT_GT(cycle.iterations, 3 * inner.iterations);
}

// On a jittered cloud the V-cycle does not work (the membrane rows lose their diagonal,
// docs/benchmarks.md): the first inner solve shows it, and the solve stops there with a message that
// names the remedy, instead of thousands of V-cycles.
TEST(GmresAmg, StopsAtTheFirstInnerSolveThatFails) {
  auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
  test_support::moving_with_the_plate(s);
  const auto material = make_material("hostun");
  Eigen::VectorXd v(3 * static_cast<Eigen::Index>(s.cloud.size()));
  for (std::size_t i = 0; i < s.cloud.size(); ++i) v.segment<3>(3 * static_cast<Eigen::Index>(i)) = s.cloud.velocity[i];
  const auto sys = sparc::step_system(*material, sparc::SparcSettings{}, s.cloud, s.ops, s.bc, 0.1, v);
  const solve::SparseMatrix& q = sys.rotation;
  const solve::LinearOperator jq = [&](const Eigen::VectorXd& u, Eigen::VectorXd& y) { sys.action(q * u, y); };
  auto solver = solve::make_linear_solver("gmres-amg", 1e-8, 3000, {.unknowns_per_point = 3, .inner_tolerance = 1e-6});
  Eigen::VectorXd u = Eigen::VectorXd::Zero(v.size());
  solve::SolveReport report;
  EXPECT_NO_THROW(report = solver->solve_operator(jq, -sys.residual, u, sys.compact * q));
  std::printf("%s (%d outer, %d inner iterations)\n", report.message.c_str(), report.iterations, report.inner_iterations);
  EXPECT_FALSE(report.ok);
  EXPECT_LE(report.iterations, 3);
  EXPECT_NE(report.message.find("gmres-ilut"), std::string::npos) << report.message;
}

// GMRES with a preconditioner that changes from one application to the next (here: a number of
// Jacobi sweeps that grows) converges to the true residual only when flexible.
TEST(Gmres, FlexibleAcceptsAPreconditionerThatChanges) {
  const int n = 200;
  solve::SparseMatrix a(n, n);
  std::vector<Eigen::Triplet<double, int>> entries;
  for (int i = 0; i < n; ++i) {
    entries.emplace_back(i, i, 4.0 + 0.01 * i);
    if (i > 0) entries.emplace_back(i, i - 1, -1.0);
    if (i + 1 < n) entries.emplace_back(i, i + 1, -1.5);
  }
  a.setFromTriplets(entries.begin(), entries.end());
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, 1.0, 2.0);
  const solve::LinearOperator op = [&](const Eigen::VectorXd& x, Eigen::VectorXd& y) { y = a * x; };
  int applications = 0;
  const solve::LinearOperator jacobi = [&](const Eigen::VectorXd& y, Eigen::VectorXd& z) {
    z = Eigen::VectorXd::Zero(n);
    for (int sweep = 0; sweep <= applications % 4; ++sweep) z += (y - a * z).cwiseQuotient(a.diagonal());
    ++applications;
  };
  for (const bool flexible : {false, true}) {
    applications = 0;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    const solve::SolveReport report = solve::gmres(op, jacobi, b, x, {1e-10, 200, 50, flexible});
    const double residual = (a * x - b).norm() / b.norm();
    std::printf("flexible %d: %d iterations, reported %.2e, true residual %.2e\n", static_cast<int>(flexible),
                report.iterations, report.relative_residual, residual);
    if (flexible) {
      EXPECT_TRUE(report.ok) << report.message;
      EXPECT_LE(residual, 1.0001e-10);
    } else {
      EXPECT_GT(residual, 1e-3);  // measured 0.57: the plain update x += M(V y) mixes the sweeps
    }
  }
}

TEST(GmresAmg, ReportsRatherThanThrowsWhenItDoesNotConverge) {
  auto s = test_support::general_state(0.025, scenario::Plates::smooth);
  const auto material = make_material("hostun");
  const auto sys = fpm::step_system(*material, fpm::FpmSettings{}, s.cloud, s.ops, s.bc, 0.5);
  auto solver = solve::make_linear_solver("gmres-amg", 1e-14, 2, {.unknowns_per_point = 4});
  Eigen::VectorXd x = Eigen::VectorXd::Zero(sys.rhs.size());
  solve::SolveReport report;
  EXPECT_NO_THROW(report = solver->solve(sys.matrix * sys.rotation, sys.rhs, x));
  EXPECT_FALSE(report.ok);
  EXPECT_EQ(report.iterations, 2);
  EXPECT_NE(report.message.find("did not converge"), std::string::npos) << report.message;
}

TEST(LinearSolverKinds, AnUnknownKindIsNamed) {
  try {
    solve::make_linear_solver("amg-gmres");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'amg-gmres'"), std::string::npos) << e.what();
  }
  for (const auto& kind : solve::linear_solver_kinds()) EXPECT_NO_THROW(solve::make_linear_solver(kind)) << kind;
}

}  // namespace
