// The UMAT adapter with the UMATs of tests/umat: the argument list as Abaqus/Standard fills it, the
// agreement of a Fortran and a C linear elasticity and of a Fortran barodesy with the built-in laws, and
// every way a UMAT can fail (a library that is missing, not a shared object or without umat_, a UMAT
// that rejects its PROPS or STATEV with STOP or exit(), returns NaN, asks for PNEWDT < 1, or crashes),
// each a MaterialError naming the library, the point and the step while this process goes on.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "material/barodesy.hpp"
#include "material/linear_elastic.hpp"
#include "material/registry.hpp"
#include "material/umat.hpp"
#include "tensors.hpp"

namespace mfsoil {
namespace {

using test::random_symmetric;

std::string library(const std::string& name) { return std::string(MFSOIL_UMAT_DIR) + "/lib" + name + ".so"; }

Umat make(const std::string& name, std::vector<double> props, std::vector<double> statev = {}, int void_slot = 0,
          const std::string& isolation = "process") {
  UmatSettings s;
  s.library = library(name);
  s.umat_name = "TEST-" + name;
  s.props = std::move(props);
  s.statev = std::move(statev);
  s.void_ratio_statev = void_slot;
  s.isolation = isolation;
  return Umat(s);
}

std::vector<double> initial(const Material& m, const Tensor& T, double e) {
  std::vector<double> q(m.state_size());
  m.initial_state(T, e, q);
  return q;
}

// The message of the MaterialError f throws, or "none".
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const MaterialError& e) {
    return e.what();
  }
  return "none";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(Umat, TheArgumentListIsFilledAsAbaqusStandardDoes) {
  const Umat m = make("echo_c", {42.0}, std::vector<double>(60, 0.0));
  const Tensor T = -100.0 * Tensor::Identity();
  const std::vector<double> q = initial(m, T, 0.7);
  Increment in;
  in.stress = T;
  in.void_ratio = 0.7;
  in.variables = q;
  in.strain = 1e-3 * random_symmetric(1);
  in.spin = Tensor::Zero();
  in.spin(0, 1) = 2e-3, in.spin(1, 0) = -2e-3;
  in.dt = 0.25;
  in.time = {1.5, 4.0, 3, 17};
  in.point = 6;
  IncrementResult out;
  m.increment(in, out);
  const std::vector<double>& s = out.variables;  // STATEV 1..60, then STRAN and DFGRD
  for (int k = 0; k < 6; ++k) {  // DSTRAN in Voigt order with engineering shears
    const auto i = kSymIndex[static_cast<std::size_t>(k)];
    EXPECT_DOUBLE_EQ(s[static_cast<std::size_t>(k)], in.strain(i[0], i[1]) * (k < 3 ? 1 : 2)) << k;
    EXPECT_DOUBLE_EQ(s[6 + static_cast<std::size_t>(k)], 0.0);  // STRAN: nothing yet
  }
  EXPECT_DOUBLE_EQ(s[12], 1.5);
  EXPECT_DOUBLE_EQ(s[13], 4.0);
  EXPECT_DOUBLE_EQ(s[14], 0.25);
  // DROT: Hughes-Winget of W dt, orthogonal, column-major; DFGRD0 = I, DFGRD1 = the increment of L dt.
  Tensor drot, f0, f1;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      drot(i, j) = s[15 + static_cast<std::size_t>(i + 3 * j)];
      f0(i, j) = s[24 + static_cast<std::size_t>(i + 3 * j)];
      f1(i, j) = s[33 + static_cast<std::size_t>(i + 3 * j)];
    }
  EXPECT_LT((drot * drot.transpose() - Tensor::Identity()).norm(), 1e-15);
  EXPECT_NEAR(drot(0, 1), 2e-3, 1e-8);  // to first order I + W dt
  EXPECT_LT((f0 - Tensor::Identity()).norm(), 1e-15);
  const Tensor L = in.strain + in.spin;
  Tensor expL = Tensor::Identity(), term = Tensor::Identity();  // exp(L dt) by its series
  for (int k = 1; k < 12; ++k) expL += (term = term * L / k);
  EXPECT_LT((f1 - expL).norm(), 1e-15);
  const double expected[] = {7, 1, 1, 1, 3, 1, 1, 0, 17, 3, 3, 6, 60, 1, 42};
  for (std::size_t k = 0; k < std::size(expected); ++k) EXPECT_DOUBLE_EQ(s[42 + k], expected[k]) << 42 + k;
  EXPECT_GE(s[57], 1e30);                    // PNEWDT: "a large value"
  EXPECT_DOUBLE_EQ(s[58], 80);               // CMNAME blank-padded to 80
  EXPECT_DOUBLE_EQ(s[59], 11);               // the last non-blank character of "TEST-echo_c"
  // STRAN and DFGRD are carried to the next call: the strain so far (rotated), the gradient.
  std::vector<double> after = out.variables;
  in.variables = after;
  m.increment(in, out);
  for (int k = 0; k < 6; ++k) {
    const auto i = kSymIndex[static_cast<std::size_t>(k)];
    const Tensor E = drot * in.strain * drot.transpose();
    EXPECT_NEAR(out.variables[6 + static_cast<std::size_t>(k)], E(i[0], i[1]) * (k < 3 ? 1 : 2), 1e-15) << k;
  }
}

