// The study behind the [solver] presets (docs/benchmarks.md): Krylov methods and preconditioners on the
// schemes' own first Newton systems of one step on the triaxial cylinder (bench/step_case.hpp), regular
// and jittered, at about 1e3, 1e4 and 1e5 points. SPARC: its exact Jacobian as an operator (J Q, never
// assembled) with the compact matrix (P Q) as the preconditioner's; FPM: its velocity-pressure matrix
// (A Q). Setup and solve are given as multiples of one product with the compact matrix (3 unknowns per
// point, one ring of neighbours: one matrix-vector product of the step's size) measured in the same run.
// One cloud is built per process and kept for all combinations of a --benchmark_filter.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "fpm/fpm.hpp"
#include "material/material.hpp"
#include "scenario/point_conditions.hpp"
#include "solve/linear_solver.hpp"
#include "sparc/sparc.hpp"
#include "step_case.hpp"

namespace {

using namespace mfsoil;

struct Combination {
  const char* name;
  const char* preset;   // of solve::solver_presets()
  const char* options;  // PETSc options after the preset's
  bool near_null_space = true;  // the rigid-body motions given as the near-null space
  // SPARC: solve with the compact matrix P as the operator too, a system SPARC does not solve: it tells
  // the preconditioner's own growth with the cloud from that of the exact Jacobian's composed stencils.
  bool compact_operator = false;
};

// hypre's BoomerAMG with nodal coarsening and the near-null space as interpolation vectors.
constexpr const char* kBoomerAmg =
    "-pc_type hypre -pc_hypre_type boomeramg -pc_hypre_boomeramg_strong_threshold 0.5 "
    "-pc_hypre_boomeramg_nodal_coarsen 1 -pc_hypre_boomeramg_vec_interp_variant 2";

// SPARC: the operator is the matrix-free exact Jacobian, the preconditioner's matrix the compact one.
const std::vector<Combination>& sparc_combinations() {
  static const std::vector<Combination> c{
      {"gmres-lu: GMRES + LU(P)", "gmres-lu", ""},
      {"gamg: GMRES + GAMG, unsmoothed aggregation", "gamg", ""},
      {"GMRES + GAMG, smoothed aggregation", "gamg", "-pc_gamg_agg_nsmooths 1"},
      {"GMRES + GAMG, SOR smoother", "gamg", "-mg_levels_ksp_type richardson -mg_levels_pc_type sor"},
      {"GMRES + GAMG without the near-null space", "gamg", "", false},
      {"BiCGStab + GAMG", "gamg", "-ksp_type bcgs"},
      {"GMRES + ML", "gamg", "-pc_type ml -pc_ml_nullspace user"},
      {"GMRES + BoomerAMG (nodal, interpolation vectors)", "gamg", kBoomerAmg},
      {"GMRES + ILU(0)", "gamg", "-pc_type ilu"},
      {"FGMRES + field split (interior GAMG, boundary LU)", "gamg",
       "-ksp_type fgmres -pc_type fieldsplit -pc_fieldsplit_type multiplicative -fieldsplit_i_ksp_type preonly "
       "-fieldsplit_i_pc_type gamg -fieldsplit_b_ksp_type preonly -fieldsplit_b_pc_type lu "
       "-fieldsplit_b_pc_factor_mat_solver_type superlu"},
      {"GMRES + GAMG, smoothed aggregation, on P itself", "gamg", "-pc_gamg_agg_nsmooths 1", true, true},
  };
  return c;
}

// FPM: the operator is its assembled matrix, which is also the preconditioner's.
const std::vector<Combination>& fpm_combinations() {
  static const std::vector<Combination> c{
      {"direct: LU", "direct", ""},
      {"gamg: GMRES + GAMG, unsmoothed aggregation", "gamg", ""},
      {"GMRES + GAMG, smoothed aggregation", "gamg", "-pc_gamg_agg_nsmooths 1"},
      {"GMRES + BoomerAMG (nodal, interpolation vectors)", "gamg", kBoomerAmg},
      {"GMRES + ILU(0)", "gamg", "-pc_type ilu"},
      {"GMRES + ILU(0), shifted pivots", "gamg", "-pc_type ilu -pc_factor_shift_type nonzero"},
      {"FGMRES + field split (Schur: v GAMG, p Jacobi)", "gamg",
       "-ksp_type fgmres -pc_type fieldsplit -pc_fieldsplit_type schur -pc_fieldsplit_schur_fact_type full "
       "-pc_fieldsplit_schur_precondition selfp -fieldsplit_v_ksp_type preonly -fieldsplit_v_pc_type gamg "
       "-fieldsplit_p_ksp_type preonly -fieldsplit_p_pc_type jacobi"},
      {"FGMRES + field split (multiplicative: v GAMG, p ILU)", "gamg",
       "-ksp_type fgmres -pc_type fieldsplit -pc_fieldsplit_type multiplicative -fieldsplit_v_ksp_type preonly "
       "-fieldsplit_v_pc_type gamg -fieldsplit_p_ksp_type preonly -fieldsplit_p_pc_type ilu"},
  };
  return c;
}

// Times are the process's CPU time (bench::cpu_now): the machine is shared, and the solves run on one thread.
using bench::cpu_now;
using bench::product_seconds;
double seconds(double t0) { return cpu_now() - t0; }

double action_seconds(const solve::LinearOperator& a, Eigen::Index n) {
  const Eigen::VectorXd x = Eigen::VectorXd::Ones(n);
  Eigen::VectorXd y;
  int k = 0;
  const double t0 = cpu_now();
  do {
    a(x, y);
    benchmark::DoNotOptimize(y.data());
    ++k;
  } while (seconds(t0) < 0.2);
  return seconds(t0) / k;
}

enum class Scheme { sparc, fpm };

template <class Settings>
Settings collocated() {
  Settings s;
  s.staggered = false;
  return s;
}

// One step's first linear system of a scheme on one cloud, with what the study measures it by.
struct Study {
  cloud::PointCloud cloud;
  scenario::Discretisation ops;
  scenario::BoundaryConditions bc;
  std::unique_ptr<Material> material = make_material("hostun");
  // Kept: the action refers to it. The collocated balance, whose systems docs/benchmarks.md measured.
  sparc::SparcSettings sparc_settings = collocated<sparc::SparcSettings>();
  sparc::StepSystem sparc;
  solve::SparseMatrix q;    // the rotation into the condition directions
  solve::SparseMatrix a;    // FPM: A Q, the operator; SPARC: P Q, the preconditioner's matrix
  solve::LinearOperator op;  // the operator
  Eigen::VectorXd b;
  Eigen::MatrixXd modes;
  std::vector<solve::Field> fields;  // SPARC: the unknowns of the interior points ("i") and the boundary's ("b")
  double unit = 0.0;       // one product with the compact matrix P, s
  double op_product = 0.0;  // one product with the operator, s

