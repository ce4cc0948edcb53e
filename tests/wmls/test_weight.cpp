// The weight functions of (4.3): the readings documented in docs/wmls.md, continuity at the truncation
// radius (the reason the paper gives for its second term), and the vectorised form the stencil builder
// uses against the scalar one.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "wmls/weight.hpp"

using namespace mfsoil::wmls;

namespace {

TEST(WmlsWeight, EachKindIsItsFormula) {
  const double h = 0.7, r = 0.3, q = r / h;
  // Formulas written out here independently of weight.cpp; identical operations, so equal to 1 ulp-ish.
  EXPECT_NEAR((Weight{WeightKind::truncated_gaussian, 6.0}(r, h)), std::exp(-6.0 * q * q) - std::exp(-6.0), 1e-15);
  EXPECT_NEAR((Weight{WeightKind::exponential, 6.0}(r, h)), std::exp(-6.0 * q) - std::exp(-6.0), 1e-15);
  EXPECT_NEAR((Weight{WeightKind::wendland_c2, 6.0}(r, h)), std::pow(1 - q, 4) * (4 * q + 1), 1e-15);
  EXPECT_NEAR((Weight{WeightKind::truncated_gaussian, 2.0}(r, h)), std::exp(-2.0 * q * q) - std::exp(-2.0), 1e-15);
}

// The literal (4.3), exp(-gamma r/h) - exp(-gamma/h), jumps at r = h unless h = 1; both our kinds vanish
// there continuously. Tolerance: the slope of the steepest weight (gamma = 6) times the step 1e-9 h.
TEST(WmlsWeight, ContinuousAtTheTruncationRadiusAndZeroBeyond) {
  for (const WeightKind kind : {WeightKind::truncated_gaussian, WeightKind::exponential, WeightKind::wendland_c2}) {
    const Weight w{kind, 6.0};
    for (double h : {0.01, 1.0, 3.0}) {
      EXPECT_NEAR(w(h * (1 - 1e-9), h), 0.0, 1e-8) << name(kind) << " h " << h;
      EXPECT_EQ(w(h, h), 0.0) << name(kind);
      EXPECT_EQ(w(2 * h, h), 0.0) << name(kind);
      EXPECT_GT(w(0.5 * h, h), 0.0) << name(kind);
      // decreasing in r: the nearer neighbour always weighs more
      double last = w(0.0, h);
      for (int i = 1; i < 100; ++i) {
        const double now = w(h * i / 100.0, h);
        EXPECT_LT(now, last) << name(kind) << " r/h " << i / 100.0;
        last = now;
      }
    }
  }
}

TEST(WmlsWeight, VectorisedEqualsScalarToAFewUlp) {
  for (const WeightKind kind : {WeightKind::truncated_gaussian, WeightKind::exponential, WeightKind::wendland_c2}) {
    const Weight w{kind, 6.0};
    std::vector<double> q2, q;
    for (int i = 0; i <= 130; ++i) q.push_back(i / 100.0);  // inside, at and beyond the support
    q.push_back(std::nan(""));
    for (double x : q) q2.push_back(x * x);
    w.of_squared_ratios(q2);
    const double cut = std::exp(-6.0);
    for (std::size_t i = 0; i < q.size(); ++i) {
      // Eigen's SIMD exp is within 1-2 ulp of libm's: 1e-15 absolute on weights <= 1.
      EXPECT_NEAR(q2[i], w.of_ratio(q[i], cut), 1e-15) << name(kind) << " q " << q[i];
      if (!(q[i] < 1.0)) {
        EXPECT_EQ(q2[i], 0.0) << name(kind) << " q " << q[i];
      }
    }
  }
}

TEST(WmlsWeight, NamesRoundTripAndUnknownNamesAreRejected) {
  for (const WeightKind kind : {WeightKind::truncated_gaussian, WeightKind::exponential, WeightKind::wendland_c2}) {
    EXPECT_EQ(weight_kind_from_name(name(kind)), kind);
  }
  EXPECT_THROW(weight_kind_from_name("gauss"), std::invalid_argument);
}

}  // namespace
