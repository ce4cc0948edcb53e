#include "scenario/material_config.hpp"

#include <fmt/format.h>

#include <charconv>

#include "material/registry.hpp"

namespace mfsoil::scenario {

MaterialChoice read_material(const io::Config& t) {
  MaterialChoice choice;
  choice.name = t.string("name", choice.name);
  const LawInfo* law = find_law(choice.name);
  Parameters given;
  for (const std::string& key : t.keys()) {
    if (key == "name") continue;
    // Into the law's own list: a conditional with an empty vector would copy it into a temporary that
    // is gone after the loop (found by AddressSanitizer).
    const ParameterInfo* info = nullptr;
    if (law)
      for (const ParameterInfo& p : law->parameters)
        if (p.name == key) info = &p;
    if (!info) {
      given[key] = 0.0;  // resolve_parameters names it
      continue;
    }
    switch (info->kind) {
      case ParameterInfo::Kind::number:
      case ParameterInfo::Kind::integer: given[key] = t.number(key); break;
      case ParameterInfo::Kind::boolean: given[key] = t.boolean(key, false); break;
      case ParameterInfo::Kind::text: given[key] = t.string(key); break;
      case ParameterInfo::Kind::list: {
        std::vector<double> values;
        for (const std::string& item : t.items(key)) {
          double v = 0;
          const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
          if (ec != std::errc() || ptr != item.data() + item.size()) t.fail(key, "must be a list of numbers");
          values.push_back(v);
        }
        given[key] = values;
        break;
      }
    }
  }
  try {  // reject a bad parameter set here, where its line is known
    choice.parameters = make_material(choice.name, given)->parameters();
  } catch (const MaterialError& e) {
    t.fail(!e.key().empty() && t.contains(e.key()) ? e.key() : "name", e.what());
  }
  return choice;
}

}  // namespace mfsoil::scenario
