#include "material/registry.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

namespace mfsoil {
namespace {

std::string show(const ParameterValue& v) {
  if (const auto* d = std::get_if<double>(&v)) return fmt::format("{:g}", *d);
  if (const auto* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  if (const auto* s = std::get_if<std::string>(&v)) return fmt::format("\"{}\"", *s);
  const auto& l = std::get<std::vector<double>>(v);
  std::string out = "[";
  for (std::size_t i = 0; i < l.size(); ++i) out += fmt::format("{}{:g}", i ? ", " : "", l[i]);
  return out + "]";
}

const char* kind_name(ParameterInfo::Kind k) {
  switch (k) {
    case ParameterInfo::Kind::number: return "a number";
    case ParameterInfo::Kind::integer: return "a whole number";
    case ParameterInfo::Kind::boolean: return "true or false";
    case ParameterInfo::Kind::text: return "a text";
    case ParameterInfo::Kind::list: return "a list of numbers";
  }
  return "";
}

bool fits(const ParameterInfo& info, const ParameterValue& v) {
  switch (info.kind) {
    case ParameterInfo::Kind::number: return std::holds_alternative<double>(v);
    case ParameterInfo::Kind::integer: {
      const auto* d = std::get_if<double>(&v);
      return d && std::isfinite(*d) && *d == std::floor(*d);
    }
    case ParameterInfo::Kind::boolean: return std::holds_alternative<bool>(v);
    case ParameterInfo::Kind::text: return std::holds_alternative<std::string>(v);
    case ParameterInfo::Kind::list: return std::holds_alternative<std::vector<double>>(v);
  }
  return false;
}

std::string known_names(const LawInfo& law) {
  std::string out;
  for (const ParameterInfo& p : law.parameters) out += (out.empty() ? "" : ", ") + p.name;
  return out.empty() ? "none" : out;
}

std::string known_laws() {
  std::string out;
  for (const LawInfo& l : laws()) {
    out += (out.empty() ? "" : ", ") + l.name;
    for (const Preset& p : l.presets) out += ", " + p.name;
  }
  return out;
}

const ParameterInfo* find_parameter(const LawInfo& law, const std::string& key) {
  for (const ParameterInfo& p : law.parameters)
    if (p.name == key) return &p;
  return nullptr;
}

std::optional<double> to_number(const std::string& text) {
  double v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || ptr != end || text.empty()) return std::nullopt;
  return v;
}

}  // namespace

const std::vector<LawInfo>& laws() {
  static const std::vector<LawInfo> table{barodesy_law(), hypoplasticity_law(), linear_elastic_law(), umat_law()};
  return table;
}

const LawInfo* find_law(const std::string& name, const Preset** preset) {
  for (const LawInfo& l : laws()) {
    if (l.name == name) return &l;
    for (const Preset& p : l.presets)
      if (p.name == name) {
        if (preset) *preset = &p;
        return &l;
      }
  }
  return nullptr;
}

Parameters resolve_parameters(const std::string& name, const Parameters& given) {
  const Preset* preset = nullptr;
  const LawInfo* law = find_law(name, &preset);
  if (!law) throw MaterialError(fmt::format("unknown material '{}' (known: {})", name, known_laws()), "name");
  Parameters out = preset ? preset->values : Parameters{};
  for (const auto& [key, value] : given) {
    const ParameterInfo* info = find_parameter(*law, key);
    if (!info)
      throw MaterialError(fmt::format("unknown {} parameter '{}' (known: {})", law->name, key, known_names(*law)), key);
    if (!fits(*info, value))
      throw MaterialError(fmt::format("{} parameter {} = {}: must be {}", law->name, key, show(value), kind_name(info->kind)),
                          key);
    out[key] = value;
  }
  for (const ParameterInfo& p : law->parameters) {
    if (out.count(p.name)) continue;
    if (!p.fallback)
      throw MaterialError(fmt::format("material '{}' needs parameter '{}'{}", name, p.name,
                                      law->presets.empty() ? "" : fmt::format(" (or use '{}')", law->presets[0].name)),
                          p.name);
    out[p.name] = *p.fallback;
  }
  return out;
}

ParameterValue parse_parameter(const std::string& law_or_preset, const std::string& key, const std::string& text) {
  const LawInfo* law = find_law(law_or_preset);
  if (!law) throw MaterialError(fmt::format("unknown material '{}' (known: {})", law_or_preset, known_laws()), "name");
  const ParameterInfo* info = find_parameter(*law, key);
  if (!info) throw MaterialError(fmt::format("unknown {} parameter '{}' (known: {})", law->name, key, known_names(*law)), key);
  const auto bad = [&] {
    return MaterialError(fmt::format("{} parameter {} = '{}': must be {}", law->name, key, text, kind_name(info->kind)), key);
  };
  switch (info->kind) {
    case ParameterInfo::Kind::number:
    case ParameterInfo::Kind::integer: {
      const auto v = to_number(text);
      if (!v) throw bad();
      return *v;
    }
    case ParameterInfo::Kind::boolean:
      if (text == "true" || text == "1") return true;
      if (text == "false" || text == "0") return false;
      throw bad();
    case ParameterInfo::Kind::text: return text;
    case ParameterInfo::Kind::list: {
      std::vector<double> values;
      if (text.empty()) return values;
      std::size_t start = 0;
      while (true) {
        const std::size_t comma = text.find(',', start);
        const auto v = to_number(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
        if (!v) throw bad();
        values.push_back(*v);
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
      return values;
    }
  }
  throw bad();
}

std::unique_ptr<Material> make_material(const std::string& name, const Parameters& parameters) {
  const Parameters all = resolve_parameters(name, parameters);
  return find_law(name)->make(all);
}

double number(const Parameters& p, const std::string& key) { return std::get<double>(p.at(key)); }
bool flag(const Parameters& p, const std::string& key) { return std::get<bool>(p.at(key)); }
const std::string& text(const Parameters& p, const std::string& key) { return std::get<std::string>(p.at(key)); }
const std::vector<double>& list(const Parameters& p, const std::string& key) {
  return std::get<std::vector<double>>(p.at(key));
}

std::string describe_laws() {
  std::string out;
  for (const LawInfo& law : laws()) {
    out += fmt::format("{}\n  {}\n", law.name, law.summary);
    if (!law.parameters.empty()) out += "  parameters:\n";
    for (const ParameterInfo& p : law.parameters)
      out += fmt::format("    {:<28} {:<6} {:<14} {}\n", p.name, p.unit, p.fallback ? show(*p.fallback) : "required",
                         p.meaning);
    out += "  state variables:\n";
    for (const StateVariable& v : law.state_variables)
      out += fmt::format("    {:<28} {:<6} {}; initially {}\n", v.name, v.unit, v.meaning, v.initial);
    for (const Preset& preset : law.presets) {
      out += fmt::format("  preset {}: {}\n   ", preset.name, preset.summary);
      for (const auto& [key, value] : preset.values) out += fmt::format(" {} = {}", key, show(value));
      out += "\n";
    }
    out += "\n";
  }
  return out;
}

}  // namespace mfsoil
