// `mfsoil element` as a user runs it: files written, their content, and the handling of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "cli.hpp"
#include "element/lab_tests.hpp"
#include "material/barodesy.hpp"

namespace mfsoil {
namespace {

using test::files_in;
using test::mfsoil;
using test::read_csv;
using test::scratch;

const char* kRequiredColumns[] = {"eps1", "eps1_log", "eps_v", "sigma1", "sigma2", "sigma3", "q", "p", "e", "e_c"};

TEST(ElementCommand, TriaxialWritesCurvesOfBothSamplesAndOneFigure) {
  const auto dir = scratch("triaxial");
  const auto r = mfsoil("element triaxial --e0 0.67,0.9 --sigma-c 100 --eps1-max 0.3 --out " + (dir / "tx.csv").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"tx-e0-0.67.csv", "tx-e0-0.9.csv"}) {
    const test::Csv csv = read_csv(dir / name);
    for (const char* c : kRequiredColumns) EXPECT_NO_THROW(csv.column(c)) << c;
    ASSERT_GT(csv.rows.size(), 50u);
    EXPECT_NEAR(csv.rows.back()[csv.column("eps1")], 0.3, 1e-12);
    EXPECT_NEAR(csv.rows.back()[csv.column("sigma3")], 100, 1e-6);
  }
  const std::string svg = test::slurp(dir / "tx.svg");
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  EXPECT_NE(svg.find("e0 = 0.67"), std::string::npos);
  EXPECT_NE(svg.find("e0 = 0.9"), std::string::npos);
}

TEST(ElementCommand, CsvCarriesTheDriverResultAtFullPrecision) {
  const auto dir = scratch("precision");
  ASSERT_EQ(mfsoil("element triaxial --e0 0.67 --out " + (dir / "d.csv").string(), dir).exit_code, 0);
  const test::Csv csv = read_csv(dir / "d.csv");
  const Barodesy hostun(BarodesyParameters::hostun());
  const auto t = element::triaxial_test(0.67, 100, 0.3);
  const auto result = element::run_element_test(hostun, t.initial, t.phases);
  ASSERT_EQ(csv.rows.size(), result.states.size());
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const auto o = element::observe(result.states[i]);
    EXPECT_EQ(csv.rows[i][csv.column("q")], o.q) << i;  // 17 digits round-trip exactly
    EXPECT_EQ(csv.rows[i][csv.column("e")], result.states[i].void_ratio) << i;
  }
}