TEST(Umat, LinearElasticityInFortranAndCAgreesWithTheBuiltInLaw) {
  // Hooke's law is linear: the UMAT's exact update and the built-in law's Euler step coincide, so stress
  // and DDSDDE (with its engineering shear columns) agree to rounding, with shear and spin.
  const LinearElastic builtin(LinearElasticParameters::with({{"E", 3e4}, {"nu", 0.3}}));
  const Tensor T = -120.0 * Tensor::Identity() + 20 * random_symmetric(2);
  for (const std::string lib : {"linear_elastic_f", "linear_elastic_c"}) {
    for (const std::string isolation : {"process", "none"}) {
      const Umat m = make(lib, {3e4, 0.3}, {}, 0, isolation);
      const std::vector<double> q = initial(m, T, 0.7);
      const Tensor D = random_symmetric(3);
      const PointState s{q, 1e-3, 0};
      Tensor H;
      const Jacobian6 J = m.stress_rate_tangent(T, D, 0.7, s, &H);
      Tensor H_builtin;
      const Jacobian6 J_builtin = builtin.stress_rate_tangent(T, D, 0.7, &H_builtin);
      EXPECT_LT(norm(H - H_builtin), 1e-10 * norm(H_builtin)) << lib << " " << isolation;
      EXPECT_LT((J - J_builtin).norm(), 1e-12 * J_builtin.norm()) << lib << " " << isolation;
    }
  }
}

TEST(Umat, BarodesyInFortranAgreesWithTheBuiltInLaw) {
  // The secant over an increment of 1e-8 strain is the rate to O(1e-8 |dH/dT|) ~ 1e-6, the DDSDDE dH/dD
  // to the central differences of the UMAT (~1e-10), and STATEV(1) receives the point's void ratio (a
  // different e, a different rate).
  const Barodesy builtin(BarodesyParameters::hostun());
  std::vector<double> props;
  for (const auto& [k, v] : BarodesyParameters::hostun().as_map()) props.push_back(v);  // c1..c6, e_c0 in order
  const Umat m = make("barodesy_f", props, {0.0, 7.0}, 1);
  const Tensor T = -150.0 * Tensor::Identity() + 30 * random_symmetric(4), D = random_symmetric(5);
  const std::vector<double> q = initial(m, T, 0.7);
  ASSERT_EQ(q.size(), 1u + 6 + 9);  // STATEV(2), stran, dfgrd
  EXPECT_DOUBLE_EQ(q[0], 7.0);
  for (const double e : {0.65, 0.8}) {
    Tensor H;
    const Jacobian6 J = m.stress_rate_tangent(T, D, e, {q, 1e-8 / norm(D), 0}, &H);
    Tensor H_builtin;
    const Jacobian6 J_builtin = builtin.stress_rate_tangent(T, D, e, &H_builtin);
    std::printf("e = %.2f: secant vs rate %.1e, DDSDDE vs dH/dD %.1e (relative)\n", e, norm(H - H_builtin) / norm(H_builtin),
                (J - J_builtin).norm() / J_builtin.norm());
    EXPECT_LT(norm(H - H_builtin), 1e-5 * norm(H_builtin)) << e;
    EXPECT_LT((J - J_builtin).norm(), 1e-7 * J_builtin.norm()) << e;
  }
  // STATEV(2) comes back as the UMAT left it.
  std::vector<double> next(q.size());
  m.advance_state(T, D, Tensor::Zero(), 0.7, {q, 1e-4, 0}, next);
  EXPECT_DOUBLE_EQ(next[0], 7.0);
}

