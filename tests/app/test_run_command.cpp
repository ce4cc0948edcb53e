// `mfsoil run` as a user runs it: the files of a run, the ParaView series read back by a real reader,
// restart bit for bit, bad input, and a run that fails. All on clouds of 125 points (seconds in all).
#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "io/output_folder.hpp"

namespace mfsoil {
namespace {

namespace fs = std::filesystem;
using test::files_in;
using test::mfsoil;
using test::read_csv;
using test::replace;
using test::scratch;
using test::slurp;
using test::write_config;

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

// A damaged newest checkpoint (a flipped bit) is reported and the older one beside it used: the run
// still ends bit for bit as the uninterrupted one. A damaged sole checkpoint is refused (exit 2).
TEST(RunCommand, RestartFallsBackOnTheOlderCheckpointWhenTheNewestIsDamaged) {
  const auto dir = scratch("run-damaged");
  const auto config = write_config(dir, kOedometer).string();
  ASSERT_EQ(mfsoil("run " + config + " --quiet --out " + (dir / "whole").string(), dir).exit_code, 0);
  ASSERT_EQ(mfsoil("run " + config + " --quiet --stop-after-steps 10 --out " + (dir / "split").string(), dir).exit_code, 0);
  const fs::path newest = dir / "split" / "checkpoints" / "checkpoint_000000010.bin";
  std::string bytes = slurp(newest);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x08);
  std::ofstream(newest, std::ios::binary | std::ios::trunc) << bytes;
  fs::copy(dir / "split", dir / "sole", fs::copy_options::recursive);
  fs::remove(dir / "sole" / "checkpoints" / "checkpoint_000000007.bin");

  const auto cont = mfsoil("run --quiet --restart " + (dir / "split").string(), dir);
  ASSERT_EQ(cont.exit_code, 0) << cont.err;
  EXPECT_NE(cont.err.find("warning: checkpoint " + newest.string() + ": damaged (checksum"), std::string::npos) << cont.err;
  EXPECT_NE(cont.err.find("continuing from the older " + (dir / "split" / "checkpoints" / "checkpoint_000000007.bin").string()),
            std::string::npos)
      << cont.err;
  EXPECT_NE(slurp(dir / "split" / "summary.json").find("\"restarted_from_step\": 7"), std::string::npos);
  for (const char* f : {"curves.csv", "element.csv", "fields.pvd"})
    EXPECT_TRUE(slurp(dir / "whole" / f) == slurp(dir / "split" / f)) << f << " differs";

