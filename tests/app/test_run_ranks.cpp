// `mfsoil run` on two MPI ranks (mpirun -np 2) against the same run on one: the curves within the
// solves' tolerance, one set of outputs, one line of each kind, the same exit on bad input, and a
// checkpoint of one rank continued on two.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../sanitizer_scale.hpp"
#include "cli.hpp"

namespace mfsoil {
namespace {

namespace fs = std::filesystem;
using test::files_in;
using test::mfsoil;
using test::read_csv;
using test::scratch;

// Not under the sanitizers: there each rank of `mpirun -np 2` reports a leak of 32 bytes allocated by a
// plug-in of OpenMPI's that MPI_Finalize unloads before the leak check (an "unknown module", which no
// suppression by library name can match; seen 17 December 2026), and the runs would take 20 to 30
// times longer. The code the ranks run is the plain build's, checked here.
#define SKIP_UNDER_SANITIZERS()                                                                         \
  if (test::kSanitize) GTEST_SKIP() << "mpirun under the sanitizers: a leak of an OpenMPI plug-in unloaded " \
                                       "before the leak check, and 20-30 times slower"

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The program's lines on stderr (mpirun adds its own after a rank's non-zero exit code).
std::vector<std::string> own_lines(const std::string& err) {
  std::vector<std::string> own;
  for (const std::string& line : lines_of(err))
    if (line.rfind("mfsoil: ", 0) == 0) own.push_back(line);
  return own;
}

// `mpirun -np 2 MFSOIL_BIN args`. OpenMPI keeps its session folders in TMPDIR: a private one, so that
// another program's stale folders in /tmp cannot break the start. Root may start ranks only when it
// says so (containers, CI).
test::Run mfsoil_on_two_ranks(const std::string& args, const fs::path& dir) {
  const fs::path tmp = dir / "mpi-tmp";
  fs::create_directories(tmp);
  const std::string root = ::getuid() == 0 ? " --allow-run-as-root" : "";
  const auto r = test::shell(fmt::format("TMPDIR={} timeout 300 mpirun -np 2 --oversubscribe{} {} {}", tmp.string(), root,
                                         MFSOIL_BIN, args),
                             dir);
  fs::remove_all(tmp);
  return r;
}

std::string example(const std::string& name) { return std::string(MFSOIL_SOURCE_DIR) + "/examples/" + name; }


// The files of a run folder, those in checkpoints/ as "checkpoints/<name>".
std::set<std::string> run_files(const fs::path& out) {
  std::set<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(out)) names.insert(fs::relative(e.path(), out).string());
  return names;
}

// q and sigma1 of every row of two runs' curves agree within 1e-6 of the row's sigma1 (q of the
// isotropic start is 1e-13 kPa, rounding; a relative bar on it would mean nothing). Why 1e-6: the two
// runs differ only in the order of the sums of the distributed solves (dot products, the preconditioner's
// and the factorisation's arithmetic), so each step's equations are solved to the same tolerance on
// another path (the rows of the residuals and actions each rank computes of its own are one rank's to
// the bit: the same terms in the same order); measured (relative to each value) 1.3e-12 (gamg), 2e-15 (direct) and 6e-10 (FPM, whose
// Newton solves are Krylov solves to 1e-8) on these cases; with the rows shared out (24 December 2026,
// relative to sigma1) 7.7e-12 (SPARC, gamg), 4.5e-12 (FPM, gamg), 3.3e-10 (FPM, direct), and with each rank building
// its operators and updating its share of the law's states 2.3e-11 (hypoplasticity, gamg). 1e-6 is far above that and far below what a wrong row, owner or
// gather does (a change of the result in the first digits, or a failed step).
void expect_same_curves(const fs::path& one, const fs::path& two) {
  const test::Csv a = read_csv(one), b = read_csv(two);
  ASSERT_EQ(a.header, b.header);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  ASSERT_GE(a.rows.size(), 3U);
  const std::size_t q = a.column("q"), sigma1 = a.column("sigma1"), step = a.column("step");
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    const double scale = std::abs(a.rows[i][sigma1]);
    EXPECT_EQ(a.rows[i][step], b.rows[i][step]);
    EXPECT_NEAR(b.rows[i][sigma1], a.rows[i][sigma1], 1e-6 * scale) << "row " << i;
    EXPECT_NEAR(b.rows[i][q], a.rows[i][q], 1e-6 * scale) << "row " << i;
  }
}

struct RanksCase {
  std::string name;
  std::string args;  // after `run CONFIG`
};
void PrintTo(const RanksCase& c, std::ostream* os) { *os << c.name; }

class RunOnTwoRanks : public testing::TestWithParam<RanksCase> {};

