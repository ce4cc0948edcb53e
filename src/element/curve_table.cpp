#include "element/curve_table.hpp"

#include <fmt/format.h>

namespace mfsoil::element {
namespace {
constexpr const char* kSym[6] = {"11", "22", "33", "12", "13", "23"};
}

std::vector<std::string> state_columns(const Material& m) {
  std::vector<std::string> names;
  for (const StateVariable& v : m.own_state_variables()) {
    if (v.kind == StateVariable::Kind::scalar) names.push_back(v.name);
    if (v.kind == StateVariable::Kind::symmetric_tensor)
      for (const char* c : kSym) names.push_back(fmt::format("{}_{}", v.name, c));
    if (v.kind == StateVariable::Kind::tensor)
      for (int k = 0; k < 9; ++k) names.push_back(fmt::format("{}_{}{}", v.name, k / 3 + 1, k % 3 + 1));
  }
  return names;
}

io::Table curve_table(const ElementResult& r, const Material& m, const std::string& kind) {
  const bool has_ec = m.critical_void_ratio(-Tensor::Identity()).has_value();
  const bool shear = kind == "simple-shear", mixed = kind == "mixed";
  std::vector<std::string> names{"step", "phase", "time", "eps1", "eps1_log", "eps_v", "sigma1", "sigma2",
                                 "sigma3", "q",    "p",     "e"};
  if (has_ec) names.push_back("e_c");
  if (shear) names.insert(names.end(), {"gamma", "tau"});
  if (mixed) {
    for (int k = 3; k < 6; ++k) names.push_back(fmt::format("sigma{}", kSym[k]));
    for (const char* c : kSym) names.push_back(fmt::format("eps{}", c));
  }
  const std::vector<std::string> state = state_columns(m);
  names.insert(names.end(), state.begin(), state.end());
  io::Table t(names);
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    const ElementState& s = r.states[i];
    const ElementRow o = observe(s);
    std::vector<double> row{double(i), double(s.phase + 1), s.time, o.eps1, o.eps1_log, o.eps_v, o.sigma[0],
                            o.sigma[1], o.sigma[2], o.q,       o.p,      s.void_ratio};
    if (has_ec) row.push_back(*m.critical_void_ratio(s.stress));
    if (shear) row.insert(row.end(), {o.gamma, o.tau});
    if (mixed) {
      const Sym6 sigma = -to_components(s.stress), eps = -to_components(s.log_strain);
      for (int k = 3; k < 6; ++k) row.push_back(sigma[k] + 0.0);
      for (int k = 0; k < 6; ++k) row.push_back(eps[k] + 0.0);
    }
    row.insert(row.end(), s.state.begin(), s.state.end());
    t.add_row(row);
  }
  return t;
}

}  // namespace mfsoil::element
