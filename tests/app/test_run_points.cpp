// `mfsoil run` with point management ([points]): a restart across the changes of the cloud repeats the
// uninterrupted run bit for bit, the ParaView series carries clouds of changing size with their point
// numbers, the measurements do not jump where the cloud changes, and bad [points] keys are bad input.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <regex>

#include "cli.hpp"

namespace mfsoil {
namespace {

namespace fs = std::filesystem;
using test::mfsoil;
using test::read_csv;
using test::scratch;
using test::slurp;
using test::write_config;

// The homogeneous triaxial test of 100 points to eps1 = 0.4 in steps of 0.01, with bounds tight enough
// that the cloud changes on the way: points added from step 22 as the sample widens, pairs merged from
// step 32 as it shortens (axial spacing 0.68 h0 there).
const std::string kTriaxial = R"(test = "triaxial"
method = "homogeneous"
[geometry]
spacing = 0.025
[initial]
e0 = 0.67
[loading]
sigma_c = 100
eps1_max = 0.4
[time]
strain_increment = 0.01
[points]
manage = true
merge_below = 0.7
insert_above = 1.9
[output]
field_interval = 5
checkpoint_interval = 7
)";

// The point counts of the VTUs of a series, in order, from their Piece elements.
std::vector<int> point_counts(const fs::path& dir) {
  std::vector<int> counts;
  const std::regex file("file=\"(fields_[0-9]+\\.vtu)\""), piece("NumberOfPoints=\"([0-9]+)\"");
  const std::string pvd = slurp(dir / "fields.pvd");
  for (std::sregex_iterator it(pvd.begin(), pvd.end(), file), end; it != end; ++it) {
    const std::string vtu = slurp(dir / (*it)[1].str());
    std::smatch m;
    if (std::regex_search(vtu, m, piece)) counts.push_back(std::stoi(m[1].str()));
  }
  return counts;
}

TEST(RunPoints, RestartAcrossPointManagementMatchesTheUninterruptedRunBitForBit) {
  const auto dir = scratch("run-points-restart");
  const auto config = write_config(dir, kTriaxial).string();
  const auto whole = mfsoil("run " + config + " --out " + (dir / "whole").string(), dir);
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  // The log says where the cloud changed; stopped at step 31, changes happened before and come after.
  EXPECT_NE(whole.err.find("after step 22: 2 points added, 0 merged (100 -> 102 points)"), std::string::npos) << whole.err;
  EXPECT_NE(whole.err.find("after step 32:"), std::string::npos) << whole.err;
  const auto stop = mfsoil("run " + config + " --quiet --stop-after-steps 31 --out " + (dir / "split").string(), dir);
  ASSERT_EQ(stop.exit_code, 0) << stop.err;
  const auto cont = mfsoil("run --quiet --restart " + (dir / "split").string(), dir);
  ASSERT_EQ(cont.exit_code, 0) << cont.err;
  const test::Csv csv = read_csv(dir / "whole" / "curves.csv");
  const std::size_t last = csv.rows.size() - 1;
  ASSERT_EQ(last, 40u);
  for (const std::string f : {"curves.csv", "fields.pvd", "fields_000008.vtu", "checkpoints/checkpoint_000000040.bin"}) {
    ASSERT_TRUE(fs::exists(dir / "whole" / f)) << f;
    EXPECT_TRUE(slurp(dir / "whole" / f) == slurp(dir / "split" / f)) << f << " differs";
  }
  // ParaView's series: clouds of changing size, each with its point numbers.
  const std::vector<int> counts = point_counts(dir / "whole");
  ASSERT_EQ(counts.size(), 9u);
  EXPECT_EQ(counts.front(), 100);
  EXPECT_NE(counts.back(), 100);
  EXPECT_NE(slurp(dir / "whole" / "fields_000008.vtu").find("Name=\"point_id\""), std::string::npos);
}

// The same with SPARC's staggered balance, whose stress points are made again where the cloud changed
// (docs/cloud.md, "Stress points"): steps of 0.0025 (SPARC's Newton does not carry the 0.01 above), the
// cloud changing after steps 88, 117, 128 and 142 (points added; 40 merged at 128), a restart at step
// 100 between them repeats the uninterrupted run bit for bit.
TEST(RunPoints, WithTheStaggeredBalanceARestartAcrossPointManagementMatchesBitForBit) {
  const auto dir = scratch("run-points-staggered");
  std::string config_text = std::regex_replace(kTriaxial, std::regex("method = \"homogeneous\""), "method = \"sparc\"");
  config_text = std::regex_replace(config_text, std::regex("strain_increment = 0.01"), "strain_increment = 0.0025");
  config_text = std::regex_replace(config_text, std::regex("field_interval = 5"), "field_interval = 40");
  config_text = std::regex_replace(config_text, std::regex("checkpoint_interval = 7"), "checkpoint_interval = 30");
  config_text += "[sparc]\nbalance = \"staggered\"\n";
  const auto config = write_config(dir, config_text).string();
  const auto whole = mfsoil("run " + config + " --out " + (dir / "whole").string(), dir);
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  EXPECT_NE(whole.err.find("after step 88: 2 points added"), std::string::npos) << whole.err;
  EXPECT_NE(whole.err.find("after step 128:"), std::string::npos) << whole.err;
  const auto stop = mfsoil("run " + config + " --quiet --stop-after-steps 100 --out " + (dir / "split").string(), dir);
  ASSERT_EQ(stop.exit_code, 0) << stop.err;
  const auto cont = mfsoil("run --quiet --restart " + (dir / "split").string(), dir);
  ASSERT_EQ(cont.exit_code, 0) << cont.err;
  for (const std::string f : {"curves.csv", "fields.pvd"})
    EXPECT_TRUE(slurp(dir / "whole" / f) == slurp(dir / "split" / f)) << f << " differs";
}

// Where the cloud changes, eps_v (mass balance: sum V_s (1 + e) kept exactly), eps_v_geometry (the
// surface's reference carried over) and sigma1 continue as without management: the sample deforms
// homogeneously, so the run without [points] is the reference. Tolerances: the mass balance to round-off
// of the sums (1e-12 of the volume strain's scale 0.1), sigma1 to 1e-9 relative (the plate force over
// other triangles of the same homogeneous stress).
TEST(RunPoints, MeasurementsDoNotJumpWhereTheCloudChanges) {
  const auto dir = scratch("run-points-measurements");
  const auto config = write_config(dir, kTriaxial).string();
  ASSERT_EQ(mfsoil("run " + config + " --quiet --out " + (dir / "on").string(), dir).exit_code, 0);
  ASSERT_EQ(mfsoil("run " + config + " --quiet --set points.manage=false --out " + (dir / "off").string(), dir).exit_code, 0);
  const test::Csv on = read_csv(dir / "on" / "curves.csv"), off = read_csv(dir / "off" / "curves.csv");
  ASSERT_EQ(on.rows.size(), off.rows.size());
  EXPECT_NE(point_counts(dir / "on").back(), point_counts(dir / "off").back());
  for (std::size_t k = 0; k < on.rows.size(); ++k) {
    for (const std::string col : {"eps_v", "eps_v_geometry", "e"})
      EXPECT_NEAR(on.rows[k][on.column(col)], off.rows[k][off.column(col)], 1e-12) << col << " at step " << k;
    EXPECT_NEAR(on.rows[k][on.column("sigma1")], off.rows[k][off.column("sigma1")], 1e-9 * off.rows[k][off.column("sigma1")])
        << "step " << k;
  }
}

using test::BadRun;
class RunPointsBadInput : public testing::TestWithParam<BadRun> {};

TEST_P(RunPointsBadInput, FailsWithOneLineNamingKeyAndLineAndWritesNothing) {
  EXPECT_EQ(test::run_bad_input(GetParam(), kTriaxial, "run-points-bad"), "");
}

INSTANTIATE_TEST_SUITE_P(
    Cases, RunPointsBadInput,
    testing::Values(
        BadRun{"manage_not_boolean", "manage = true", "manage = 1", "", "test.toml:13: key 'points.manage' = 1: must be true or false"},
        BadRun{"unknown_key", "manage = true", "manage = true\nmerge_above = 2", "", "test.toml:14: unknown key 'points.merge_above'"},
        BadRun{"merge_below_range", "merge_below = 0.7", "merge_below = 1.5", "",
               "test.toml:14: key 'points.merge_below' = 1.5: must lie in (0, 1)"},
        BadRun{"insert_above_range", "insert_above = 1.9", "insert_above = 0.5", "",
               "test.toml:15: key 'points.insert_above' = 0.5: must lie in (1, 10]"},
        BadRun{"insert_below_twice_merge", "insert_above = 1.9", "insert_above = 1.3", "",
               "test.toml:15: key 'points.insert_above' = 1.3: must be at least twice points.merge_below (1.4)"},
        BadRun{"with_rubber_membrane", "[output]", "[membrane]\nrubber = true\n[output]", "",
               "test.toml:13: key 'points.manage' = true: cannot be used with membrane.rubber = true"},
        BadRun{"set_out_of_range", "", "", "--set points.merge_below=0",
               "--set points.merge_below=0: key 'points.merge_below' = 0: must lie in (0, 1)"},
        // The value as written, not its double's 17 digits (0.90000000000000002).
        BadRun{"value_as_written", "", "", "--set points.insert_above=0.9",
               "--set points.insert_above=0.9: key 'points.insert_above' = 0.9: must lie in (1, 10]"}),
    [](const testing::TestParamInfo<BadRun>& p) { return p.param.name; });

}  // namespace
}  // namespace mfsoil
