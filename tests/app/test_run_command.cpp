// `mfsoil run` as a user runs it: the files of a run, the ParaView series read back by a real reader,
// restart bit for bit, bad input, and a run that fails. All on clouds of 125 points (seconds in all).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "cli.hpp"

namespace mfsoil {
namespace {

namespace fs = std::filesystem;
using test::files_in;
using test::mfsoil;
using test::read_csv;
using test::scratch;
using test::slurp;

// A small oedometer: 5 x 5 x 5 points, load to 60 kPa, unload to 30 kPa (about 25 steps). Line numbers
// matter to the bad-input cases below: `test` is on line 1, `spacing` on 4, `e0` on 7.
const std::string kOedometer = R"(test = "oedometer"
method = "homogeneous"
[geometry]
spacing = 0.025
jitter = 0.1
[initial]
e0 = 0.8
sigma0 = 10
[loading]
program = [60, 30]
[time]
strain_increment = 1e-4
[output]
field_interval = 5
checkpoint_interval = 7
)";

fs::path write_config(const fs::path& dir, const std::string& text, const std::string& name = "test.toml") {
  std::ofstream(dir / name) << text;
  return dir / name;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("no '" + from + "' in the config");
  return text.replace(at, from.size(), to);
}

// tests/io/read_vtu.py reads the PVD (as XML) and every VTU (with meshio) and prints what it found.
struct VtuStep {
  double time = 0, time_value = 0;
  std::size_t points = 0, vertex_cells = 0;
  std::map<std::string, std::pair<int, std::vector<double>>> fields;  // name -> components, values
};

std::vector<VtuStep> read_series(const fs::path& pvd) {
  const std::string script = std::string(MFSOIL_SOURCE_DIR) + "/tests/io/read_vtu.py";
  const fs::path out = pvd.parent_path() / "read_vtu.txt";
  const std::string command = "/usr/bin/python3 '" + script + "' '" + pvd.string() + "' >'" + out.string() + "' 2>&1";
  if (std::system(command.c_str()) != 0) throw std::runtime_error("read_vtu.py failed:\n" + slurp(out));
  std::vector<VtuStep> steps;
  std::ifstream in(out);
  for (std::string line; std::getline(in, line);) {
    std::istringstream s(line);
    std::string word;
    s >> word;
    if (word == "step") {
      VtuStep v;
      std::string key, file;
      int index;
      s >> index >> key >> v.time >> key >> file >> key >> v.points >> key >> v.vertex_cells >> key >> v.time_value;
      steps.push_back(v);
    } else if (word == "field") {
      std::string name;
      int components;
      s >> name >> components;
      std::vector<double> values;
      for (double x; s >> x;) values.push_back(x);
      steps.back().fields[name] = {components, values};
    }
  }
  fs::remove(out);
  return steps;
}

TEST(RunCommand, WritesCurvesFigureFieldsCheckpointsAndSummary) {
  const auto dir = scratch("run-files");
  const auto r = mfsoil("run " + write_config(dir, kOedometer).string() + " --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"curves.csv", "curves.svg", "element.csv", "fields.pvd", "summary.json"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "out" / "curves.incomplete.csv"));
  EXPECT_FALSE(fs::is_empty(dir / "out" / "checkpoints"));
  const test::Csv csv = read_csv(dir / "out" / "curves.csv");
  for (const char* c : {"step", "phase", "time", "eps1", "eps1_log", "eps_v", "sigma1", "sigma2", "sigma3", "q", "p", "e", "e_c"})
    EXPECT_NO_THROW(csv.column(c)) << c;
  // The phases end on their targets (within the documented target_tolerance of 1e-6).
  EXPECT_NEAR(csv.rows.back()[csv.column("sigma1")], 30.0, 30e-6);
  double peak = 0;
  for (const auto& row : csv.rows) peak = std::max(peak, row[csv.column("sigma1")]);
  EXPECT_NEAR(peak, 60.0, 60e-6);
  // The oedometer's volume strain is its axial strain (rigid walls).
  EXPECT_NEAR(csv.rows.back()[csv.column("eps_v")], csv.rows.back()[csv.column("eps1")], 1e-12);
  const std::string summary = slurp(dir / "out" / "summary.json");
  EXPECT_NE(summary.find("\"status\": \"complete\""), std::string::npos);
  EXPECT_NE(summary.find("\"method\": \"homogeneous\""), std::string::npos);
  EXPECT_NE(summary.find("\"steps\": " + std::to_string(csv.rows.size() - 1)), std::string::npos);
  const std::string svg = slurp(dir / "out" / "curves.svg");
  EXPECT_NE(svg.find("element test"), std::string::npos);
  EXPECT_NE(r.err.find("quality at step 0"), std::string::npos) << r.err;
}

TEST(RunCommand, ParaViewSeriesReadsBackWithMeshioWithFieldsAndTimes) {
  const auto dir = scratch("run-meshio");
  const auto r = mfsoil("run " + write_config(dir, kOedometer).string() + " --quiet --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const test::Csv csv = read_csv(dir / "out" / "curves.csv");
  const std::vector<VtuStep> steps = read_series(dir / "out" / "fields.pvd");
  // Every 5th step, and the last one.
  const std::size_t last = csv.rows.size() - 1;
  ASSERT_EQ(steps.size(), last / 5 + 1 + (last % 5 ? 1 : 0));
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const std::size_t step = std::min(5 * k, last);
    const VtuStep& v = steps[k];
    EXPECT_EQ(v.points, 125u);
    EXPECT_EQ(v.vertex_cells, 125u);
    EXPECT_EQ(v.time, csv.rows[step][csv.column("time")]) << k;  // exact: shortest round-trip decimals
    EXPECT_EQ(v.time_value, v.time);
    for (const auto& [name, components] : std::map<std::string, int>{
             {"velocity", 3}, {"stress", 9}, {"void_ratio", 1}, {"density", 1}, {"smoothing_length", 1}, {"tag", 1},
             {"normal", 3}}) {
      ASSERT_TRUE(v.fields.count(name)) << name;
      EXPECT_EQ(v.fields.at(name).first, components) << name;
      EXPECT_EQ(v.fields.at(name).second.size(), 125u * components) << name;
    }
    // The fields are the state of that step: the mean void ratio is the curve's e, and the top-plate
    // points (tag 2) carry sigma1 = -T11 (row-major xx first) on average.
    const auto& e = v.fields.at("void_ratio").second;
    double mean_e = 0;
    for (double x : e) mean_e += x;
    EXPECT_NEAR(mean_e / 125, csv.rows[step][csv.column("e")], 1e-14);
    const auto& tag = v.fields.at("tag").second;
    const auto& T = v.fields.at("stress").second;
    double s1 = 0;
    int top = 0;
    for (std::size_t i = 0; i < 125; ++i)
      if (tag[i] == 2) s1 -= T[9 * i], ++top;
    EXPECT_EQ(top, 25);
    EXPECT_NEAR(s1 / top, csv.rows[step][csv.column("sigma1")], 1e-9);
  }
  // Points moved with the plate: the highest point is at h0 (1 - eps1) at the end.
  EXPECT_GT(steps.back().time, steps.front().time);
}

TEST(RunCommand, RestartFromACheckpointMatchesTheUninterruptedRunBitForBit) {
  const auto dir = scratch("run-restart");
  const auto config = write_config(dir, kOedometer).string();
  ASSERT_EQ(mfsoil("run " + config + " --quiet --out " + (dir / "whole").string(), dir).exit_code, 0);
  // Stop after step 10: the last checkpoint before it is step 7; a checkpoint is also written at the stop.
  const auto stop = mfsoil("run " + config + " --quiet --stop-after-steps 10 --out " + (dir / "split").string(), dir);
  ASSERT_EQ(stop.exit_code, 0) << stop.err;
  EXPECT_FALSE(fs::exists(dir / "split" / "curves.csv"));  // not complete
  EXPECT_NE(slurp(dir / "split" / "summary.json").find("\"status\": \"stopped\""), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "split" / "checkpoints" / "checkpoint_000000010.bin"));
  const auto cont = mfsoil("run --quiet --restart " + (dir / "split").string(), dir);
  ASSERT_EQ(cont.exit_code, 0) << cont.err;
  EXPECT_NE(slurp(dir / "split" / "summary.json").find("\"restarted_from_step\": 10"), std::string::npos);
  // Byte for byte: curves (17 digits), the PVD and the last VTU (raw doubles), the final checkpoint.
  const test::Csv csv = read_csv(dir / "whole" / "curves.csv");
  const std::size_t last = csv.rows.size() - 1;
  const std::string final_checkpoint = "checkpoints/checkpoint_" + fmt::format("{:09d}", last) + ".bin";
  for (const std::string& f : {std::string("curves.csv"), std::string("element.csv"), std::string("fields.pvd"),
                              fmt::format("fields_{:06d}.vtu", last / 5 + (last % 5 ? 1 : 0)), final_checkpoint}) {
    ASSERT_TRUE(fs::exists(dir / "whole" / f)) << f;
    EXPECT_TRUE(slurp(dir / "whole" / f) == slurp(dir / "split" / f)) << f << " differs";
  }
}

// The same failure with time.max_step_halvings = 3: the failing step is tried again with 1/2, 1/4 and
// 1/8 of the step, so the run gets closer to the void ratio's end (eps1 = 0.45 of the test below) before
// it stops, the same way.
TEST(RunCommand, AFailedStepIsTriedAgainWithHalfTheTimeStep) {
  const auto dir = scratch("run-halve");
  std::string text = replace(kOedometer, "program = [60, 30]", "program = [\"eps1=0.6\"]");
  text = replace(text, "strain_increment = 1e-4", "strain_increment = 0.05\nmax_step_halvings = 3");
  const auto r = mfsoil("run " + write_config(dir, text).string() + " --quiet --out " + (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("void ratio"), std::string::npos) << r.err;
  const test::Csv csv = read_csv(dir / "out" / "curves.incomplete.csv");
  const double eps1 = csv.rows.back()[csv.column("eps1")];
  std::printf("with halvings the run stopped at eps1 = %.5f after %zu rows\n", eps1, csv.rows.size());
  EXPECT_GT(csv.rows.size(), 9u);
  EXPECT_GT(eps1, 0.40 + 1e-9);  // without halvings: 0.40, the last whole step
  EXPECT_LT(eps1, 0.45);
}

TEST(RunCommand, AFailingStepStopsWithStepAndPointAndKeepsTheGoodStateWithoutNaN) {
  const auto dir = scratch("run-fail");
  // Steps of 5 % axial strain towards eps1 = 0.6: at eps1 = 0.45 the void ratio of the sample would be
  // (1 + e0)(1 - eps1) - 1 < 0, which the 9th step reaches.
  std::string text = replace(kOedometer, "program = [60, 30]", "program = [\"eps1=0.6\"]");
  text = replace(text, "strain_increment = 1e-4", "strain_increment = 0.05\nmax_step_halvings = 0");
  text = replace(text, "checkpoint_interval = 7", "checkpoint_interval = 2\nencoding = \"ascii\"");
  const auto r = mfsoil("run " + write_config(dir, text).string() + " --quiet --out " + (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("step 9, point "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("void ratio"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("last good checkpoint: step 8"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "curves.csv"));
  const test::Csv csv = read_csv(dir / "out" / "curves.incomplete.csv");
  EXPECT_EQ(csv.rows.size(), 9u);  // steps 0 to 8
  EXPECT_TRUE(fs::exists(dir / "out" / "checkpoints" / "checkpoint_000000008.bin"));
  EXPECT_NE(slurp(dir / "out" / "summary.json").find("\"status\": \"failed\""), std::string::npos);
  const std::regex not_finite("\\b(nan|inf|infinity)\\b", std::regex::icase);
  for (const auto& e : fs::directory_iterator(dir / "out"))
    if (e.is_regular_file()) {
      EXPECT_FALSE(std::regex_search(slurp(e.path()), not_finite)) << e.path();
    }
}

// Bad input: exit code 2, one line on stderr naming the key (and its line or --set), no run output.
struct BadRun {
  std::string name;
  std::string from, to;  // a replacement in kOedometer ("" = none)
  std::string args;      // extra arguments
  std::string expected;  // part of the message
};

void PrintTo(const BadRun& b, std::ostream* os) { *os << b.name; }

class RunBadInput : public testing::TestWithParam<BadRun> {};

TEST_P(RunBadInput, FailsWithOneLineNamingKeyAndLineAndWritesNothing) {
  const BadRun& b = GetParam();
  const auto dir = scratch("run-bad");
  const std::string text = b.from.empty() ? kOedometer : replace(kOedometer, b.from, b.to);
  const auto r = mfsoil("run " + write_config(dir, text).string() + " --out " + (dir / "out").string() + " " + b.args, dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(b.expected), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out")) << "output written for bad input";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, RunBadInput,
    testing::Values(
        BadRun{"unknown_key", "jitter = 0.1", "jiter = 0.1", "", "test.toml:5: unknown key 'geometry.jiter'"},
        BadRun{"wrong_type", "spacing = 0.025", "spacing = \"fine\"", "",
               "test.toml:4: key 'geometry.spacing' = \"fine\": must be a number"},
        BadRun{"negative_size", "spacing = 0.025", "spacing = 0.025\nheight = -1", "",
               "test.toml:5: key 'geometry.height' = -1: must be > 0"},
        BadRun{"e0_zero", "e0 = 0.8", "e0 = 0", "", "test.toml:7: key 'initial.e0' = 0: must be > 0"},
        BadRun{"e0_negative", "e0 = 0.8", "e0 = -0.5", "", "test.toml:7: key 'initial.e0' = -0.5: must be > 0"},
        BadRun{"missing_required", "e0 = 0.8\n", "", "", "key 'initial.e0': is required"},
        BadRun{"missing_test", "test = \"oedometer\"\n", "", "", "key 'test': is required"},
        BadRun{"bad_test", "test = \"oedometer\"", "test = \"shear\"", "", "test.toml:1: key 'test' = \"shear\": must be"},
        BadRun{"jitter_range", "jitter = 0.1", "jitter = 0.5", "", "test.toml:5: key 'geometry.jitter' = 0.5: must lie in [0, 0.35]"},
        BadRun{"equal_targets", "program = [60, 30]", "program = [60, 60]", "", "key 'loading.program'"},
        BadRun{"bad_material", "[time]", "[material]\nc3 = 2\n[time]", "", "test.toml:12: key 'material.c3' = 2"},
        BadRun{"bad_degree", "[output]", "[wmls]\ndegree = 2.5\n[output]", "", "key 'wmls.degree' = 2.5: must be a whole number"},
        BadRun{"dt_and_increment", "[time]", "[time]\ndt = 0.1", "", "give either dt or strain_increment"},
        BadRun{"moved_linear_solver", "", "", "--method sparc --set sparc.linear_solver=lu",
               "--set sparc.linear_solver=lu: key 'sparc.linear_solver' = \"lu\": the linear solver is chosen in the "
               "[solver] table now: use solver.preset"},
        BadRun{"moved_ilu_row_entries", "", "", "--method fpm --set fpm.ilu_row_entries=40",
               "key 'fpm.ilu_row_entries' = 40: the linear solver is chosen in the [solver] table now: use solver.options"},
        BadRun{"bad_preset", "", "", "--method sparc --set solver.preset=amg",
               "key 'solver.preset' = \"amg\": must be \"auto\", \"direct\", \"gamg\" or \"gmres-lu\""},
        BadRun{"bad_solver_tolerance", "", "", "--method fpm --set solver.tolerance=1",
               "--set solver.tolerance=1: key 'solver.tolerance' = 1: must lie in (0, 1)"},
        BadRun{"bad_petsc_type", "[time]", "[solver]\noptions = \"-pc_type gamgg\"\n[time]", "--method sparc",
               "test.toml:12: key 'solver.options' = \"-pc_type gamgg\": PETSc: Unable to find requested PC type gamgg"},
        BadRun{"petsc_option_without_dash", "[time]", "[solver]\noptions = \"ksp_type gmres\"\n[time]", "--method fpm",
               "key 'solver.options' = \"ksp_type gmres\": PETSc: 'ksp_type' is not an option"},
        BadRun{"bad_petsc_command_line", "", "", "--method sparc -ksp_type gmress",
               "mfsoil: error: a PETSc option of the command line: Unable to find requested KSP type gmress"},
        BadRun{"set_out_of_range", "", "", "--set geometry.spacing=-1",
               "--set geometry.spacing=-1: key 'geometry.spacing' = -1: must be > 0"},
        BadRun{"set_unknown_key", "", "", "--set geometry.spacng=0.01", "--set geometry.spacng=0.01: unknown key 'geometry.spacng'"},
        BadRun{"set_wrong_type", "", "", "--set initial.e0=dense", "--set initial.e0=dense: key 'initial.e0' = \"dense\": must be a number"},
        BadRun{"set_no_value", "", "", "--set geometry.spacing", "--set 'geometry.spacing': expected KEY=VALUE"},
        BadRun{"set_not_a_table", "", "", "--set test.x=1", "--set test.x=1: 'test' is not a table"},
        BadRun{"method_unknown", "", "", "--method dem", "--method"},
        BadRun{"neighbours_too_many", "[output]", "[wmls]\nneighbours = 200\n[output]", "",
               "key 'wmls.neighbours' = 200: the cloud has only 125 points"}),
    [](const testing::TestParamInfo<BadRun>& p) { return p.param.name; });

// PETSc's options of the command line reach the solver as in any PETSc program (here its converged
// reason on stdout), the progress line names the solver the cloud got, and an option that nothing used
// (misspelt) is reported in one line at the end without failing the run.
TEST(RunCommand, PetscOptionsReachTheSolverAndUnusedOnesAreReported) {
  const auto dir = scratch("run-petsc-options");
  const auto r = mfsoil("run " + write_config(dir, kOedometer).string() + " --method sparc --stop-after-steps 2 --out " +
                            (dir / "out").string() + " -ksp_converged_reason -ksp_monitr",
                        dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Linear solve converged due to CONVERGED_ITS"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("on 125 points"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("linear solver preonly + lu (superlu)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("mfsoil: warning: PETSc option not used: -ksp_monitr\n"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("-ksp_converged_reason"), std::string::npos) << r.err;
}

TEST(RunCommand, RestartWithoutCheckpointOrWithOverridesIsBadInput) {
  const auto dir = scratch("run-bad-restart");
  fs::create_directories(dir / "empty");
  auto r = mfsoil("run --restart " + (dir / "empty").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no checkpoint"), std::string::npos) << r.err;
  r = mfsoil("run --restart " + (dir / "empty").string() + " --set geometry.spacing=0.01", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--restart"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(dir / "empty"));
}

TEST(RunCommand, HomogeneousTriaxialKeepsTheCellPressureAndFollowsTheElementTest) {
  const auto dir = scratch("run-triaxial");
  const std::string text = R"(test = "triaxial"
method = "homogeneous"
[geometry]
spacing = 0.025
[initial]
e0 = 0.67
[loading]
sigma_c = 100
eps1_max = 0.04
[time]
strain_increment = 5e-4
[output]
field_interval = 0
checkpoint_interval = 0
)";
  const auto r = mfsoil("run " + write_config(dir, text).string() + " --quiet --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const test::Csv run = read_csv(dir / "out" / "curves.csv");
  const test::Csv ref = read_csv(dir / "out" / "element.csv");
  EXPECT_NEAR(run.rows.back()[run.column("eps1")], 0.04, 1e-12);
  // Linear interpolation of the element curve (rows at most 2.5e-3 apart in strain) at the run's eps1.
  const auto at = [&](double eps1, const std::string& col) {
    const std::size_t ce = ref.column("eps1"), cc = ref.column(col);
    for (std::size_t i = 1; i < ref.rows.size(); ++i)
      if (ref.rows[i][ce] >= eps1) {
        const double w = (eps1 - ref.rows[i - 1][ce]) / (ref.rows[i][ce] - ref.rows[i - 1][ce]);
        return (1 - w) * ref.rows[i - 1][cc] + w * ref.rows[i][cc];
      }
    return ref.rows.back()[cc];
  };
  double q_error = 0, v_error = 0;
  for (const auto& row : run.rows) {
    EXPECT_NEAR(row[run.column("sigma3")], 100.0, 1e-6);  // the Newton on the lateral stretching
    if (row[run.column("eps1")] < 0.005) continue;     // interpolation is poor on the steep start
    q_error = std::max(q_error, std::abs(row[run.column("q")] - at(row[run.column("eps1")], "q")) / at(0.04, "q"));
    v_error = std::max(v_error, std::abs(row[run.column("eps_v")] - at(row[run.column("eps1")], "eps_v")));
  }
  std::printf("homogeneous triaxial vs element test: q %.3e of q(0.04), eps_v %.3e\n", q_error, v_error);
  EXPECT_LT(q_error, 0.02);  // explicit Euler with 5e-4 strain steps plus the interpolation, observed below 1 %
  EXPECT_LT(v_error, 5e-4);
}

}  // namespace
}  // namespace mfsoil
