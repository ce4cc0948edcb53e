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

#include "fpm/fpm.hpp"
#include "../general_state.hpp"
#include "material/material.hpp"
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
  auto s = test_support::general_state(0.0167, scenario::Plates::smooth);
  cloud::CylinderSpec spec;
  spec.height = spec.diameter = 0.1;
  spec.spacing = 0.0125;
  spec.smoothing_ratio = 2.2;
  s.cloud = cloud::make_cylinder(spec);
  test_support::moving_with_the_plate(s);
  wmls::StencilBuilder builder(wmls::MonomialBasis(3, 2),
                               {wmls::DifferentialOperator::first(0), wmls::DifferentialOperator::first(1),
                                wmls::DifferentialOperator::first(2)});
  cloud::NeighbourSearch search(s.cloud.position);
  std::vector<double> h = s.cloud.smoothing_length;
  s.ops.stencils = cloud::build_all_stencils(search, s.cloud.position, h, builder);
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