TEST(ElementCommand, OedometerPhasesEndOnTheirTargets) {
  const auto dir = scratch("oedometer");
  const auto r = mfsoil("element oedometer --e0 0.8 --sigma0 10 --program 400/100/800/200/1600 --out " +
                            (dir / "oed.csv").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const test::Csv csv = read_csv(dir / "oed.csv");
  std::vector<double> ends;
  for (std::size_t i = 1; i < csv.rows.size(); ++i)
    if (i + 1 == csv.rows.size() || csv.rows[i + 1][csv.column("phase")] != csv.rows[i][csv.column("phase")])
      ends.push_back(csv.rows[i][csv.column("sigma1")]);
  const std::vector<double> targets{400, 100, 800, 200, 1600};
  ASSERT_EQ(ends.size(), targets.size());
  for (std::size_t k = 0; k < targets.size(); ++k) EXPECT_NEAR(ends[k], targets[k], 1e-9 * targets[k]);
  EXPECT_TRUE(std::filesystem::exists(dir / "oed.svg"));
}

// Bad input: exit code 2, one line on stderr naming what is wrong, and no result file left behind.
struct BadInput {
  std::string args, expected;
};

void PrintTo(const BadInput& b, std::ostream* os) { *os << b.args; }

class ElementBadInput : public testing::TestWithParam<BadInput> {};

TEST_P(ElementBadInput, FailsWithOneLineNamingItAndLeavesNoFile) {
  const auto dir = scratch("bad-input");
  std::string args = GetParam().args;
  const auto pos = args.find("OUT");
  if (pos != std::string::npos) args.replace(pos, 3, (dir / "r.csv").string());
  const auto r = mfsoil(args, dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(GetParam().expected), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_TRUE(files_in(dir).empty()) << files_in(dir).front();
}

INSTANTIATE_TEST_SUITE_P(
    Cli, ElementBadInput,
    testing::Values(
        BadInput{"element triaxial --e0 0.67 --bogus 1 --out OUT", "--bogus"},
        BadInput{"element triaxial --e0 0.67 --sigma-c -100 --out OUT", "--sigma-c: -100 must be > 0"},
        BadInput{"element triaxial --e0 0 --out OUT", "--e0: 0 must be > 0"},
        BadInput{"element triaxial --e0 -0.3 --out OUT", "--e0"},
        BadInput{"element triaxial --e0 dense --out OUT", "--e0: 'dense' is not a number"},
        BadInput{"element triaxial --e0 0.67 --sigma-c 1e2x --out OUT", "--sigma-c: '1e2x' is not a number"},
        BadInput{"element triaxial --e0 0.67 --eps1-max 1.5 --out OUT", "--eps1-max"},
        BadInput{"element oedometer --e0 0.8 --program '' --out OUT", "--program '': program is empty"},
        BadInput{"element oedometer --e0 0.8 --program 400/100/100 --out OUT", "entry 3 (100 kPa) repeats"},
        BadInput{"element oedometer --e0 0.8 --program 400/abc --out OUT", "entry 2 'abc' is not a number"},
        BadInput{"element oedometer --e0 0.8 --program 400/-100 --out OUT", "entry 2"},
        BadInput{"element oedometer --e0 0.8 --program 400 --param c4=5 --out OUT", "c4 = 5"},
        BadInput{"element oedometer --e0 0.8 --program 400 --param c9=5 --out OUT", "'c9'"},
        BadInput{"element oedometer --e0 0.8 --program 400 --material clay --out OUT", "'clay'"},
        BadInput{"element oedometer --e0 0.8 --out OUT", "--program is required"},
        BadInput{"element", "give a test"},
        BadInput{std::string("element --config ") + MFSOIL_SOURCE_DIR + "/examples/element-tests.toml triaxial --e0 0.7 --out OUT",
                 "--config and a test subcommand exclude each other"}));

// A test that reaches a state the law does not admit fails (exit 1) where it does, naming the step and
// the state, with the good rows in <name>.incomplete.csv and no figure.
struct Impossible {
  std::string args, expected;
};

void PrintTo(const Impossible& b, std::ostream* os) { *os << b.args; }

class ElementImpossibleState : public testing::TestWithParam<Impossible> {};

TEST_P(ElementImpossibleState, FailsAndKeepsTheGoodRows) {
  const auto dir = scratch("impossible");
  const auto r = mfsoil(GetParam().args + " --out " + (dir / "r.csv").string(), dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(GetParam().expected), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("would reach sigma = ("), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "r.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r.svg"));
  const test::Csv csv = read_csv(dir / "r.incomplete.csv");
  ASSERT_GT(csv.rows.size(), 1u);
  for (const auto& row : csv.rows) {
    EXPECT_GE(std::min({row[csv.column("sigma1")], row[csv.column("sigma2")], row[csv.column("sigma3")]}), 0.0) << row[0];
    EXPECT_GT(row[csv.column("e")], 0.0) << row[0];
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ElementImpossibleState,
    testing::Values(Impossible{"element oedometer --e0 0.8 --program eps1=0.02/eps1=0.001", "tension"},
                    Impossible{"element triaxial --e0 2.0", "tension"},
                    Impossible{"element isotropic --e0 0.8 --program 1e7", "the void ratio e = "}));

// The shipped example, and config files with one mistake each.
TEST(ElementConfig, ShippedExampleWritesEveryCurveAndFigure) {
  const auto dir = scratch("example");
  const auto r = mfsoil(std::string("element --config ") + MFSOIL_SOURCE_DIR + "/examples/element-tests.toml --out " +
                            (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"oedometer.csv", "dense.csv", "loose.csv", "element-oedometer.svg", "element-triaxial.svg"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
  // Fig. 2b: the dense sample peaks and dilates, the loose one contracts.
  const test::Csv dense = read_csv(dir / "out" / "dense.csv"), loose = read_csv(dir / "out" / "loose.csv");
  EXPECT_LT(dense.rows.back()[dense.column("eps_v")], 0.0);
  EXPECT_GT(loose.rows.back()[loose.column("eps_v")], 0.0);
}

// Line 1 is empty: [material] is line 2, the first [[test]] line 8, the second line 15.
const char* kGoodConfig = R"(
[material]
name = "hostun"

[integration]
tolerance = 1e-7

[[test]]
name = "dense"
kind = "triaxial"
e0 = 0.67
sigma_c = 100.0
eps1_max = 0.1

[[test]]
name = "oed"
kind = "oedometer"
e0 = 0.8
sigma0 = 10.0
program = [400, 100]
)";

struct BadConfig {
  std::string replace, with, expected;  // one edit of kGoodConfig and the message it must give
};

void PrintTo(const BadConfig& b, std::ostream* os) { *os << b.with; }

class ElementConfigBadInput : public testing::TestWithParam<BadConfig> {};

TEST_P(ElementConfigBadInput, FailsWithKeyAndLineAndLeavesNoFile) {
  const auto dir = scratch("bad-config");
  std::string text = kGoodConfig;
  const auto pos = text.find(GetParam().replace);
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, GetParam().replace.size(), GetParam().with);
  { std::ofstream(dir / "c.toml") << text; }
  const auto r = mfsoil("element --config " + (dir / "c.toml").string() + " --out " + (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(GetParam().expected), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

INSTANTIATE_TEST_SUITE_P(
    Config, ElementConfigBadInput,
    testing::Values(
        BadConfig{"sigma_c = 100.0", "sigma_c = 100.0\nsigmac = 3", "c.toml:13: unknown key 'test[1].sigmac'"},
        BadConfig{"[integration]", "[integraton]", "c.toml:5: unknown key 'integraton'"},
        BadConfig{"sigma_c = 100.0", "sigma_c = -100.0", "c.toml:12: key 'test[1].sigma_c' = -100.0: must be > 0"},
        BadConfig{"e0 = 0.67", "e0 = 0.0", "c.toml:11: key 'test[1].e0' = 0.0: must be > 0"},
        BadConfig{"e0 = 0.8", "e0 = -1", "c.toml:18: key 'test[2].e0' = -1: must be > 0"},
        BadConfig{"e0 = 0.67", "e0 = \"dense\"", "c.toml:11: key 'test[1].e0' = \"dense\": must be a number"},
        BadConfig{"eps1_max = 0.1", "", "key 'test[1].eps1_max': is required"},
        BadConfig{"program = [400, 100]", "program = []", "c.toml:20: key 'test[2].program' = []: is empty"},
        BadConfig{"program = [400, 100]", "program = [400, 400]", "c.toml:20: key 'test[2].program' = [ 400, 400 ]: program entry 2"},
        BadConfig{"program = [400, 100]", "program = [400, \"x\"]", "entry 2 'x' is not a number"},
        BadConfig{"kind = \"triaxial\"", "kind = \"shear\"", "c.toml:10: key 'test[1].kind' = \"shear\""},
        BadConfig{"name = \"hostun\"", "name = \"hostun\"\nc3 = 1.5", "c.toml:4: key 'material.c3' = 1.5"},
        BadConfig{"tolerance = 1e-7", "tolerance = 1", "c.toml:6: key 'integration.tolerance' = 1"},
        BadConfig{"name = \"oed\"", "name = \"dense\"", "is used by another test"},
        BadConfig{"[[test]]\nname = \"oed\"", "[[test]\nname = \"oed\"", "c.toml:15:"}));

}  // namespace
}  // namespace mfsoil
