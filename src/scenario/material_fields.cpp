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

// Writes the flat values (size per point) into the cloud's fields of the variables.
void scatter(const std::vector<StateVariable>& variables, std::size_t size, const std::vector<double>& values,
             cloud::PointCloud& c) {
  std::size_t at = 0;
  for (const StateVariable& v : variables) {
    if (v.kind == StateVariable::Kind::scalar) {
      auto& f = c.add_scalar_field(v.name);
      for (std::size_t i = 0; i < c.size(); ++i) f[i] = values[i * size + at];
    } else {
      auto& f = c.add_tensor_field(v.name);
      for (std::size_t i = 0; i < c.size(); ++i) f[i] = to_tensor(v.kind, &values[i * size + at]);
    }
    at += static_cast<std::size_t>(components(v.kind));
  }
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
    : material_(m), variables_(m.own_state_variables()), size_(m.state_size()), values_(size_ * c.size()) {
  std::size_t at = 0;
  for (const StateVariable& v : variables_) {
    const auto missing = [&] {
      return std::logic_error(fmt::format("the cloud has no field '{}' of material '{}' (add_state_fields)", v.name, m.name()));
    };
    if (v.kind == StateVariable::Kind::scalar) {
      const auto f = c.scalar_fields.find(v.name);
      if (f == c.scalar_fields.end()) throw missing();
      for (std::size_t i = 0; i < c.size(); ++i) values_[i * size_ + at] = f->second[i];
    } else {
      const auto f = c.tensor_fields.find(v.name);
      if (f == c.tensor_fields.end()) throw missing();
      for (std::size_t i = 0; i < c.size(); ++i) from_tensor(v.kind, f->second[i], &values_[i * size_ + at]);
    }
    at += static_cast<std::size_t>(components(v.kind));
  }
  const auto e_nl = c.scalar_fields.find(kNonlocalVoidRatio);
  if (e_nl != c.scalar_fields.end()) {
    offset_.resize(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) offset_[i] = e_nl->second[i] - c.void_ratio[i];
  }
}

PointState MaterialStates::at(std::size_t i, double dt) const {
  return {std::span<const double>(values_).subspan(i * size_, size_), dt, static_cast<int>(i)};
}

void MaterialStates::advance(cloud::PointCloud& c, std::span<const Tensor> velocity_gradient, double dt,
                             bool jaumann) const {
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

AnalysisTime analysis_time(const RunState& s) {
  // rows: curves.csv's columns step, phase (1-based, the phase that produced the row), time, ...
  double phase_start = 0.0;
  for (const auto& row : s.rows)
    if (row.size() > 2 && row[1] < s.phase + 1) phase_start = row[2];
  return {s.time - phase_start, s.time, s.phase + 1, static_cast<int>(s.step + 1)};
}

}  // namespace mfsoil::scenario