TEST(Umat, ALibraryThatCannotBeLoadedIsNamed) {
  const auto dir = std::filesystem::temp_directory_path() / ("mfsoil-umat-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "libtext.so") << "not a shared object\n";
  for (const auto& [path, why] : std::vector<std::pair<std::string, std::string>>{
           {(dir / "libmissing.so").string(), "does not exist"},
           {(dir / "libtext.so").string(), "cannot be loaded"},
           {library("no_umat_c"), "exports no umat_"}}) {
    for (const std::string isolation : {"process", "none"}) {
      UmatSettings s;
      s.library = path;
      s.isolation = isolation;
      try {
        Umat m(s);
        ADD_FAILURE() << path << " was loaded";
      } catch (const MaterialError& e) {
        EXPECT_EQ(e.key(), "library");
        EXPECT_TRUE(contains(e.what(), path) && contains(e.what(), why)) << e.what();
      }
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(Umat, RejectedCountsAreReportedFromTheCheckOfTheInitialState) {
  // The Fortran UMAT stops (STOP 1 after a message on unit 0) on NPROPS = 3, the C one calls exit(2) on
  // NSTATV != 2: the check of the initial state reports either, with the UMAT's last line, the library,
  // the point and the step, and the worker's end leaves this process running.
  const Tensor T = -100.0 * Tensor::Identity();
  const Umat stops = make("linear_elastic_f", {1e4, 0.3, 1.0});
  const auto a = stops.inadmissible(T, 0.7, initial(stops, T, 0.7));
  ASSERT_TRUE(a);
  EXPECT_TRUE(contains(a->what(), library("linear_elastic_f")) && contains(a->what(), "NPROPS = 3, expected 2") &&
              contains(a->what(), "at point 0 (NOEL 1), step 1"))
      << a->what();
  const Umat exits = make("exit_c", {}, {1.0, 2.0, 3.0});
  const auto b = exits.inadmissible(T, 0.7, initial(exits, T, 0.7));
  ASSERT_TRUE(b);
  EXPECT_TRUE(contains(b->what(), "NSTATV = 3, expected 2") && contains(b->what(), "ended with exit status 2")) << b->what();
  // Counts the UMATs accept pass the check.
  const Umat fine = make("linear_elastic_f", {1e4, 0.3});
  EXPECT_FALSE(fine.inadmissible(T, 0.7, initial(fine, T, 0.7)));
}

TEST(Umat, NaNPnewdtAndCrashesAreMaterialErrorsNamingLibraryPointAndStep) {
  const Tensor T = -100.0 * Tensor::Identity(), D = -Tensor::Identity();
  {
    const Umat m = make("nan_c", {});
    m.set_time({0.0, 0.0, 2, 9});
    const std::vector<double> q = initial(m, T, 0.7);
    m.stress_rate(T, D, 0.7, {q, 1e-3, 4});
    m.stress_rate(T, D, 0.7, {q, 1e-3, 4});
    const std::string why = error_of([&] { m.stress_rate(T, D, 0.7, {q, 1e-3, 4}); });  // the 3rd call
    EXPECT_TRUE(contains(why, library("nan_c")) && contains(why, "non-finite STRESS") &&
                contains(why, "at point 4 (NOEL 5), step 9 (KSTEP 2, KINC 9)"))
        << why;
  }
  {
    const Umat m = make("pnewdt_c", {});
    const std::vector<double> q = initial(m, T, 0.7);
    const std::string why = error_of([&] { m.stress_rate(T, D, 0.7, {q, 1e-3, 0}); });
    EXPECT_TRUE(contains(why, "asks for a shorter increment (PNEWDT = 0.5)")) << why;
  }
  {
    const Umat m = make("crash_c", {});
    const std::vector<double> q = initial(m, T, 0.7);
    m.stress_rate(T, D, 0.7, {q, 1e-3, 0});
    m.stress_rate(T, D, 0.7, {q, 1e-3, 0});
    const std::string why = error_of([&] { m.stress_rate(T, D, 0.7, {q, 1e-3, 3}); });
    EXPECT_TRUE(contains(why, library("crash_c")) && contains(why, "signal 11") && contains(why, "at point 3")) << why;
    // A worker that has ended stays ended: every later call says why.
    EXPECT_TRUE(contains(error_of([&] { m.stress_rate(T, D, 0.7, {q, 1e-3, 0}); }), "signal 11"));
  }
}

TEST(Umat, SettingsAreCheckedNamingTheirKey) {
  const auto key_of = [](const Parameters& p) {
    try {
      make_material("umat", p);
    } catch (const MaterialError& e) {
      return e.key();
    }
    return std::string("accepted");
  };
  const std::string lib = library("linear_elastic_c");
  EXPECT_EQ(key_of({}), "library");
  EXPECT_EQ(key_of({{"library", lib}, {"void_ratio_statev", 2.0}, {"statev", std::vector<double>{1.0}}}),
            "void_ratio_statev");
  EXPECT_EQ(key_of({{"library", lib}, {"void_ratio_statev", 0.5}}), "void_ratio_statev");
  EXPECT_EQ(key_of({{"library", lib}, {"isolation", std::string("thread")}}), "isolation");
  EXPECT_EQ(key_of({{"library", lib}, {"umat_name", std::string(81, 'x')}}), "umat_name");
  EXPECT_EQ(key_of({{"library", lib}, {"props", std::vector<double>{1e4, 0.3}}}), "accepted");
}

}  // namespace
}  // namespace mfsoil