TEST_P(RunOnTwoRanks, GivesTheOneRankCurvesWithOneSetOfOutputsAndOneLineOfEach) {
  SKIP_UNDER_SANITIZERS();
  const RanksCase& c = GetParam();
  const fs::path dir = scratch("ranks-" + c.name);
  const std::string run = "run " + example("triaxial.toml") + " " + c.args;
  const auto one = mfsoil(run + " --out " + (dir / "one").string(), dir);
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const auto two = mfsoil_on_two_ranks(run + " --out " + (dir / "two").string(), dir);
  ASSERT_EQ(two.exit_code, 0) << two.err;

  expect_same_curves(dir / "one" / "curves.incomplete.csv", dir / "two" / "curves.incomplete.csv");
  // One set of outputs: the same files as one rank's, nothing else in the folder around them.
  EXPECT_EQ(run_files(dir / "two"), run_files(dir / "one"));
  std::vector<std::string> around = files_in(dir);
  std::sort(around.begin(), around.end());
  EXPECT_EQ(around, (std::vector<std::string>{"one", "two"}));
  // One line of each: the same line on stdout (up to its folder), one "running" line, and no progress
  // or quality line twice.
  const auto out_one = lines_of(one.out), out_two = lines_of(two.out);
  ASSERT_EQ(out_one.size(), 1U) << one.out;
  ASSERT_EQ(out_two.size(), 1U) << two.out;
  EXPECT_EQ(out_two[0].substr(0, out_two[0].find(';')), out_one[0].substr(0, out_one[0].find(';'))) << two.out;
  std::map<std::string, int> seen;
  int running = 0, progress = 0;
  for (const std::string& line : lines_of(two.err)) {
    running += line.rfind("running ", 0) == 0 ? 1 : 0;
    const bool step_line = line.rfind("step ", 0) == 0 || line.rfind("quality at step ", 0) == 0;
    progress += line.rfind("step ", 0) == 0 ? 1 : 0;
    if (step_line) {
      EXPECT_EQ(++seen[line.substr(0, line.find('|'))], 1) << "twice: " << line << "\n" << two.err;
    }
  }
  EXPECT_EQ(running, 1) << two.err;
  EXPECT_GE(progress, 1) << two.err;
  // The run on two ranks says which solver it shares out.
  const bool gamg = c.name.ends_with("_gamg");
  const bool direct = c.name == "sparc_direct" || c.name == "staggered_direct";
  const std::string solver = gamg ? "gmres + gamg" : direct ? "preonly + lu (mumps)" : "";
  EXPECT_NE(two.err.find("linear solver " + solver), std::string::npos) << two.err;
  fs::remove_all(dir);
}

// The 273-point example (a direct solve, MUMPS on two ranks, every rank computing every row), FPM on it
// (its Newton steps' Krylov solves), and 1045 points (beyond kDirectPoints: GMRES with GAMG, each rank
// computing the rows it owns of the residuals, actions and assembled matrices, SPARC's ranks building
// only the operators those read) with both methods, and with a law that has state variables
// (hypoplasticity's intergranular strain, each rank updating its share of the points). Every run prints
// the progress line of its last step, however short. With the staggered balance (its stress points' state
// computed on each rank for its rows and sent to all: the edges whose first end a rank owns) the direct
// solve and, with hypoplasticity, the iterative one with the law's state at the edges.
INSTANTIATE_TEST_SUITE_P(Cases, RunOnTwoRanks,
                         testing::Values(RanksCase{"sparc_direct", "--stop-after-steps 5"},
                                         RanksCase{"fpm", "--method fpm --stop-after-steps 5"},
                                         RanksCase{"sparc_gamg", "--set geometry.spacing=0.0098 --stop-after-steps 3"},
                                         RanksCase{"fpm_gamg", "--method fpm --set geometry.spacing=0.0098 --stop-after-steps 2"},
                                         RanksCase{"hypoplastic_gamg", "--set material.name=hypoplasticity-hostun "
                                                                       "--set geometry.spacing=0.0098 --stop-after-steps 3"},
                                         RanksCase{"staggered_direct", "--set sparc.balance='\"staggered\"' --stop-after-steps 5"},
                                         RanksCase{"staggered_hypoplastic_gamg",
                                                   "--set sparc.balance='\"staggered\"' --set material.name=hypoplasticity-hostun "
                                                   "--set geometry.spacing=0.0098 --stop-after-steps 3"}),
                         [](const testing::TestParamInfo<RanksCase>& p) { return p.param.name; });

