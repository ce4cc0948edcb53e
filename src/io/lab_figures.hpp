// The figures an engineer draws of the laboratory tests, from tables with the columns of the curve
// CSV files (eps1, eps_v, sigma1, sigma3, q, p, e and, where known, e_c), compression positive.
#pragma once

#include <string>
#include <vector>

#include "io/svg_plot.hpp"
#include "io/table.hpp"

namespace mfsoil::io {

struct LabCurve {
  std::string label;       // legend entry, e.g. "dense, e0 = 0.67"
  const Table* table;      // not owned
  bool reference = false;  // drawn dashed (e.g. the element test beside a point-cloud run)
};

// kind: "oedometer" (sigma1-eps1 as Fig. 1b, and e over log sigma1), "triaxial" / "triaxial-undrained"
// (q-eps1 and eps_v-eps1 as Fig. 2b, the stress path q-p of an undrained or a cyclic test, and e with
// e_c), "isotropic" (e and eps_v over log p), "simple-shear" (tau, sigma1, eps_v and e over gamma),
// "mixed" (q over time, the stress path q-p, eps_v over time).
// log_stress puts the stress axis of the oedometer's sigma1-eps1 panel on a log scale.
plot::Figure lab_figure(const std::string& kind, const std::vector<LabCurve>& curves, bool log_stress = false);

}  // namespace mfsoil::io
