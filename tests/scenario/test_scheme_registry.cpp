// The registry of schemes (scenario/scheme_registry.hpp): every scheme of the program registers itself
// from its folder, and the framework chooses among them by name only. This executable links the scheme
// libraries as the program does (static libraries), so a registration the linker drops fails here.
#include <gtest/gtest.h>

#include <map>
#include <utility>
#include <stdexcept>
#include <string>

#include "io/config.hpp"
#include "material/material.hpp"
#include "scenario/resources.hpp"
#include "scenario/scenario.hpp"
#include "scenario/scheme_registry.hpp"

namespace mfsoil::scenario {
namespace {

const std::string kConfig = R"(test = "oedometer"
[initial]
e0 = 0.8
[loading]
program = [60]
)";

Scenario read(const std::string& text) { return read_scenario(io::Config::parse(text, "test.toml")); }

std::string failure(const std::string& text) {
  try {
    read(text);
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(SchemeRegistry, EveryMethodOfTheProgramIsRegistered) {
  EXPECT_EQ(scheme_names(), (std::vector<std::string>{"fpm", "homogeneous", "sparc"}));
  for (const std::string& name : scheme_names()) {
    const SchemeRegistration* r = find_scheme(name);
    ASSERT_NE(r, nullptr) << name;
    EXPECT_EQ(r->name, name);
    EXPECT_TRUE(r->make) << name;
  }
  EXPECT_EQ(find_scheme("dem"), nullptr);
}

// The scheme a registration makes is the one it names: the progress line, summary.json and the resource
// estimate take the scheme's own name().
TEST(SchemeRegistry, EachRegistrationMakesItsOwnScheme) {
  const auto material = read(kConfig).make_material();
  for (const std::string& name : scheme_names()) {
    const auto scheme = make_scheme(name, *material, SchemeOptions{}, nullptr);
    ASSERT_NE(scheme, nullptr) << name;
    EXPECT_EQ(scheme->name(), name);
    EXPECT_EQ(find_scheme(name)->linear_system.has_value(), !scheme->linear_solver(100).empty()) << name;
  }
}

TEST(SchemeRegistry, AConfigWithoutMethodRunsTheDefaultOne) {
  EXPECT_EQ(default_scheme(), "sparc");  // docs/scenarios.md
  EXPECT_EQ(read(kConfig).method, "sparc");
  EXPECT_EQ(read("method = \"fpm\"\n" + kConfig).method, "fpm");
}

TEST(SchemeRegistry, AnUnknownMethodIsAnErrorListingTheRegisteredOnes) {
  EXPECT_EQ(failure("method = \"dem\"\n" + kConfig),
            "test.toml:1: key 'method' = \"dem\": must be \"fpm\", \"homogeneous\" or \"sparc\"");
  const auto material = read(kConfig).make_material();
  try {
    make_scheme("dem", *material, SchemeOptions{}, nullptr);
    ADD_FAILURE() << "an unknown method made a scheme";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown method 'dem': give one of fpm, homogeneous, sparc");
  }
}

// How `mfsoil run` takes a config: the scenario, the scheme from its table, then every key must be read.
std::string run_check(const std::string& text) {
  try {
    const io::Config cfg = io::Config::parse(text, "test.toml");
    const Scenario s = read_scenario(cfg);
    const auto material = s.make_material();
    make_scheme(s.method, *material, SchemeOptions{}, s.method_table ? &*s.method_table : nullptr);
    cfg.check_all_keys_used();
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

// The table of the method that runs goes to its scheme, which checks it; the other schemes' tables may
// stay in the file (to switch with --method) and are not checked.
TEST(SchemeRegistry, OnlyTheTableOfTheMethodThatRunsIsRead) {
  const std::map<std::string, std::pair<std::string, std::string>> bad{  // a bad table, the error it gives
      {"sparc", {"[sparc]\ntolerance = 5\n", "key 'sparc.tolerance' = 5: must lie in (0, 1)"}},
      {"fpm", {"[fpm]\nmisspelt = 1\n", "unknown key 'fpm.misspelt'"}},
      {"homogeneous", {"[homogeneous]\nx = 1\n", "key 'homogeneous.x' = 1: the homogeneous scheme has no parameters"}}};
  ASSERT_EQ(bad.size(), scheme_names().size());
  for (const std::string& name : scheme_names()) {
    std::string own, others;
    for (const auto& [method, table] : bad) (method == name ? own : others) += table.first;
    const std::string config = "method = \"" + name + "\"\n" + kConfig;
    const std::string why = run_check(config + own + others);
    EXPECT_NE(why.find(bad.at(name).second), std::string::npos) << name << ": " << why;
    EXPECT_EQ(run_check(config + others), "accepted") << name;
  }
}

TEST(SchemeRegistry, ANameRegisteredTwiceIsRefused) {
  ASSERT_NE(find_scheme("homogeneous"), nullptr);
  SchemeRegistration again = *find_scheme("homogeneous");
  EXPECT_THROW(register_scheme(again), std::logic_error);
  SchemeRegistration second_default = again;
  second_default.name = "second-default";
  second_default.default_method = true;
  EXPECT_THROW(register_scheme(second_default), std::logic_error);
  EXPECT_EQ(scheme_names().size(), 3u);
}

}  // namespace
}  // namespace mfsoil::scenario