  Study(Scheme scheme, double spacing, double jitter) : cloud(bench::sample(spacing, jitter)), bc(bench::conditions()) {
    ops = bench::discretise(cloud).ops;
    std::vector<scenario::PointConditions> conditions;
    for (std::size_t i = 0; i < cloud.size(); ++i) conditions.push_back(scenario::point_conditions(cloud, i, bc));
    const double dt = 0.1;
    sparc = bench::first_sparc_system(*material, sparc_settings, cloud, ops, bc, dt);
    unit = product_seconds(sparc.compact);
    if (scheme == Scheme::sparc) {
      q = sparc.rotation;
      a = sparc.compact * q;
      op = [this](const Eigen::VectorXd& u, Eigen::VectorXd& y) { sparc.action(q * u, y); };
      b = -sparc.residual;
      modes = scenario::rigid_body_modes(cloud, conditions);
      op_product = action_seconds(op, b.size());
      fields = {{"i", {}}, {"b", {}}};
      for (std::size_t i = 0; i < cloud.size(); ++i) {
        const bool interior = conditions[i].balance == scenario::PointConditions::Balance::momentum && conditions[i].kinematic == 0;
        for (int c = 0; c < 3; ++c) fields[interior ? 0 : 1].indices.push_back(static_cast<int>(3 * i) + c);
      }
    } else {
      sparc = {};
      const fpm::FpmSystem f = fpm::step_system(*material, collocated<fpm::FpmSettings>(), cloud, ops, bc, dt);
      q = f.rotation;
      a = f.matrix * q;
      b = f.rhs;
      op = [this](const Eigen::VectorXd& u, Eigen::VectorXd& y) { y = a * u; };
      const Eigen::MatrixXd rigid = scenario::rigid_body_modes(cloud, conditions, 4);
      modes = Eigen::MatrixXd::Zero(rigid.rows(), 7);
      modes.leftCols<6>() = rigid;
      for (Eigen::Index i = 3; i < modes.rows(); i += 4) modes(i, 6) = 1.0;
      op_product = product_seconds(a);
    }
  }
};

Study& study(Scheme scheme, long spacing, long jitter) {
  static std::unique_ptr<Study> kept;
  static std::tuple<Scheme, long, long> key;
  if (!kept || key != std::tuple{scheme, spacing, jitter}) {
    kept.reset();
    kept = std::make_unique<Study>(scheme, static_cast<double>(spacing) * 1e-4, static_cast<double>(jitter) / 100.0);
    key = {scheme, spacing, jitter};
  }
  return *kept;
}

// range(0): spacing in 0.1 mm (95, 44, 20: 1 140, 9 984, 104 244 points); range(1): jitter in % of the
// spacing; range(2): the combination. Relative residual target 1e-8 (Newton's first system asks about
// that), checked with the true residual.
void run(benchmark::State& state, Scheme scheme) {
  const auto& combinations = scheme == Scheme::sparc ? sparc_combinations() : fpm_combinations();
  const Combination& c = combinations.at(static_cast<std::size_t>(state.range(2)));
  Study& s = study(scheme, state.range(0), state.range(1));
  solve::SolverSettings settings;
  settings.preset = c.preset;
  // At most 600 iterations: where a combination converges it needs far fewer.
  settings.options = std::string("-ksp_max_it 600 ") + c.options;
  settings.tolerance = 1e-12;
  double setup = 0, solve_time = 0, true_residual = 0;
  solve::SolveReport report;
  for (auto _ : state) {
    solve::LinearSolver solver(scheme == Scheme::sparc ? solve::System::velocity : solve::System::velocity_pressure,
                               settings);
    if (c.near_null_space) solver.set_near_null_space(s.modes);
    solver.set_fields(s.fields);
    const solve::LinearOperator compact = [&s](const Eigen::VectorXd& u, Eigen::VectorXd& y) { y = s.a * u; };
    const solve::LinearOperator& op = c.compact_operator ? compact : s.op;
    if (scheme == Scheme::sparc) solver.set_operator(op, s.a);
    else solver.set_matrix(s.a);
    solver.set_tolerance(1e-8);
    solver.set_max_iterations(1000);
    const double t0 = cpu_now();
    const solve::SolveReport set = solver.setup();
    setup = seconds(t0);
    if (!set.ok) {
      state.SkipWithError(set.message.c_str());
      return;
    }
    Eigen::VectorXd x = Eigen::VectorXd::Zero(s.b.size());
    const double t1 = cpu_now();
    report = solver.solve(s.b, x);
    solve_time = seconds(t1);
    Eigen::VectorXd ax;
    op(x, ax);
    true_residual = (ax - s.b).norm() / s.b.norm();
  }
  state.counters["points"] = static_cast<double>(s.cloud.size());
  state.counters["unit_ms"] = 1e3 * s.unit;
  state.counters["op_units"] = c.compact_operator ? 1.0 : s.op_product / s.unit;
  state.counters["setup_units"] = setup / s.unit;
  state.counters["solve_units"] = solve_time / s.unit;
  state.counters["its"] = report.iterations;
  state.counters["units_per_it"] = report.iterations > 0 ? solve_time / s.unit / report.iterations : 0.0;
  state.counters["residual"] = true_residual;
  state.counters["converged"] = report.ok ? 1 : 0;
  state.SetLabel(std::string(c.name) + ": " + report.reason);
}

void BM_SparcSystem(benchmark::State& state) { run(state, Scheme::sparc); }
void BM_FpmSystem(benchmark::State& state) { run(state, Scheme::fpm); }

std::vector<long> indices(std::size_t n) {
  std::vector<long> out;
  for (std::size_t k = 0; k < n; ++k) out.push_back(static_cast<long>(k));
  return out;
}

BENCHMARK(BM_SparcSystem)
    ->ArgsProduct({{95, 44, 20}, {0, 1, 10, 35}, indices(sparc_combinations().size())})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_FpmSystem)
    ->ArgsProduct({{95, 44, 20}, {0, 1, 10, 35}, indices(fpm_combinations().size())})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
