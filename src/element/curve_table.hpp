// The curves of an element test as a table (the CSV of `mfsoil element` and a run's element.csv),
// compression positive: step, phase, time, eps1, eps1_log, eps_v, sigma1, sigma2, sigma3, q, p, e; e_c
// where the law has a critical void ratio; gamma and tau for simple shear; the shear stresses and every
// strain component for general mixed control; then a column per component of each of the law's state
// variables (a scalar x: x; a symmetric tensor: x_11 x_22 x_33 x_12 x_13 x_23; a tensor: x_11 ... x_33).
#pragma once

#include <string>
#include <vector>

#include "element/element_test.hpp"
#include "io/table.hpp"

namespace mfsoil::element {

std::vector<std::string> state_columns(const Material& m);
io::Table curve_table(const ElementResult& r, const Material& m, const std::string& kind);

}  // namespace mfsoil::element
