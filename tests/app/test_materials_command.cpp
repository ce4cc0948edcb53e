// The laws from the command line: `mfsoil materials`, the UMAT options of `mfsoil element` and the
// [material] of `mfsoil run` with a UMAT, hypoplasticity's state variables in a run and its restart,
// the element-test paths (cyclic, simple shear, mixed, envelopes), and every bad input of a UMAT: one
// line naming the library, the point and the step, the right exit code, no result file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "cli.hpp"

namespace mfsoil {
namespace {

namespace fs = std::filesystem;
using test::files_in;
using test::mfsoil;
using test::read_csv;
using test::scratch;
using test::slurp;

std::string library(const std::string& name) { return std::string(MFSOIL_UMAT_DIR) + "/lib" + name + ".so"; }
const std::string kBarodesyProps = "--umat-props=-1.7637,-1.0249,0.5517,-1174,-4175,2218,0.8703";

int lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }
bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(MaterialsCommand, ListsTheThreeBuiltInLawsAndTheUmatWithTheirParameters) {
  const auto dir = scratch("materials");
  const auto r = mfsoil("materials", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* part : {"barodesy\n", "hypoplasticity\n", "linear-elastic\n", "umat\n", "preset hostun:",
                           "preset hypoplasticity-hostun:", "h_s", "kPa", "required", "intergranular_strain",
                           "void_ratio_statev", "state variables:"})
    EXPECT_TRUE(contains(r.out, part)) << part;
}

TEST(UmatElement, TheBarodesyUmatAgreesWithTheBuiltInLawOnTheCommandLine) {
  const auto dir = scratch("umat-element");
  const auto u = mfsoil("element triaxial --e0 0.7 --eps1-max 0.1 --material umat --umat-library " +
                            library("barodesy_f") + " --umat-name BARODESY " + kBarodesyProps +
                            " --umat-statev 0 --umat-void-ratio 1 --out " + (dir / "u.csv").string(),
                        dir);
  ASSERT_EQ(u.exit_code, 0) << u.err;
  ASSERT_EQ(mfsoil("element triaxial --e0 0.7 --eps1-max 0.1 --out " + (dir / "b.csv").string(), dir).exit_code, 0);
  const test::Csv a = read_csv(dir / "u.csv"), b = read_csv(dir / "b.csv");
  for (const char* c : {"e", "stran_11", "stran_23", "dfgrd_11", "dfgrd_33"}) EXPECT_NO_THROW(a.column(c)) << c;
  EXPECT_THROW(a.column("statev_1"), std::runtime_error);  // STATEV(1) is the void ratio, in column e
  const double qa = a.rows.back()[a.column("q")], qb = b.rows.back()[b.column("q")];
  EXPECT_NEAR(qa, qb, 1e-4 * qb);
  EXPECT_NEAR(a.rows.back()[a.column("e")], b.rows.back()[b.column("e")], 1e-6);
  EXPECT_NEAR(a.rows.back()[a.column("dfgrd_11")], 0.9, 1e-12);  // F11 = h/h0 at eps1 = 0.1
}

// Bad input of a UMAT: exit 2, one line naming what, no file.
struct Bad {
  std::string args, expected;
};
void PrintTo(const Bad& b, std::ostream* os) { *os << b.args; }
class UmatBadInput : public testing::TestWithParam<Bad> {};

TEST_P(UmatBadInput, OneLineExitTwoNoFile) {
  const auto dir = scratch("umat-bad");
  std::ofstream(dir / "libtext.so") << "text\n";
  std::string args = GetParam().args;
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"OUT", (dir / "r.csv").string()}, {"TEXT", (dir / "libtext.so").string()}, {"DIR", MFSOIL_UMAT_DIR}}) {
    for (auto at = args.find(from); at != std::string::npos; at = args.find(from)) args.replace(at, from.size(), to);
  }
  std::string expected = GetParam().expected;
  for (auto at = expected.find("DIR"); at != std::string::npos; at = expected.find("DIR")) expected.replace(at, 3, MFSOIL_UMAT_DIR);
  const auto r = mfsoil(args, dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, expected)) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  const auto left = files_in(dir);
  EXPECT_EQ(left, std::vector<std::string>{"libtext.so"});
}

