// `mfsoil compare`, run as a program on hand-made curves whose answer is known: the table's values
// (interpolated in eps1) and relative differences, a run that stopped early, and the one-line errors that
// leave no output behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli.hpp"

namespace {

namespace fs = std::filesystem;
using namespace mfsoil::test;

// curves.csv with q = slope * eps1 and eps_v = -eps1 at eps1 = 0, 0.004, ..., top.
void write_curves(const fs::path& dir, const std::string& name, double slope, double top) {
  fs::create_directories(dir);
  std::ofstream out(dir / name);
  out << "step,eps1,q,eps_v\n";
  int step = 0;
  for (double e = 0.0; e <= top + 1e-12; e += 0.004, ++step) out << step << ',' << e << ',' << slope * e << ',' << -e << '\n';
}

TEST(CompareCommand, TabulatesEachRunAndItsDifferenceToTheFirst) {
  const auto dir = scratch("compare");
  write_curves(dir / "a", "curves.csv", 10000.0, 0.05);
  write_curves(dir / "b", "curves.csv", 10100.0, 0.05);
  write_curves(dir / "c", "curves.incomplete.csv", 9900.0, 0.02);  // a run that stopped at eps1 = 0.02
  const auto r = mfsoil::test::mfsoil("compare " + (dir / "a").string() + " " + (dir / "b").string() + " " + (dir / "c").string() +
                            " --at 0.01,0.03 --out " + (dir / "cmp").string(),
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 0.01 and 0.03 lie between samples (every 0.004): linear interpolation of a linear q is exact.
  EXPECT_NE(r.out.find("| 0.01 | 100.00 | 101.00 | 99.00 | +1.00 % | -1.00 % |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| 0.03 | 300.00 | 303.00 | — | +1.00 % | — |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("c (stopped early)"), std::string::npos) << r.out;
  const Csv table = read_csv(dir / "cmp" / "comparison.csv");
  ASSERT_EQ(table.rows.size(), 1u);  // only the row that every run reaches
  EXPECT_NEAR(table.rows[0][table.column("q_2")], 101.0, 1e-9);
  EXPECT_NEAR(table.rows[0][table.column("difference_3")], -0.01, 1e-12);
  EXPECT_TRUE(fs::exists(dir / "cmp" / "comparison.svg"));
  fs::remove_all(dir);
}

TEST(CompareCommand, BadInputIsOneLineAndLeavesNoOutput) {
  const auto dir = scratch("compare-bad");
  write_curves(dir / "a", "curves.csv", 1.0, 0.01);
  write_curves(dir / "b", "curves.csv", 1.0, 0.01);
  const std::string a = (dir / "a").string(), b = (dir / "b").string(), out = " --out " + (dir / "cmp").string();
  const struct {
    std::string args, why;
  } cases[] = {
      {a + " " + (dir / "missing").string(), "does not exist"},
      {a + " " + dir.string(), "neither curves.csv nor curves.incomplete.csv"},
      {a + " " + b + " --quantities q,bogus", "has no column 'bogus'"},
      {a + " " + b + " --label one", "1 labels for 2 runs"},
      {a, "at least two runs"},
  };
  for (const auto& c : cases) {
    const auto r = mfsoil::test::mfsoil("compare " + c.args + out, dir);
    EXPECT_EQ(r.exit_code, 2) << c.args;
    EXPECT_NE(r.err.find(c.why), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "cmp")) << c.args;
  }
  // A field that is not a number is named with its file, line and column.
  std::ofstream(dir / "b" / "curves.csv", std::ios::app) << "9,0.5,abc,1\n";
  const auto r = mfsoil::test::mfsoil("compare " + a + " " + b + out, dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("line 5, column 'q': 'abc' is not a finite number"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

// A CSV saved by a spreadsheet on Windows: a UTF-8 byte-order mark and CRLF line ends. It reads as the
// same curve.
TEST(CompareCommand, ReadsCsvWithByteOrderMarkAndCrlf) {
  const auto dir = scratch("compare-bom");
  write_curves(dir / "a", "curves.csv", 10000.0, 0.02);
  std::string text = slurp(dir / "a" / "curves.csv"), crlf = "\xEF\xBB\xBF";
  for (const char ch : text) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  std::ofstream(dir / "b.csv", std::ios::binary) << crlf;
  const auto r = mfsoil::test::mfsoil("compare " + (dir / "a").string() + " " + (dir / "b.csv").string() +
                                          " --at 0.01 --out " + (dir / "cmp").string(),
                                      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| 0.01 | 100.00 | 100.00 | +0.00 % |"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

// Values that once made compare loop without end (an infinite eps1 as the top of the default rows) or
// read without end (a device as a CSV) are refused at once.
TEST(CompareCommand, RefusesCurvesThatAreNotAxialStrainsAndFilesThatAreNot) {
  const auto dir = scratch("compare-inf");
  write_curves(dir / "b", "curves.csv", 1.0, 0.01);
  const std::string b = (dir / "b").string(), out = " --out " + (dir / "cmp").string();
  const struct {
    std::string last_row, args, why;
  } cases[] = {
      {"9,inf,1,1", "", "line 5, column 'eps1': 'inf' is not a finite number"},
      {"9,1e300,1,1", "", "row 4: eps1 = 1e+300 is not an axial strain"},
      {"", " --at 0.01,inf", "--at inf: must lie in (-1, 1)"},
  };
  for (const auto& c : cases) {
    write_curves(dir / "a", "curves.csv", 1.0, 0.01);
    if (!c.last_row.empty()) std::ofstream(dir / "a" / "curves.csv", std::ios::app) << c.last_row << "\n";
    const auto r = mfsoil::test::mfsoil("compare " + (dir / "a").string() + " " + b + c.args + out, dir, 20);
    EXPECT_EQ(r.exit_code, 2) << c.last_row << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.why), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "cmp"));
  }
  const auto r = mfsoil::test::mfsoil("compare /dev/zero " + b + out, dir, 20);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("'/dev/zero': not a regular file"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

}  // namespace
