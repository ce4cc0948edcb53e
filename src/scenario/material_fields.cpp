#include "scenario/material_fields.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

#include "scenario/nonlocal_void_ratio.hpp"
#include "scenario/step_jacobian.hpp"
#include "solve/petsc.hpp"

namespace mfsoil::scenario {
namespace {

bool has_field(const cloud::PointCloud& c, const std::string& name) {
  return std::find(cloud::kBuiltinFieldNames.begin(), cloud::kBuiltinFieldNames.end(), name) !=
             cloud::kBuiltinFieldNames.end() ||
         c.scalar_fields.count(name) || c.vector_fields.count(name) || c.tensor_fields.count(name);
}

// Component k of a variable's flat values as the tensor field stores it.
Tensor to_tensor(StateVariable::Kind kind, const double* v) {
  Tensor a;
  if (kind == StateVariable::Kind::symmetric_tensor) {
    Sym6 c;
    for (int k = 0; k < 6; ++k) c[k] = v[k];
    return from_components(c);
  }
  for (int k = 0; k < 9; ++k) a(k / 3, k % 3) = v[k];
  return a;
}
void from_tensor(StateVariable::Kind kind, const Tensor& a, double* v) {
  if (kind == StateVariable::Kind::symmetric_tensor) {
    const Sym6 c = to_components(a);
    for (int k = 0; k < 6; ++k) v[k] = c[k];
    return;
  }
  for (int k = 0; k < 9; ++k) v[k] = a(k / 3, k % 3);
}

// The fields of a variable where the points keep them (PointCloud::add_*_field checks the name) and
// where the stress points do.
std::vector<double>& scalar_field(cloud::PointCloud& c, const std::string& name) { return c.add_scalar_field(name); }
std::vector<Tensor>& tensor_field(cloud::PointCloud& c, const std::string& name) { return c.add_tensor_field(name); }
std::vector<double>& scalar_field(cloud::StressPointFields& s, const std::string& name) {
  auto& f = s.scalar_fields[name];
  f.resize(s.size());
  return f;
}
std::vector<Tensor>& tensor_field(cloud::StressPointFields& s, const std::string& name) {
  auto& f = s.tensor_fields[name];
  f.resize(s.size(), Tensor::Zero());
  return f;
}

// Writes the flat values (size per point) into the fields of the variables.
template <class Fields>
void scatter(const std::vector<StateVariable>& variables, std::size_t size, const std::vector<double>& values, Fields& c) {
  std::size_t at = 0;
  for (const StateVariable& v : variables) {
    if (v.kind == StateVariable::Kind::scalar) {
      auto& f = scalar_field(c, v.name);
      for (std::size_t i = 0; i < c.size(); ++i) f[i] = values[i * size + at];
    } else {
      auto& f = tensor_field(c, v.name);
      for (std::size_t i = 0; i < c.size(); ++i) f[i] = to_tensor(v.kind, &values[i * size + at]);
    }
    at += static_cast<std::size_t>(components(v.kind));
  }
}

// The flat values of the variables from their fields (std::logic_error naming one that is missing).
template <class Fields>
std::vector<double> gathered(const Material& m, const std::vector<StateVariable>& variables, std::size_t size,
                             const Fields& c) {
  std::vector<double> values(size * c.size());
  std::size_t at = 0;
  for (const StateVariable& v : variables) {
    const auto missing = [&] {
      return std::logic_error(fmt::format("the cloud has no field '{}' of material '{}' (add_state_fields)", v.name, m.name()));
    };
    if (v.kind == StateVariable::Kind::scalar) {
      const auto f = c.scalar_fields.find(v.name);
      if (f == c.scalar_fields.end()) throw missing();
      for (std::size_t i = 0; i < c.size(); ++i) values[i * size + at] = f->second[i];
    } else {
      const auto f = c.tensor_fields.find(v.name);
      if (f == c.tensor_fields.end()) throw missing();
      for (std::size_t i = 0; i < c.size(); ++i) from_tensor(v.kind, f->second[i], &values[i * size + at]);
    }
    at += static_cast<std::size_t>(components(v.kind));
  }
  return values;
}

}  // namespace

void add_state_fields(const Material& m, cloud::PointCloud& c) {
  const std::vector<StateVariable> variables = m.own_state_variables();
  for (const StateVariable& v : variables)
    if (has_field(c, v.name))
      throw std::invalid_argument(fmt::format("material '{}': its state variable '{}' is the name of a field the cloud has "
                                              "already",
                                              m.name(), v.name));
  const std::size_t size = m.state_size();
  std::vector<double> values(size * c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    m.initial_state(c.stress[i], c.void_ratio[i], std::span<double>(values).subspan(i * size, size));
  scatter(variables, size, values, c);
}

MaterialStates::MaterialStates(const Material& m, const cloud::PointCloud& c)
    : material_(m), variables_(m.own_state_variables()), size_(m.state_size()),
      values_(gathered(m, variables_, size_, c)) {
  const auto e_nl = c.scalar_fields.find(kNonlocalVoidRatio);
  if (e_nl != c.scalar_fields.end()) {
    offset_.assign(c.size(), 0.0);
    for (std::size_t i = 0; i < c.size(); ++i) offset_[i] = e_nl->second[i] - c.void_ratio[i];
  }
}

MaterialStates::MaterialStates(const Material& m, const cloud::StressPointFields& s, const MaterialStates& of_points)
    : material_(m), variables_(m.own_state_variables()), size_(m.state_size()),
      values_(gathered(m, variables_, size_, s)) {
  named_.assign(s.size(), -1);
  for (std::size_t k = 0; k < s.size(); ++k) named_[k] = s.ends[k][0];
  if (of_points.offset_.empty()) return;
  offset_.assign(s.size(), 0.0);
  for (std::size_t k = 0; k < s.size(); ++k)
    offset_[k] = 0.5 * (of_points.offset_[static_cast<std::size_t>(s.ends[k][0])] +
                        of_points.offset_[static_cast<std::size_t>(s.ends[k][1])]);
}

PointState MaterialStates::at(std::size_t i, double dt) const {
  return {std::span<const double>(values_).subspan(i * size_, size_), dt, named_.empty() ? static_cast<int>(i) : named_[i]};
}

template <class Fields>
void MaterialStates::advance_fields(Fields& c, std::span<const Tensor> velocity_gradient, double dt, bool jaumann) const {
  if (size_ == 0) return;
  std::vector<double> next(values_.size());
  // Each rank its share of the points (a UMAT's call each), then sent to all.
  const solve::Rows mine = own_share(c.size());
  told_to_every_rank([&] {
    for (auto i = static_cast<std::size_t>(mine.begin); i < static_cast<std::size_t>(mine.end); ++i) {
      const Tensor& l = velocity_gradient[i];
      const Tensor w = jaumann ? Tensor(spin(l)) : Tensor(Tensor::Zero());
      material_.advance_state(c.stress[i], stretching(l), w, law_void_ratio(i, c.void_ratio[i]), at(i, dt),
                              std::span<double>(next).subspan(i * size_, size_));
    }
  });
  solve::gather_on_all_ranks(next, static_cast<int>(size_), mine);
  scatter(variables_, size_, next, c);
}

void MaterialStates::advance(cloud::PointCloud& c, std::span<const Tensor> velocity_gradient, double dt,
                             bool jaumann) const {
  advance_fields(c, velocity_gradient, dt, jaumann);
}

void MaterialStates::advance(cloud::StressPointFields& s, std::span<const Tensor> velocity_gradient, double dt,
                             bool jaumann) const {
  advance_fields(s, velocity_gradient, dt, jaumann);
}

AnalysisTime analysis_time(const RunState& s) {
  // rows: curves.csv's columns step, phase (1-based, the phase that produced the row), time, ...
  double phase_start = 0.0;
  for (const auto& row : s.rows)
    if (row.size() > 2 && row[1] < s.phase + 1) phase_start = row[2];
  return {s.time - phase_start, s.time, s.phase + 1, static_cast<int>(s.step + 1)};
}

}  // namespace mfsoil::scenario
