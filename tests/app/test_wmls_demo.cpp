// `mfsoil wmls-demo` (Sect. 4.2), run as a program: the CSV layout, the fit against an independent
// answer, and the one-line errors that leave no file behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "cli.hpp"

namespace {

namespace fs = std::filesystem;
using namespace mfsoil::test;

// The quartic through the five points of Sect. 4.2, from a Vandermonde solve in long double (independent
// of the WMLS code), and its derivatives.
struct Quartic {
  long double c[5];
  Quartic() {
    const long double x[5] = {0.5L, 1.6L, 2.4L, 3.2L, 3.8L}, f[5] = {-0.6L, 0.0L, -0.2L, 2.0L, 3.4L};
    long double a[5][6];
    for (int i = 0; i < 5; ++i) {
      for (int j = 0; j < 5; ++j) a[i][j] = std::pow(x[i], static_cast<long double>(j));
      a[i][5] = f[i];
    }
    for (int k = 0; k < 5; ++k)  // Gauss elimination; the Vandermonde matrix needs no pivoting here
      for (int i = k + 1; i < 5; ++i) {
        const long double m = a[i][k] / a[k][k];
        for (int j = k; j < 6; ++j) a[i][j] -= m * a[k][j];
      }
    for (int i = 4; i >= 0; --i) {
      long double s = a[i][5];
      for (int j = i + 1; j < 5; ++j) s -= a[i][j] * c[j];
      c[i] = s / a[i][i];
    }
  }
  double d(int order, double x) const {
    long double s = 0;
    for (int j = order; j < 5; ++j) {
      long double t = c[j];
      for (int q = 0; q < order; ++q) t *= j - q;
      s += t * std::pow(static_cast<long double>(x), static_cast<long double>(j - order));
    }
    return static_cast<double>(s);
  }
};

TEST(WmlsDemo, WritesTwoHundredEquallySpacedRowsWithHeader) {
  const fs::path d = scratch("layout");
  const auto r = mfsoil::test::mfsoil("wmls-demo --degree 2 --h 3 --out " + (d / "f.csv").string(), d);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = read_csv(d / "f.csv");
  const auto& rows = csv.rows;
  EXPECT_EQ(csv.header, (std::vector<std::string>{"x", "value", "d1", "d2"}));
  ASSERT_EQ(rows.size(), 200u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 4u);
    EXPECT_NEAR(rows[i][0], 0.5 + 3.3 * static_cast<double>(i) / 199.0, 1e-14);
  }
  fs::remove_all(d);
}

// With degree 4 the five points determine the fit whenever all have positive weight (h > 3.3 for
// every x), so the WMLS curve is the interpolating quartic, whatever the weight's shape.
TEST(WmlsDemo, DegreeFourWithAllPointsInsideIsTheInterpolatingQuartic) {
  const fs::path d = scratch("quartic");
  const auto r = mfsoil::test::mfsoil("wmls-demo --degree 4 --h 5 --out " + (d / "q.csv").string(), d);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = read_csv(d / "q.csv").rows;
  ASSERT_EQ(rows.size(), 200u);
  const Quartic q;
  for (const auto& row : rows) {
    // Rounding: stencils of condition < 1e6 on O(1..100) values, written with 17 digits: 1e-8.
    EXPECT_NEAR(row[1], q.d(0, row[0]), 1e-8) << "x = " << row[0];
    EXPECT_NEAR(row[2], q.d(1, row[0]), 1e-8) << "x = " << row[0];
    EXPECT_NEAR(row[3], q.d(2, row[0]), 1e-7) << "x = " << row[0];
  }
  fs::remove_all(d);
}

// Each bad input names what is wrong in one line: the option, and for a smoothing length too small for
// the degree the point count the basis needs.
TEST(WmlsDemo, BadInputGivesOneLineErrorExitTwoAndNoFile) {
  const fs::path d = scratch("bad");
  const std::vector<std::pair<std::string, std::string>> cases{
      {"--degree -1 --h 3", "--degree must be >= 0"},
      {"--degree 2 --h 0", "--h must be a finite number > 0"},
      {"--degree 2 --h -1", "--h must be a finite number > 0"},
      {"--degree 2 --h abc", "--h"},
      {"--degree 5 --h 3", "needs at least 6 points; the example has 5"},  // too few points for the degree
      {"--degree 3 --h 1", "--h 1 is too small for degree 3"},              // too few points inside h
      {"--degree 2 --h 3 --gamma 0", "--gamma"},
      {"--degree 2 --h 3 --weight gauss", "unknown weight 'gauss'"},
      {"--degree 2 --h 3 --figure " + (d / "bad.svg").string() + " --figure-h 3,0", "--figure-h"},
      {"--degree 2 --h 3 --figure " + (d / "bad.svg").string() + " --figure-h 3,1.5", "--figure-h 1.5 is too small"},
  };
  for (const auto& [args, expected] : cases) {
    const fs::path out = d / "bad.csv";
    const auto r = mfsoil::test::mfsoil("wmls-demo " + args + " --out " + out.string(), d);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find("error"), std::string::npos) << args << ": " << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(files_in(d), std::vector<std::string>{}) << args << ": no file, partial or not, may be left";
  }
  fs::remove_all(d);
}

// The figure of Sect. 4.2: both degrees, every h, the weights and the data points.
TEST(WmlsDemo, FigureLikeFig3HasBothDegreesEveryHAndTheWeights) {
  const fs::path d = scratch("figure");
  const auto r = mfsoil::test::mfsoil("wmls-demo --degree 3 --h 4 --out " + (d / "f.csv").string() + " --figure " +
                                          (d / "f.svg").string() + " --figure-h 3,5,8",
                                      d);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "f.csv"));
  const std::string svg = slurp(d / "f.svg");
  for (const std::string text : {"(a) degree 2: approximation", "(b) degree 3: approximation", "(a) degree 2: weight",
                                 "(b) degree 3: second derivative", "h = 3", "h = 5", "h = 8", "data"}) {
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  }
  fs::remove_all(d);
}

// The CSV of one degree and h is the corresponding curve of the figure's fits: a larger h smooths, so the
// fit's second derivative varies less over x for h = 10 than for h = 3 (the point of Fig. 3).
TEST(WmlsDemo, LargerSmoothingLengthGivesSmootherFit) {
  const fs::path d = scratch("smooth");
  auto spread = [&](const std::string& h) {
    const auto r = mfsoil::test::mfsoil("wmls-demo --degree 3 --h " + h + " --out " + (d / "s.csv").string(), d);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    double lo = 1e300, hi = -1e300;
    for (const auto& row : read_csv(d / "s.csv").rows) {
      lo = std::min(lo, row[3]);
      hi = std::max(hi, row[3]);
    }
    return hi - lo;
  };
  EXPECT_LT(spread("10"), 0.5 * spread("3"));
  fs::remove_all(d);
}

}  // namespace