INSTANTIATE_TEST_SUITE_P(
    Cli, UmatBadInput,
    testing::Values(
        Bad{"element oedometer --e0 0.8 --program 100 --material umat --umat-library DIR/libnone.so --out OUT",
            "--umat-library: umat 'DIR/libnone.so' (UMAT): the library 'DIR/libnone.so' does not exist"},
        Bad{"element oedometer --e0 0.8 --program 100 --material umat --umat-library TEXT --out OUT", "cannot be loaded"},
        Bad{"element oedometer --e0 0.8 --program 100 --material umat --umat-library DIR/libno_umat_c.so --out OUT",
            "exports no umat_"},
        Bad{"element oedometer --e0 0.8 --program 100 --material umat --out OUT",
            "--umat-library: material 'umat' needs parameter 'library'"},
        Bad{"element oedometer --e0 0.8 --program 100 --umat-library DIR/liblinear_elastic_c.so --out OUT",
            "--umat-library '" + std::string(MFSOIL_UMAT_DIR) + "/liblinear_elastic_c.so': belongs to --material umat"},
        Bad{"element oedometer --e0 0.8 --program 100 --material umat --umat-library DIR/liblinear_elastic_c.so "
            "--umat-props 1e4,abc --out OUT",
            "--umat-props '1e4,abc': umat parameter props = '1e4,abc': must be a list of numbers"},
        Bad{"element oedometer --e0 0.8 --program 100 --material umat --umat-library DIR/liblinear_elastic_c.so "
            "--umat-statev 1 --umat-void-ratio 2 --out OUT",
            "--umat-void-ratio: umat parameter void_ratio_statev = 2: must lie in [0, 1]"},
        // PROPS and STATEV counts the UMAT rejects: found by the call on the initial state.
        Bad{"element oedometer --e0 0.8 --program 100 --material umat --umat-library DIR/liblinear_elastic_f.so "
            "--umat-props 1e4,0.3,7 --out OUT",
            "liblinear_elastic_f.so' (UMAT) at point 0 (NOEL 1), step 1 (KSTEP 1, KINC 1): the UMAT's worker process "
            "ended with exit status 1 (a Fortran STOP or a call of exit) in the call; its last output: "
            "'STOP 1 / linear_elastic.f90: NPROPS = 3, expected 2 (E, nu)'"},
        Bad{"element oedometer --e0 0.8 --program 100 --material umat --umat-library DIR/libexit_c.so --out OUT",
            "ended with exit status 2 (a Fortran STOP or a call of exit) in the call; its last output: 'misbehaving.c: "
            "NSTATV = 0, expected 2'"},
        Bad{"element oedometer --e0 1.2 --program 100 --material hypoplasticity-hostun --out OUT",
            "e = 1.2 lies above the loosest e_i = 1.03809 at p = 10 kPa"},
        Bad{"element oedometer --e0 0.8 --program 100 --material hypoplasticity-hostun --param R=abc --out OUT",
            "--param 'R=abc': hypoplasticity parameter R = 'abc': must be a number"},
        Bad{"element oedometer --e0 0.8 --program 100 --material hypoplasticity-hostun --param intergranular_strain=2 "
            "--out OUT",
            "must be true or false"}));

// A UMAT that fails in the middle of a test: exit 1, one line naming the library, the point and the
// step, the good rows kept.
TEST(UmatElement, AUmatThatFailsEndsTheTestWithOneLineAndKeepsTheGoodRows) {
  for (const auto& [lib, why] : std::vector<std::pair<std::string, std::string>>{
           {"nan_c", "returned a non-finite STRESS"},
           {"pnewdt_c", "asks for a shorter increment (PNEWDT = 0.5)"},
           {"crash_c", "killed by signal 11"}}) {
    const auto dir = scratch("umat-fail-" + lib);
    const auto r = mfsoil("element oedometer --e0 0.8 --program 100 --material umat --umat-library " + library(lib) +
                              " --out " + (dir / "r.csv").string(),
                          dir);
    EXPECT_EQ(r.exit_code, 1) << lib << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_TRUE(contains(r.err, library(lib)) && contains(r.err, why) && contains(r.err, "at point 0 (NOEL 1), step 1"))
        << r.err;
    EXPECT_TRUE(fs::exists(dir / "r.incomplete.csv")) << lib;
    EXPECT_FALSE(fs::exists(dir / "r.csv"));
  }
}

