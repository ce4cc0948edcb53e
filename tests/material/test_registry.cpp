// The registry of laws: every law by name, its parameters read by their declared kinds, defaults filled
// in, and every error carrying the key it concerns.
#include <gtest/gtest.h>

#include "material/registry.hpp"

namespace mfsoil {
namespace {

TEST(Registry, ListsThreeBuiltInLawsAndTheUmat) {
  std::vector<std::string> names;
  for (const LawInfo& l : laws()) names.push_back(l.name);
  EXPECT_EQ(names, (std::vector<std::string>{"barodesy", "hypoplasticity", "linear-elastic", "umat"}));
  const Preset* preset = nullptr;
  EXPECT_EQ(find_law("hostun", &preset)->name, "barodesy");
  EXPECT_EQ(preset->name, "hostun");
  EXPECT_EQ(find_law("hypoplasticity-hostun")->name, "hypoplasticity");
  EXPECT_EQ(find_law("granite"), nullptr);
  // Every parameter of every law is in the listing, with its unit and default or "required".
  const std::string text = describe_laws();
  for (const LawInfo& l : laws())
    for (const ParameterInfo& p : l.parameters) EXPECT_NE(text.find(p.name), std::string::npos) << p.name;
  EXPECT_NE(text.find("h_s                          kPa    required"), std::string::npos) << text;
  EXPECT_NE(text.find("preset hypoplasticity-hostun"), std::string::npos);
}

TEST(Registry, ResolvesPresetsAndDefaultsAndNamesWhatIsWrong) {
  const Parameters hostun = resolve_parameters("hypoplasticity-hostun", {{"m_R", 4.0}});
  EXPECT_EQ(std::get<double>(hostun.at("phi_c")), 31.0);
  EXPECT_EQ(std::get<double>(hostun.at("m_R")), 4.0);
  EXPECT_EQ(std::get<bool>(hostun.at("intergranular_strain")), true);
  const auto key_of = [](const std::string& name, const Parameters& p) {
    try {
      make_material(name, p);
    } catch (const MaterialError& e) {
      return e.key();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(key_of("granite", {}), "name");
  EXPECT_EQ(key_of("hostun", {{"c7", 1.0}}), "c7");                          // unknown
  EXPECT_EQ(key_of("barodesy", {{"c1", -1.7}}), "c2");                      // the first missing
  EXPECT_EQ(key_of("hostun", {{"c3", std::string("x")}}), "c3");            // wrong kind
  EXPECT_EQ(key_of("hostun", {{"c3", 1.5}}), "c3");                         // out of range
  EXPECT_EQ(key_of("linear-elastic", {{"nu", 0.5}}), "nu");
  EXPECT_EQ(key_of("hypoplasticity-hostun", {{"intergranular_strain", 1.0}}), "intergranular_strain");
  EXPECT_EQ(key_of("umat", {{"void_ratio_statev", 1.5}}), "void_ratio_statev");  // not whole
  EXPECT_EQ(key_of("hypoplasticity-hostun", {{"chi", 3.0}}), "accepted");
}

TEST(Registry, ParsesCommandLineTextByTheDeclaredKind) {
  EXPECT_EQ(std::get<double>(parse_parameter("hostun", "c5", "-4000")), -4000);
  EXPECT_EQ(std::get<bool>(parse_parameter("hypoplasticity", "intergranular_strain", "false")), false);
  EXPECT_EQ(std::get<bool>(parse_parameter("hypoplasticity", "intergranular_strain", "1")), true);
  EXPECT_EQ(std::get<std::string>(parse_parameter("umat", "library", "a b.so")), "a b.so");
  EXPECT_EQ(std::get<std::vector<double>>(parse_parameter("umat", "props", "1,2.5,-3e2")),
            (std::vector<double>{1, 2.5, -300}));
  EXPECT_TRUE(std::get<std::vector<double>>(parse_parameter("umat", "statev", "")).empty());
  for (const auto& [law, key, text] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"hostun", "c5", "abc"}, {"hypoplasticity", "intergranular_strain", "yes"}, {"umat", "props", "1,,2"},
           {"hostun", "c9", "1"}}) {
    try {
      parse_parameter(law, key, text);
      ADD_FAILURE() << key << " = " << text << " accepted";
    } catch (const MaterialError& e) {
      EXPECT_EQ(e.key(), key);
    }
  }
}

}  // namespace
}  // namespace mfsoil