  const std::string sole_before = slurp(dir / "sole" / "summary.json");
  const auto refused = mfsoil("run --quiet --restart " + (dir / "sole").string(), dir);
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  EXPECT_NE(refused.err.find("no intact checkpoint"), std::string::npos) << refused.err;
  EXPECT_EQ(slurp(dir / "sole" / "summary.json"), sole_before);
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
  EXPECT_NE(r.err.find("step 9 (from eps1 = 0.4), point "), std::string::npos) << r.err;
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

// Impossible states stop every scheme (exit 1, step and point named, the good rows kept), however the
// scheme got there: strain-controlled unloading into tension, and SPARC, which has no void-ratio guard
// of its own, compressed until its void ratio would pass zero.
class RunImpossibleState : public testing::TestWithParam<std::string> {};

TEST_P(RunImpossibleState, UnloadingIntoTensionStopsTheRunWithTheGoodRows) {
  const auto dir = scratch("run-tension-" + GetParam());
  std::string text = replace(kOedometer, "program = [60, 30]", "program = [\"eps1=0.02\", \"eps1=0.001\"]");
  text = replace(text, "strain_increment = 1e-4", "strain_increment = 1e-3\nmax_step_halvings = 0");
  const auto r = mfsoil("run " + write_config(dir, text).string() + " --quiet --method " + GetParam() + " --out " +
                            (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(", point "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("impossible state after the " + GetParam() + " step: principal stresses"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("tension"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "curves.csv"));
  EXPECT_NE(slurp(dir / "out" / "summary.json").find("\"status\": \"failed\""), std::string::npos);
  const test::Csv csv = read_csv(dir / "out" / "curves.incomplete.csv");
  ASSERT_GT(csv.rows.size(), 25u);  // through the loading (20 steps) and part of the unloading
  for (const auto& row : csv.rows) EXPECT_GT(row[csv.column("sigma1")], 0.0) << row[0];
}

INSTANTIATE_TEST_SUITE_P(Schemes, RunImpossibleState, testing::Values("homogeneous", "sparc", "fpm"));

TEST(RunCommand, SparcStopsBeforeTheVoidRatioPassesZero) {
  const auto dir = scratch("run-sparc-void");
  std::string text = replace(kOedometer, "program = [60, 30]", "program = [\"eps1=0.6\"]");
  text = replace(text, "strain_increment = 1e-4", "strain_increment = 0.05\nmax_step_halvings = 0");
  const auto r = mfsoil("run " + write_config(dir, text).string() + " --quiet --method sparc --out " + (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  // (1 + e0)(1 - eps1) - 1 < 0 from eps1 = 0.444: the 9th step of 0.05.
  EXPECT_NE(r.err.find("step 9 (from eps1 = 0.4), point "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the void ratio e = -0.01 is not positive"), std::string::npos) << r.err;
  const test::Csv csv = read_csv(dir / "out" / "curves.incomplete.csv");
  EXPECT_EQ(csv.rows.size(), 9u);
  for (const auto& row : csv.rows) EXPECT_GT(row[csv.column("e")], 0.0);
}

// Bad input: exit code 2, one line on stderr naming the key (and its line or --set), no run output.
using test::BadRun;  // a replacement in kOedometer, extra arguments, part of the message

class RunBadInput : public testing::TestWithParam<BadRun> {};

TEST_P(RunBadInput, FailsWithOneLineNamingKeyAndLineAndWritesNothing) {
  EXPECT_EQ(test::run_bad_input(GetParam(), kOedometer, "run-bad"), "");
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
        BadRun{"program_negative_stress", "program = [60, 30]", "program = [-100]", "",
               "test.toml:10: key 'loading.program' = [ -100 ]: entry 1 (sigma1 = -100): must be > 0 (kPa)"},
        BadRun{"program_nan", "program = [60, 30]", "program = [60, nan]", "",
               "test.toml:10: key 'loading.program' = [ 60, nan ]: entry 2 (sigma1 = nan): must be > 0 (kPa)"},
        BadRun{"program_negative_strain", "program = [60, 30]", "program = [\"eps1=-0.01\"]", "",
               "entry 1 (eps1 = -0.01): must lie in [0, 0.9)"},
        BadRun{"program_strain_too_large", "", "", "--set 'loading.program=[\"eps1=0.95\"]'",
               "--set loading.program=[\"eps1=0.95\"]: key 'loading.program'"},
        BadRun{"dt_never_advances", "strain_increment = 1e-4", "dt = 1e-300", "",
               "time.dt = 1e-300 moves the plate by 1e-303 m a step (to sigma1 = 60 kPa), which does not change its "
               "position (0.1 m) in floating point"},
        BadRun{"dt_beyond_max_steps", "strain_increment = 1e-4", "dt = 1e-9", "",
               "more than time.max_steps = 1000000"},
        BadRun{"cloud_beyond_the_machine", "", "", "--method sparc --set geometry.spacing=0.0001",
               "of memory (1.003e+09 points, sparc with gmres + gamg) and this machine has"},
        BadRun{"height_beyond_the_cloud", "", "", "--set geometry.height=1e300",
               "geometry.height over geometry.spacing = 0.025 m gives 4e+301 points along the sample"},
        BadRun{"stop_after_negative", "", "", "--stop-after-steps -3", "--stop-after-steps -3: must be a whole number >= 1"},
        BadRun{"phase_negative_strain", "program = [60, 30]", "[[loading.phase]]\neps1 = -0.01", "",
               "test.toml:11: key 'loading.phase[1].eps1' = -0.01: must lie in [0, 0.9)"},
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
        BadRun{"method_unknown", "", "", "--method dem", "--method: dem not in {fpm,homogeneous,sparc}"},
        BadRun{"method_unknown_in_config", "method = \"homogeneous\"", "method = \"dem\"", "",
               "test.toml:2: key 'method' = \"dem\": must be \"fpm\", \"homogeneous\" or \"sparc\""},
        BadRun{"homogeneous_parameters", "[time]", "[homogeneous]\nx = 1\n[time]", "",
               "test.toml:12: key 'homogeneous.x' = 1: the homogeneous scheme has no parameters"},
        BadRun{"neighbours_too_many", "[output]", "[wmls]\nneighbours = 200\n[output]", "",
               "key 'wmls.neighbours' = 200: the cloud has only 125 points"}),
    [](const testing::TestParamInfo<BadRun>& p) { return p.param.name; });

// A config must be a regular file of sane size: a device or a FIFO once read without end or blocked.
TEST(RunCommand, ConfigOnlyFromARegularFile) {
  const auto dir = scratch("run-config-file");
  ASSERT_EQ(mkfifo((dir / "fifo").c_str(), 0600), 0);
  std::ofstream(dir / "large.toml") << std::string(2 << 20, '#');
  for (const auto& [config, why] : std::vector<std::pair<std::string, std::string>>{
           {"/dev/zero", "/dev/zero: not a regular file"},
           {(dir / "fifo").string(), "fifo: not a regular file"},
           {(dir / "large.toml").string(), "large.toml: 2097152 bytes, more than the 1048576 a config file may have"}}) {
    for (const std::string& command : {"run " + config + " --out " + (dir / "out").string(),
                                      "element --config " + config + " --out " + (dir / "out").string()}) {
      const auto r = mfsoil(command, dir, 20);
      EXPECT_EQ(r.exit_code, 2) << command << ": " << r.err;
      EXPECT_NE(r.err.find(why), std::string::npos) << r.err;
      EXPECT_FALSE(fs::exists(dir / "out"));
    }
  }
}

TEST(RunCommand, AllowLargeIsAcceptedAndChangesNothingForASmallRun) {
  const auto dir = scratch("run-allow-large");
  const auto config = write_config(dir, kOedometer).string();
  ASSERT_EQ(mfsoil("run " + config + " --quiet --out " + (dir / "a").string(), dir).exit_code, 0);
  const auto r = mfsoil("run " + config + " --quiet --allow-large --out " + (dir / "b").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(slurp(dir / "a" / "curves.csv") == slurp(dir / "b" / "curves.csv"));
}

#ifndef MFSOIL_SANITIZE  // the sanitizers reserve more address space than any limit would allow
// Under an address-space limit the resource check refuses a cloud that needs more, and with
// --allow-large the run that cannot get its memory says so in one line (never "std::bad_alloc"). The
// limit, 300 MB, leaves room to map PETSc and MPI's libraries (100 MB did not).
TEST(RunCommand, OutOfMemoryIsRefusedOrReportedNeverBadAlloc) {
  const auto dir = scratch("run-memory");
  const auto config = write_config(dir, replace(kOedometer, "spacing = 0.025", "spacing = 0.003")).string();
  const std::string limit = "(ulimit -v 300000; " + std::string(MFSOIL_BIN) + " run " + config + " --quiet --out " +
                            (dir / "out").string();
  auto r = test::shell(limit + ")", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("this machine has"), std::string::npos) << r.err;
  r = test::shell(limit + " --allow-large)", dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("mfsoil: failed: out of memory"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("bad_alloc"), std::string::npos) << r.err;
}
#endif

// PETSc's options of the command line reach the solver as in any PETSc program (here its converged
// reason on stdout), the progress line names the solver the cloud got, and an option that nothing used
// (misspelt) is reported in one line at the end without failing the run. The run's two steps take far
// less than the progress line's second, and its last step gets a line all the same.
TEST(RunCommand, PetscOptionsReachTheSolverAndUnusedOnesAreReported) {
  const auto dir = scratch("run-petsc-options");
  const auto r = mfsoil("run " + write_config(dir, kOedometer).string() + " --method sparc --stop-after-steps 2 --out " +
                            (dir / "out").string() + " -ksp_converged_reason -ksp_monitr",
                        dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Linear solve converged due to CONVERGED_ITS"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("on 125 points"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("linear solver preonly + lu (superlu)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\nstep 2 | phase 1/"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("\nstep 1 |"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("mfsoil: warning: PETSc option not used: -ksp_monitr\n"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("-ksp_converged_reason"), std::string::npos) << r.err;
}

// Between the triaxial test's plates SPARC's step is solved by its centred Krylov solve (prefix newton_),
// which takes only the preconditioner of the system's solve: the options that watch a Krylov solve,
// typed plain, reach it (its converged reason on stdout) and are not reported unused. Before they
// reached only the system's solve, which never ran: nothing was printed and the option was reported.
TEST(RunCommand, PetscOptionsThatWatchASolveReachTheCentredSolve) {
  const auto dir = scratch("run-petsc-watch");
  const std::string text = R"(test = "triaxial"
method = "sparc"
[geometry]
spacing = 0.025
[initial]
e0 = 0.67
[loading]
sigma_c = 100
eps1_max = 0.01
[solver]
preset = "gamg"
)";
  const auto r = mfsoil("run " + write_config(dir, text).string() + " --stop-after-steps 1 --quiet --out " +
                            (dir / "out").string() + " -ksp_converged_reason",
                        dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Linear newton_ solve converged due to CONVERGED_RTOL"), std::string::npos) << r.out;
  EXPECT_EQ(r.err.find("not used"), std::string::npos) << r.err;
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
  // summary.json's barrel: the membrane's 5 layers, straight, so no zig-zag.
  const nlohmann::json barrel = nlohmann::json::parse(slurp(dir / "out" / "summary.json"))["barrel"];
  EXPECT_EQ(barrel["layers"], 5);
  EXPECT_EQ(barrel["zig_zag"], nullptr);
}

}  // namespace
}  // namespace mfsoil

namespace mfsoil {
namespace {

namespace fs = std::filesystem;
using test::mfsoil;
using test::read_csv;
using test::scratch;
using test::slurp;

std::string io_lock_file() { return io::OutputFolder::kLockFile; }

fs::path write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

// The small oedometer above made long (about 670 steps of 1e-5, two seconds), so that a test can
// act while it runs; no fields or checkpoints on the way.
std::string long_oedometer() {
  std::string text = kOedometer;
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"strain_increment = 1e-4", "strain_increment = 1e-5"},
                                 {"field_interval = 5", "field_interval = 0"},
                                 {"checkpoint_interval = 7", "checkpoint_interval = 0"}})
    text = replace(text, from, to);
  return text;
}

// `mfsoil ARGS` started in the background, its output in dir/child.{out,err}.
pid_t spawn(const std::vector<std::string>& args, const fs::path& dir) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int out = open((dir / "child.out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open((dir / "child.err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = open("/dev/null", O_RDONLY);
    dup2(in, 0);
    dup2(out, 1);
    dup2(err, 2);
    std::vector<std::string> all{MFSOIL_BIN};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(MFSOIL_BIN, argv.data());
    _exit(127);
  }
  return pid;
}

int wait_exit_code(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Waits (at most a minute) until summary.json of a run says it is running.
bool wait_until_running(const fs::path& out) {
  for (int k = 0; k < 6000; ++k) {
    if (slurp(out / "summary.json").find("\"status\": \"running\"") != std::string::npos) return true;
    usleep(10000);
  }
  return false;
}

nlohmann::json summary_of(const fs::path& out) { return nlohmann::json::parse(slurp(out / "summary.json")); }

// Two runs in one folder: the second is refused with exit 2, naming the folder and the first's process,
// and writes nothing; the first, sent SIGTERM, ends after its step with a checkpoint and the status
// interrupted (exit 143), and its restart repeats the uninterrupted run bit for bit.
TEST(RunCommand, ASecondRunInTheFolderIsRefusedAndSigtermInterruptsTheFirstCleanly) {
  const auto dir = scratch("run-lock");
  const auto config = write_text(dir / "long.toml", long_oedometer()).string();
  ASSERT_EQ(mfsoil("run " + config + " --quiet --out " + (dir / "whole").string(), dir).exit_code, 0);
  const fs::path out = dir / "split";
  const pid_t first = spawn({"run", config, "--quiet", "--out", out.string()}, dir);
  ASSERT_TRUE(wait_until_running(out)) << slurp(dir / "child.err");
  const auto second = mfsoil("run " + config + " --quiet --out " + out.string(), dir);
  EXPECT_EQ(second.exit_code, 2) << second.err;
  EXPECT_EQ(std::count(second.err.begin(), second.err.end(), '\n'), 1) << second.err;
  EXPECT_NE(second.err.find("--out '" + out.string() + "'"), std::string::npos) << second.err;
  EXPECT_NE(second.err.find(fmt::format("process {} on host", first)), std::string::npos) << second.err;
  const auto restart_meanwhile = mfsoil("run --quiet --restart " + out.string(), dir);
  EXPECT_EQ(restart_meanwhile.exit_code, 2) << restart_meanwhile.err;
  EXPECT_NE(restart_meanwhile.err.find("another mfsoil run"), std::string::npos) << restart_meanwhile.err;

  kill(first, SIGTERM);
  EXPECT_EQ(wait_exit_code(first), 143) << slurp(dir / "child.err");
  const std::string message = slurp(dir / "child.err");
  EXPECT_NE(message.find("interrupted by SIGTERM after step "), std::string::npos) << message;
  const nlohmann::json s = summary_of(out);
  EXPECT_EQ(s["status"], "interrupted");
  const long step = s["steps"];
  EXPECT_GT(step, 0);
  EXPECT_EQ(s["last_checkpoint_step"], step);
  EXPECT_TRUE(fs::exists(out / "checkpoints" / fmt::format("checkpoint_{:09d}.bin", step)));
  EXPECT_EQ(read_csv(out / "curves.incomplete.csv").rows.size(), static_cast<std::size_t>(step) + 1);
  EXPECT_FALSE(fs::exists(out / io_lock_file()));

  const auto cont = mfsoil("run --quiet --restart " + out.string(), dir);
  ASSERT_EQ(cont.exit_code, 0) << cont.err;
  const test::Csv csv = read_csv(dir / "whole" / "curves.csv");
  const std::string last = fmt::format("checkpoints/checkpoint_{:09d}.bin", csv.rows.size() - 1);
  for (const std::string f : {"curves.csv", "element.csv", "fields.pvd", "fields_000001.vtu", last.c_str()})
    EXPECT_TRUE(slurp(dir / "whole" / f) == slurp(out / f)) << f << " differs";
}

// A lock file left by a process that was killed (no flock held on it any more) is taken over; the run
// removes it at its end.
TEST(RunCommand, TheStaleLockOfADeadProcessIsTakenOver) {
  const auto dir = scratch("run-stale-lock");
  fs::create_directories(dir / "out");
  write_text(dir / "out" / io_lock_file(), "999999999 gone\n");
  const auto r = mfsoil("run " + write_text(dir / "t.toml", kOedometer).string() + " --quiet --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / io_lock_file()));
  EXPECT_EQ(summary_of(dir / "out")["status"], "complete");
}

// A held lock (here by the test itself) refuses the run before anything of an earlier run is cleared.
TEST(RunCommand, AHeldFolderIsLeftAsItWas) {
  const auto dir = scratch("run-held");
  fs::create_directories(dir / "out");
  write_text(dir / "out" / "curves.csv", "an earlier run's\n");
  const int fd = open((dir / "out" / io_lock_file()).c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
  ASSERT_EQ(write(fd, "4242 elsewhere\n", 15), 15);
  const auto r = mfsoil("run " + write_text(dir / "t.toml", kOedometer).string() + " --out " + (dir / "out").string(), dir);
  close(fd);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("another mfsoil run (process 4242 on host elsewhere) is writing in this folder"), std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(dir / "out" / "curves.csv"), "an earlier run's\n");
  EXPECT_EQ(test::files_in(dir / "out").size(), 2u);  // the lock file and curves.csv
}

// A bad --out: exit 2, one line naming --out and why, nothing created.
TEST(RunCommand, ABadOutFolderIsNamedAndNothingIsLeft) {
  const auto dir = scratch("run-bad-out");
  const auto config = write_text(dir / "t.toml", kOedometer).string();
  write_text(dir / "file", "x");
  const struct {
    std::string out, expected;
  } cases[] = {{"''", "--out '': give the name of a folder"},
               {(dir / "file").string(), "is a file, not a folder"},
               {(dir / "file" / "sub").string(), "'" + (dir / "file").string() + "' is a file, not a folder"},
               {(dir / "new" / "file" / "x").string(), "'" + (dir / "new" / "file").string() + "' is a file, not a folder"},
               {"/proc/mfsoil-test/out", "cannot create the folder"}};
  write_text((fs::create_directories(dir / "new"), dir / "new" / "file"), "y");
  for (const auto& c : cases) {
    const auto r = mfsoil("run " + config + " --quiet --out " + c.out, dir);
    EXPECT_EQ(r.exit_code, 2) << c.out << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("--out '"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(dir / "file"), "x");
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_FALSE(fs::exists("/proc/mfsoil-test"));
  // A folder the run created is removed again when the config turns out bad after it (the cloud is too
  // small for the neighbours asked).
  const auto r = mfsoil("run " + config + " --quiet --set wmls.neighbours=200 --out " + (dir / "a" / "b").string(), dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_FALSE(fs::exists(dir / "a"));
}

// A write that fails names the system's reason: here the file size limit (ulimit -f, with SIGXFSZ
// ignored so that the write fails with EFBIG instead of killing the process) stops the first checkpoint.
TEST(RunCommand, AFailedWriteNamesTheReason) {
  const auto dir = scratch("run-efbig");
  const auto config = write_text(dir / "t.toml", kOedometer).string();
  const std::string command = "trap '' XFSZ; ulimit -f 16; exec " + std::string(MFSOIL_BIN) + " run " + config +
                              " --quiet --out " + (dir / "out").string() + " 2>" + (dir / "err.txt").string();
  const int status = std::system(("/bin/sh -c \"" + command + "\"").c_str());
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 1);
  const std::string err = slurp(dir / "err.txt");
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find("File too large"), std::string::npos) << err;
  EXPECT_EQ(summary_of(dir / "out")["status"], "failed");
}

// summary.json is JSON that reads back: the config text exactly as given (quotes, backslashes, new
// lines), the new measures, no warnings on a homogeneous sample (its two volume strains agree).
TEST(RunCommand, TheSummaryReadsBackAsJson) {
  const auto dir = scratch("run-json");
  const std::string text = "# a \"quoted\" comment with a \\ backslash\n" + kOedometer;
  const auto r = mfsoil("run " + write_text(dir / "t.toml", text).string() + " --quiet --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = summary_of(dir / "out");
  EXPECT_EQ(s["status"], "complete");
  EXPECT_EQ(s["config_text"], text);
  EXPECT_EQ(s["restarted_from_step"], nullptr);
  EXPECT_TRUE(s["warnings"].empty());
  const test::Csv csv = read_csv(dir / "out" / "curves.csv");
  EXPECT_EQ(s["final"]["eps_v_geometry"].get<double>(), csv.rows.back()[csv.column("eps_v_geometry")]);
  EXPECT_EQ(s["configuration"]["geometry"]["spacing"], 0.025);
  EXPECT_FALSE(s.contains("barrel"));  // the oedometer's walls do not barrel
}

}  // namespace
}  // namespace mfsoil
