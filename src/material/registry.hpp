// The laws mfsoil knows, by name: each law declares itself (its parameters with units and defaults,
// its state variables, its presets, how it is built) in its own file, and the one table in
// registry.cpp lists them. A new law: a class implementing Material, a `LawInfo <law>_law()` beside it,
// one line in that table. `mfsoil materials` prints the table.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "material/material.hpp"

namespace mfsoil {

struct ParameterInfo {
  enum class Kind { number, integer, boolean, text, list };
  std::string name;
  Kind kind = Kind::number;
  std::string unit;     // "kPa", "-", "deg", "path"
  std::string meaning;  // one line
  std::optional<ParameterValue> fallback;  // the default; none: the parameter is required
};

// A named parameter set of a law, e.g. barodesy's Hostun sand.
struct Preset {
  std::string name;
  std::string summary;
  Parameters values;
};

struct LawInfo {
  std::string name;
  std::string summary;  // one line: what the law is, and its source
  std::vector<ParameterInfo> parameters;
  std::vector<StateVariable> state_variables;  // as the law declares them (a UMAT's in words)
  std::vector<Preset> presets;
  // Builds the law from a complete parameter set (every parameter present, of its declared kind);
  // checks the ranges, throwing MaterialError with the key.
  std::function<std::unique_ptr<Material>(const Parameters&)> make;
};

const std::vector<LawInfo>& laws();

// The law registered as `name`, or whose preset `name` is (then *preset points to it); nullptr if none.
const LawInfo* find_law(const std::string& name, const Preset** preset = nullptr);

// The complete parameter set of law or preset `name`: the preset's values, then `given`, then the
// defaults. Throws MaterialError naming an unknown name, an unknown, missing or mistyped parameter.
Parameters resolve_parameters(const std::string& name, const Parameters& given);

// A parameter's value from the text of the command line (--param K=V, --umat-props a,b): a number, a
// whole number, true/false (or 1/0), any text, or comma-separated numbers, as the law declares K.
// Throws MaterialError naming K.
ParameterValue parse_parameter(const std::string& law_or_preset, const std::string& key, const std::string& text);

// Typed reads of a complete parameter set (after resolve_parameters): the law's makers use them.
double number(const Parameters& p, const std::string& key);
bool flag(const Parameters& p, const std::string& key);
const std::string& text(const Parameters& p, const std::string& key);
const std::vector<double>& list(const Parameters& p, const std::string& key);

// The listing of `mfsoil materials`: every law with its parameters (unit, default), state variables and
// presets.
std::string describe_laws();

// The laws of the table, each declared in its own file.
LawInfo barodesy_law();
LawInfo hypoplasticity_law();
LawInfo linear_elastic_law();
LawInfo umat_law();

}  // namespace mfsoil
