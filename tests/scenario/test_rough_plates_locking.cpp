// A nearly incompressible elastic sample between rough plates does not lock: its q follows an
// independent finite-element solution, with either balance and either method. What locked: the
// staggered balance's edges to the bonded plate points, which have no equation of their own, took
// those points' one-sided volume change into their trace (scenario/staggered_balance.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "../sample_profile.hpp"

namespace mfsoil {
namespace {

// The shipped example's 273-point sample as a linear-elastic solid (E = 50 MPa, nu = 0.49) between
// rough plates, 10 steps of 5e-4 to eps1 = 0.005. The reference: `bench/fe_reference --law
// linear-elastic --E 5e4 --nu 0.49 --bbar --strain-increment 5e-4 --eps1-max 0.005`, q = 296.51 kPa on
// 64 x 128 Q9/P1 elements (296.56 on 16 x 32, and full integration 296.79 on 64 x 128: the limit within
// 0.1 %). Measured on 273 points (q_virial, kPa), SPARC and FPM alike: collocated 297.1, staggered 284.4
// (-4.1 %; 294.5 when its plate points took the extension of the points' stresses rather than the mean
// of their edges, which enter q_virial with their volumes); before the fix the staggered balance gave
// 451.9 (+52 %), with the edges' own trace 520.6. The bar, 5 %, lies about this cloud's own error for a
// compressible solid (nu = 0.3: 254.3 and 251.9 against the elements' 263.9, -3.6 % and -4.5 %) and far
// below the locked 52 %.
void expect_no_locking(const std::string& method, bool staggered) {
  double q_virial = std::nan("");
  const scenario::RunResult r = test_support::run_example_in_process(
      method, "triaxial.toml",
      {{"loading.plates", "rough"},
       {"loading.eps1_max", "0.005"},
       {"time.strain_increment", "5e-4"},
       {"material.name", "\"linear-elastic\""},
       {"material.E", "5e4"},
       {"material.nu", "0.49"},
       {method + ".balance", staggered ? "\"staggered\"" : "\"collocated\""}},
      [&](const scenario::Simulation& s) { q_virial = s.measurement().sigma1_virial - s.measurement().sigma3; });
  ASSERT_EQ(r.status, scenario::RunStatus::complete) << r.message;
  constexpr double kElements = 296.51;
  std::printf("%s, %s balance, nu = 0.49, rough plates, eps1 = 0.005: q_virial %.2f kPa (elements %.2f: %+.2f %%)\n",
              method.c_str(), staggered ? "staggered" : "collocated", q_virial, kElements,
              100 * (q_virial / kElements - 1));
  EXPECT_NEAR(q_virial, kElements, 0.05 * kElements);
}

TEST(RoughPlatesLocking, SparcsCollocatedBalanceFollowsTheFiniteElements) { expect_no_locking("sparc", false); }
TEST(RoughPlatesLocking, SparcsStaggeredBalanceFollowsTheFiniteElements) { expect_no_locking("sparc", true); }
TEST(RoughPlatesLocking, FpmsCollocatedBalanceFollowsTheFiniteElements) { expect_no_locking("fpm", false); }
TEST(RoughPlatesLocking, FpmsStaggeredBalanceFollowsTheFiniteElements) { expect_no_locking("fpm", true); }

}  // namespace
}  // namespace mfsoil
