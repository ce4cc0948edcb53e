// `mfsoil run` on clouds that are not lattices: blue noise (geometry.cloud) and a file (geometry.points_file).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "../lab_reference.hpp"
#include "../sanitizer_scale.hpp"

namespace mfsoil {
namespace {

namespace fs = std::filesystem;
using test::mfsoil;
using test::read_csv;
using test::scratch;

// A short lubricated triaxial test with the homogeneous method, coarse on purpose (seconds). Line 4 is
// the cloud's. Under the sanitizers to eps1 = 0.01 (a third of the steps): its rows are the first of the
// plain run's, measured against the same reference (the element test to eps1 = 0.03, whose largest
// |eps_v| scales eps_v's error), so its errors are at most the plain run's (blue noise: q 0.61 %, eps_v
// 0.33 % of its largest).
constexpr double kEps1Max = test::plain_or_sanitize(0.03, 0.01);
const std::string kTriaxial = fmt::format(R"(test = "triaxial"
method = "homogeneous"
[geometry]
spacing = 0.025
[initial]
e0 = 0.67
[loading]
sigma_c = 100
eps1_max = {}
[time]
strain_increment = 1e-4
[output]
field_interval = 0
checkpoint_interval = 0
)",
                                          kEps1Max);

fs::path write(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

std::string with(std::string text, const std::string& from, const std::string& to) {
  return text.replace(text.find(from), from.size(), to);
}

// The drained element test of kTriaxial's path (tests/lab_reference.hpp), the reference of every run
// below: the homogeneous method on any cloud must follow it as on the lattice. The bounds are those of
// the methods' runs on the lattice (tests/lab_reference.hpp: q within 2 % at every step, eps_v within 2 %
// of its largest magnitude); sigma3 is the cell pressure to the lateral Newton's tolerance.
void expect_follows_the_element_test(const fs::path& out, const char* what) {
  static const test::Reference ref(element::triaxial_test(0.67, 100.0, 0.03));
  const test::Csv run = read_csv(out / "curves.csv");
  const test::TriaxialErrors e = test::triaxial_errors(run, ref);
  double sigma3 = 0;
  for (const auto& row : run.rows) sigma3 = std::max(sigma3, std::abs(row[run.column("sigma3")] - 100.0));
  std::printf("[ measured ] %s: q %.3e relative, eps_v %.3e of its largest, sigma3 %.1e kPa off\n", what, e.q, e.eps_v, sigma3);
  EXPECT_LT(sigma3, 1e-6) << what;
  EXPECT_LT(e.q, 0.02) << what;
  EXPECT_LT(e.eps_v, 0.02) << what;
}

TEST(RunClouds, HomogeneousTriaxialOnABlueNoiseCloudFollowsTheElementTest) {
  const auto dir = scratch("run-blue-noise");
  const fs::path config = write(dir / "t.toml", with(kTriaxial, "spacing = 0.025", "cloud = \"blue-noise\"\nspacing = 0.02\nseed = 3"));
  const auto r = mfsoil("run " + config.string() + " --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("quality at step 0: points"), std::string::npos) << r.err;
  EXPECT_NE(test::slurp(dir / "out" / "summary.json").find("\"cloud\": \"blue-noise\""), std::string::npos);
  expect_follows_the_element_test(dir / "out", "blue noise");
}

// A cloud a user brings: the first VTU of a blue-noise run (ParaView's format, as mfsoil writes it) and a
// CSV of a jittered lattice, each given by a path relative to the config file.
TEST(RunClouds, HomogeneousTriaxialOnACloudFromAFileFollowsTheElementTest) {
  const auto dir = scratch("run-points-file");
  const fs::path first = write(dir / "a.toml", with(kTriaxial, "spacing = 0.025", "cloud = \"blue-noise\"\nspacing = 0.02"));
  ASSERT_EQ(mfsoil("run " + first.string() + " --quiet --out " + (dir / "a").string(), dir).exit_code, 0);
  fs::create_directories(dir / "clouds");
  fs::copy_file(dir / "a" / "fields_000000.vtu", dir / "clouds" / "mine.vtu");
  const fs::path vtu_config = write(dir / "clouds" / "b.toml", with(kTriaxial, "spacing = 0.025", "points_file = \"mine.vtu\""));
  auto r = mfsoil("run " + vtu_config.string() + " --out " + (dir / "b").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const test::Csv a = read_csv(dir / "a" / "curves.csv"), b = read_csv(dir / "b" / "curves.csv");
  EXPECT_NEAR(b.rows.back()[b.column("q")], a.rows.back()[a.column("q")], 1e-9 * a.rows.back()[a.column("q")])
      << "the same cloud read from its VTU runs the same, up to the order of the points";
  expect_follows_the_element_test(dir / "b", "points file (VTU)");
  EXPECT_NE(test::slurp(dir / "b" / "summary.json").find("\"points_file\": \"mine.vtu\""), std::string::npos);

  std::string csv = "x,y,z\n";  // a jittered lattice of 100 points, by hand
  const double pi = std::acos(-1.0);
  for (int layer = 0; layer <= 4; ++layer)
    for (int ring = 0; ring <= 2; ++ring) {
      const int n = ring == 0 ? 1 : static_cast<int>(std::lround(2 * pi * ring));
      for (int j = 0; j < n; ++j) {
        const double t = (j + 0.5 * (ring % 2) + 0.2 * std::sin(7.0 * (j + layer))) * 2 * pi / n;
        const double x = layer == 0 || layer == 4 ? layer * 0.025 : layer * 0.025 + 0.004 * std::cos(3.0 * (j + ring));
        const double rr = ring == 2 ? 0.05 : ring * 0.025 + (ring ? 0.003 * std::sin(5.0 * j) : 0.0);
        csv += fmt::format("{},{},{}\n", x, rr * std::cos(t), rr * std::sin(t));
      }
    }
  write(dir / "clouds" / "lattice.csv", csv);
  const fs::path csv_config = write(dir / "c.toml", with(kTriaxial, "spacing = 0.025", "points_file = \"clouds/lattice.csv\""));
  r = mfsoil("run " + csv_config.string() + " --out " + (dir / "c").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("on 100 points"), std::string::npos) << r.err;
  expect_follows_the_element_test(dir / "c", "points file (CSV)");
}

// A restart rebuilds the scenario from the checkpoint's config and reads the points file again, from
// the config's folder: the continued run ends where the uninterrupted one does.
TEST(RunClouds, ARunOnAPointsFileRestartsFromItsCheckpoint) {
  const auto dir = scratch("run-points-restart");
  const fs::path first = write(dir / "a.toml", with(kTriaxial, "spacing = 0.025", "cloud = \"blue-noise\"\nspacing = 0.02"));
  ASSERT_EQ(mfsoil("run " + first.string() + " --quiet --out " + (dir / "a").string(), dir).exit_code, 0);
  fs::copy_file(dir / "a" / "fields_000000.vtu", dir / "mine.vtu");
  const fs::path config = write(dir / "b.toml", with(kTriaxial, "spacing = 0.025", "points_file = \"mine.vtu\""));
  ASSERT_EQ(mfsoil("run " + config.string() + " --quiet --out " + (dir / "whole").string(), dir).exit_code, 0);
  ASSERT_EQ(mfsoil("run " + config.string() + " --quiet --stop-after-steps 20 --out " + (dir / "split").string(), dir).exit_code, 0);
  const auto r = mfsoil("run --restart " + (dir / "split").string() + " --quiet", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::slurp(dir / "split" / "curves.csv"), test::slurp(dir / "whole" / "curves.csv"));
}

struct BadCloud {
  std::string name, geometry, file, expected;
};
void PrintTo(const BadCloud& b, std::ostream* os) { *os << b.name; }
class RunBadCloud : public testing::TestWithParam<BadCloud> {};

// One line naming the key and the config's line, then the points file and its line (or the point);
// exit 2; nothing written.
TEST_P(RunBadCloud, FailsWithOneLineNamingTheFileAndWritesNothing) {
  const BadCloud& b = GetParam();
  const auto dir = scratch("run-bad-cloud");
  if (!b.file.empty()) write(dir / "p.csv", b.file);
  const fs::path config = write(dir / "t.toml", with(kTriaxial, "spacing = 0.025", b.geometry));
  const auto r = mfsoil("run " + config.string() + " --out " + (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(b.expected), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

std::string cylinder_csv(const std::string& extra) {
  std::string csv = "x,y,z\n";
  for (int layer = 0; layer <= 4; ++layer)
    for (int k = 0; k < 40; ++k) {
      const double t = 0.157 * k + 0.3 * layer, r = k % 2 ? 0.05 : 0.02 + 0.0007 * k;
      csv += fmt::format("{},{},{}\n", 0.025 * layer, r * std::cos(t), r * std::sin(t));
    }
  return csv + extra;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, RunBadCloud,
    testing::Values(
        BadCloud{"cloud_kind", "cloud = \"voronoi\"", "", "t.toml:4: key 'geometry.cloud' = \"voronoi\": must be \"lattice\" or \"blue-noise\""},
        BadCloud{"blue_noise_jitter", "cloud = \"blue-noise\"\njitter = 0.25", "",
                 "t.toml:5: key 'geometry.jitter' = 0.25: displaces the points of a lattice"},
        BadCloud{"missing_file", "points_file = \"none.csv\"", "", "t.toml:4: key 'geometry.points_file' = \"none.csv\": "},
        BadCloud{"file_and_spacing", "points_file = \"p.csv\"\nspacing = 0.01", cylinder_csv(""),
                 "t.toml:5: key 'geometry.spacing' = 0.01: is not used with points_file"},
        BadCloud{"bad_number", "points_file = \"p.csv\"", "x,y,z\n0,0,0\n0,0.01,1e\n", "p.csv:3: z = '1e' is not a finite number"},
        BadCloud{"outside", "points_file = \"p.csv\"", cylinder_csv("0.05,0.07,0\n"),
                 "p.csv:202: point 200 (0.05, 0.07, 0) lies 0.02 m outside the cylinder"},
        BadCloud{"duplicate", "points_file = \"p.csv\"", cylinder_csv("0,0.02,0\n"),
                 "p.csv:202: point 200 lies 0 m from point 0: a duplicate"},
        BadCloud{"bare_plate", "points_file = \"p.csv\"", "x,y,z\n0,0,0\n0.01,0.05,0\n0.02,0,0.05\n0,0.01,0\n",
                 "p.csv: only 2 points lie on the bottom plate (within 0.00412 m): too sparse"},
        BadCloud{"too_few_for_the_stencils", "points_file = \"p.csv\"",
                 "x,y,z\n0,0,0\n0,0.05,0\n0,0,0.05\n0,-0.05,0\n0.1,0,0\n0.1,0.05,0\n0.1,0,0.05\n0.1,-0.05,0\n0.05,0,-0.05\n0.05,0.05,0\n",
                 "key 'geometry.points_file' = \"p.csv\": 10 points are too few for wmls.neighbours = 30"},
        BadCloud{"not_a_point_file", "points_file = \"t.toml\"", "", "t.toml: the extension must be .csv or .vtu"}),
    [](const testing::TestParamInfo<BadCloud>& p) { return p.param.name; });

}  // namespace
}  // namespace mfsoil