TEST(ElementPaths, CyclicSimpleShearMixedAndEnvelopesFromTheCommandLine) {
  const auto dir = scratch("paths");
  const auto run = [&](const std::string& args) {
    const auto r = mfsoil("element " + args, dir);
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
    return r;
  };
  run("triaxial --e0 0.85 --undrained --material hypoplasticity-hostun --program q=20/q=-20 --cycles 4 --out " +
      (dir / "cyclic.csv").string());
  const test::Csv cyclic = read_csv(dir / "cyclic.csv");
  EXPECT_EQ(cyclic.rows.back()[cyclic.column("phase")], 8);
  run("simple-shear --e0 0.7 --sigma0 100 --material hypoplasticity-hostun --program gamma=0.002/gamma=-0.002 "
      "--cycles 3 --out " + (dir / "shear.csv").string());
  const test::Csv shear = read_csv(dir / "shear.csv");
  EXPECT_NEAR(shear.rows.back()[shear.column("gamma")], -0.002, 1e-12);
  EXPECT_NO_THROW(shear.column("tau"));
  EXPECT_TRUE(contains(slurp(dir / "shear.svg"), "shear stress vs shear strain"));
  run("mixed --e0 0.7 --sigma0 100,100,100 --phase eps11=0.01,sigma22=100,sigma33=100 --phase sigma12=20,duration=2 "
      "--out " + (dir / "mixed.csv").string());
  const test::Csv mixed = read_csv(dir / "mixed.csv");
  EXPECT_NEAR(mixed.rows.back()[mixed.column("sigma12")], 20, 1e-9);
  EXPECT_NEAR(mixed.rows.back()[mixed.column("time")], 3, 1e-12);
  run("envelope --e0 0.7 --material hypoplasticity-hostun --param intergranular_strain=false --sigma1 100,200,300 "
      "--sigma3 100 --directions 36 --out " + (dir / "env.csv").string());
  const test::Csv env = read_csv(dir / "env.csv");
  EXPECT_EQ(env.rows.size(), 3u * 36);
  EXPECT_TRUE(contains(slurp(dir / "env.svg"), "Rendulic plane"));
}