TEST(RunOnTwoRanks, ACheckpointOfOneRankContinuesOnTwo) {
  SKIP_UNDER_SANITIZERS();
  const fs::path dir = scratch("ranks-restart");
  const std::string run = "run " + example("triaxial.toml") + " --quiet";
  ASSERT_EQ(mfsoil(run + " --stop-after-steps 5 --out " + (dir / "whole").string(), dir).exit_code, 0);
  ASSERT_EQ(mfsoil(run + " --stop-after-steps 2 --out " + (dir / "split").string(), dir).exit_code, 0);
  const auto cont = mfsoil_on_two_ranks("run --quiet --stop-after-steps 5 --restart " + (dir / "split").string(), dir);
  ASSERT_EQ(cont.exit_code, 0) << cont.err;
  expect_same_curves(dir / "whole" / "curves.incomplete.csv", dir / "split" / "curves.incomplete.csv");
  // The same outputs, but for the older of the two checkpoints kept (step 2 of the split run).
  std::set<std::string> whole = run_files(dir / "whole"), split = run_files(dir / "split");
  EXPECT_EQ(whole.erase("checkpoints/checkpoint_000000000.bin"), 1U);
  EXPECT_EQ(split.erase("checkpoints/checkpoint_000000002.bin"), 1U);
  EXPECT_EQ(split, whole);
  fs::remove_all(dir);
}

// The law refusing the states of one point in the step, a point whose state only the second rank
// evaluates (the last, on a top plate: beyond the first rank's rows and their stencils' neighbours, each
// rank evaluating the law only where its rows read it; 1045 points, an iterative solve): the first rank
// must learn of the refusal from the second (solve::first_told_of_ranks) to cut the step alike and to
// name the point and the law's reason as one rank does. Without it the first rank would say only that
// Newton reached a state the law cannot take, at no point; before the law's errors were refusals, the
// second rank's MaterialError left the first waiting for it in SNES for ever.
TEST(RunOnTwoRanks, ALawThatRefusesAPointOfTheSecondRankAloneFailsTheStepOnBothAsOnOne) {
  SKIP_UNDER_SANITIZERS();
  const fs::path dir = scratch("ranks-refusal");
  const std::string library = std::string(MFSOIL_UMAT_DIR) + "/libnan_at_c.so";
  const std::string config =
      test::write_config(dir, test::replace(test::slurp(example("triaxial.toml")), "name = \"hostun\"",
                                            "name = \"umat\"\nlibrary = \"" + library +
                                                "\"\nprops = [1045]\nisolation = \"none\""))
          .string();
  const std::string run = "run " + config + " --set geometry.spacing=0.0098 --stop-after-steps 1 --out ";
  const auto one = mfsoil(run + (dir / "one").string(), dir);
  const auto two = mfsoil_on_two_ranks(run + (dir / "two").string(), dir);
  fs::remove(config);
  EXPECT_EQ(one.exit_code, 1) << one.err;
  EXPECT_EQ(two.exit_code, 1) << two.err;
  // The lines of the step's retries and of the failure, up to the run's folder, which differs.
  const auto step_lines = [](const std::string& err) {
    std::vector<std::string> kept;
    for (const std::string& line : lines_of(err))
      if (line.rfind("step ", 0) == 0 || line.rfind("mfsoil: ", 0) == 0) kept.push_back(line.substr(0, line.find("; last good")));
    return kept;
  };
  const std::vector<std::string> expected = step_lines(one.err);
  ASSERT_FALSE(expected.empty()) << one.err;
  EXPECT_NE(expected.back().find("step 1 (from eps1 = 0), point 1044 (top_plate"), std::string::npos) << one.err;
  EXPECT_NE(expected.back().find("reached a state the law cannot take: umat"), std::string::npos) << one.err;
  EXPECT_EQ(step_lines(two.err), expected) << two.err;
  EXPECT_NE(test::slurp(dir / "two" / "summary.json").find("\"status\": \"failed\""), std::string::npos);
  fs::remove_all(dir);
}

// An error the first rank alone meets (the output folder is its own) ends both ranks at once, with one
// line and exit code 2, as on one rank.
TEST(RunOnTwoRanks, BadInputOfTheFirstRankEndsBothWithOneLine) {
  SKIP_UNDER_SANITIZERS();
  const fs::path dir = scratch("ranks-bad");
  std::ofstream(dir / "taken") << "a file, not a folder\n";
  const auto r = mfsoil_on_two_ranks("run " + example("triaxial.toml") + " --out " + (dir / "taken").string(), dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(own_lines(r.err), (std::vector<std::string>{fmt::format("mfsoil: error: --out '{}': is a file, not a folder",
                                                                    (dir / "taken").string())}))
      << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  fs::remove_all(dir);
}

// Only `run` shares its work among ranks: any other command is refused on several, not run twice.
TEST(RunOnTwoRanks, OtherCommandsAreRefused) {
  SKIP_UNDER_SANITIZERS();
  const fs::path dir = scratch("ranks-other");
  const auto r = mfsoil_on_two_ranks("materials", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(own_lines(r.err),
            (std::vector<std::string>{"mfsoil: error: materials: runs on one rank; start it without mpirun (only `run` "
                                      "uses several)"}))
      << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mfsoil