TEST(ElementPaths, TheShippedExampleOfThePathsRuns) {
  const auto dir = scratch("paths-example");
  const auto r = mfsoil(std::string("element --config ") + MFSOIL_SOURCE_DIR + "/examples/element-paths.toml --out " +
                            (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"cyclic-undrained.csv", "cyclic-shear.csv", "mixed.csv", "element-triaxial-undrained.svg",
                        "element-simple-shear.svg", "element-mixed.svg"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  const test::Csv mixed = read_csv(dir / "out" / "mixed.csv");
  EXPECT_NEAR(mixed.rows.back()[mixed.column("sigma12")], 20, 1e-9);
  EXPECT_NEAR(mixed.rows.back()[mixed.column("sigma2")], 100, 1e-7);
}

TEST(ElementPaths, BadOptionsOfTheNewPathsAreNamed) {
  const auto dir = scratch("paths-bad");
  for (const auto& [args, expected] : std::vector<std::pair<std::string, std::string>>{
           {"triaxial --e0 0.7 --cycles 3", "--cycles: repeats a --program"},
           {"triaxial --e0 0.7 --program q=50/q=50", "--program 'q=50/q=50': program entry 2 (50 kPa) repeats"},
           {"triaxial --e0 0.7 --program q=50 --eps1-max 0.1", "--eps1-max excludes --program"},
           {"simple-shear --e0 0.7 --program gamma=0.01 --cycles 0", "--cycles"},
           {"mixed --e0 0.7 --sigma0 100,100 --phase eps11=0.01", "--sigma0: give 3 or 6 stresses, not 2"},
           {"mixed --e0 0.7 --sigma0 100,100,100 --phase eps44=0.01", "--phase: phase 'eps44=0.01': unknown key 'eps44'"},
           {"envelope --e0 0.7 --sigma1 100 --directions 2", "--directions"}}) {
    const auto r = mfsoil("element " + args + " --out " + (dir / "r.csv").string(), dir);
    EXPECT_EQ(r.exit_code, 2) << args << r.err;
    EXPECT_TRUE(contains(r.err, expected)) << args << "\n" << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_TRUE(files_in(dir).empty()) << args;
  }
}

// ---- mfsoil run ----

const std::string kTriaxial = R"(test = "triaxial"
method = "homogeneous"
[geometry]
spacing = 0.025
[initial]
e0 = 0.7
[loading]
sigma_c = 100
eps1_max = 0.01
[time]
strain_increment = 5e-4
[output]
field_interval = 5
checkpoint_interval = 7
)";

fs::path write(const fs::path& dir, const std::string& text) {
  std::ofstream(dir / "t.toml") << text;
  return dir / "t.toml";
}

TEST(UmatRun, ALinearElasticUmatRunsAsTheBuiltInLawAndItsStateIsInTheFields) {
  const auto dir = scratch("umat-run");
  const std::string umat = "[material]\nname = \"umat\"\nlibrary = \"" + library("linear_elastic_f") +
                           "\"\numat_name = \"HOOKE\"\nprops = [30000, 0.3]\n";
  const std::string builtin = "[material]\nname = \"linear-elastic\"\nE = 30000\nnu = 0.3\n";
  for (const auto& [name, material] : std::vector<std::pair<std::string, std::string>>{{"u", umat}, {"b", builtin}}) {
    const auto r = mfsoil("run " + write(dir, kTriaxial + material).string() + " --quiet --out " + (dir / name).string(), dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const test::Csv a = read_csv(dir / "u" / "curves.csv"), b = read_csv(dir / "b" / "curves.csv");
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i)
    EXPECT_NEAR(a.rows[i][a.column("q")], b.rows[i][b.column("q")], 1e-9 * (1 + std::abs(b.rows[i][b.column("q")]))) << i;
  const std::string vtu = slurp(dir / "u" / "fields_000001.vtu");
  EXPECT_TRUE(contains(vtu, "Name=\"stran\"") && contains(vtu, "Name=\"dfgrd\"")) << "the UMAT's state in the fields";
  const std::string summary = slurp(dir / "u" / "summary.json");
  EXPECT_TRUE(contains(summary, "\"props\": [") && contains(summary, "\"umat_name\": \"HOOKE\"")) << summary;
}

TEST(UmatRun, BadInputAndFailuresOfAUmatInARun) {
  const auto dir = scratch("umat-run-bad");
  // PROPS rejected by the UMAT on the initial state: bad input naming the key's line, nothing written.
  const std::string rejects = "[material]\nname = \"umat\"\nlibrary = \"" + library("linear_elastic_f") +
                              "\"\nprops = [30000, 0.3, 1]\n";
  const auto a = mfsoil("run " + write(dir, kTriaxial + rejects).string() + " --quiet --out " + (dir / "a").string(), dir);
  EXPECT_EQ(a.exit_code, 2) << a.err;
  EXPECT_EQ(lines(a.err), 1) << a.err;
  EXPECT_TRUE(contains(a.err, "t.toml:17: key 'material.library'") && contains(a.err, "NPROPS = 3") &&
              contains(a.err, "at point 0 (NOEL 1), step 1"))
      << a.err;
  EXPECT_FALSE(fs::exists(dir / "a"));
  // NaN from the third call: the run fails (after its halvings) at step 1 naming the point.
  const std::string nan = "[material]\nname = \"umat\"\nlibrary = \"" + library("nan_c") + "\"\n";
  const auto b = mfsoil("run " + write(dir, kTriaxial + nan).string() + " --quiet --out " + (dir / "b").string(), dir);
  EXPECT_EQ(b.exit_code, 1) << b.err;
  EXPECT_EQ(lines(b.err), 1) << b.err;
  EXPECT_TRUE(contains(b.err, "mfsoil: failed: step 1 (from eps1 = 0), point ") && contains(b.err, library("nan_c")) &&
              contains(b.err, "returned a non-finite STRESS"))
      << b.err;
  EXPECT_TRUE(contains(slurp(dir / "b" / "summary.json"), "\"status\": \"failed\""));
}

TEST(HypoplasticityRun, TheIntergranularStrainIsAFieldAndARestartContinuesItBitForBit) {
  const auto dir = scratch("hypo-run");
  const std::string text = kTriaxial + "[material]\nname = \"hypoplasticity-hostun\"\n";
  const auto config = write(dir, text).string();
  ASSERT_EQ(mfsoil("run " + config + " --quiet --out " + (dir / "whole").string(), dir).exit_code, 0);
  ASSERT_EQ(mfsoil("run " + config + " --quiet --stop-after-steps 9 --out " + (dir / "split").string(), dir).exit_code, 0);
  const auto cont = mfsoil("run --quiet --restart " + (dir / "split").string(), dir);
  ASSERT_EQ(cont.exit_code, 0) << cont.err;
  for (const char* f : {"curves.csv", "element.csv", "fields.pvd", "fields_000004.vtu"})
    EXPECT_TRUE(slurp(dir / "whole" / f) == slurp(dir / "split" / f)) << f << " differs";
  EXPECT_TRUE(contains(slurp(dir / "whole" / "fields_000004.vtu"), "Name=\"intergranular_strain\""));
  const test::Csv element = read_csv(dir / "whole" / "element.csv");
  EXPECT_NO_THROW(element.column("intergranular_strain_11"));
  EXPECT_NO_THROW(element.column("e_c"));
}

}  // namespace
}  // namespace mfsoil
