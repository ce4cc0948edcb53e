#include "io/lab_figures.hpp"

#include <stdexcept>

namespace mfsoil::io {
namespace {

plot::Panel panel(const std::vector<LabCurve>& curves, const std::string& x, const std::string& y,
                  const std::string& x_label, const std::string& y_label, const std::string& title) {
  plot::Panel p{title, x_label, y_label, false, false, {}};
  for (const LabCurve& c : curves) {
    if (!c.table->has(x) || !c.table->has(y)) continue;
    plot::Series s{c.label, c.table->column(x), c.table->column(y)};
    s.dashed = c.reference;
    s.colour = static_cast<int>(&c - curves.data());
    p.series.push_back(std::move(s));
  }
  return p;
}

// e with its critical void ratio e_c dashed in the same colour.
plot::Panel void_ratio_panel(const std::vector<LabCurve>& curves, const std::string& x, const std::string& x_label) {
  plot::Panel p = panel(curves, x, "e", x_label, "void ratio e", "void ratio (dashed: critical e_c)");
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const LabCurve& c = curves[i];
    if (!c.table->has("e_c") || !c.table->has(x) || c.reference) continue;
    plot::Series s{"", c.table->column(x), c.table->column("e_c")};
    s.dashed = true;
    s.colour = static_cast<int>(i);
    p.series.push_back(std::move(s));
  }
  return p;
}

}  // namespace

plot::Figure lab_figure(const std::string& kind, const std::vector<LabCurve>& curves, bool log_stress) {
  // A drained triaxial test of several phases (a cyclic program) is read on its stress path too.
  bool cyclic = false;
  for (const LabCurve& c : curves)
    if (c.table->has("phase"))
      for (const double phase : c.table->column("phase")) cyclic = cyclic || phase > 1;
  plot::Figure f;
  f.columns = 1;
  f.panel_width = 720;
  f.panel_height = 330;
  if (kind == "oedometer") {
    f.title = "Oedometric test (compression positive)";
    plot::Panel a = panel(curves, "eps1", "sigma1", "axial strain eps1 = dh/h0", "axial stress sigma1 [kPa]",
                          "axial stress vs axial strain");
    a.log_y = log_stress;
    plot::Panel b = panel(curves, "sigma1", "e", "axial stress sigma1 [kPa]", "void ratio e", "compression curve");
    b.log_x = true;
    f.panels = {a, b};
  } else if (kind == "triaxial" || kind == "triaxial-undrained") {
    f.title = kind == "triaxial" ? "Drained triaxial compression (compression positive)"
                                 : "Undrained (isochoric) triaxial compression (compression positive)";
    f.panels.push_back(panel(curves, "eps1", "q", "axial strain eps1 = dh/h0", "q = sigma1 - sigma3 [kPa]",
                             "stress difference vs axial strain"));
    if (kind == "triaxial" && cyclic)
      f.panels.push_back(panel(curves, "p", "q", "mean stress p [kPa]", "q [kPa]", "stress path"));
    if (kind == "triaxial")
      f.panels.push_back(panel(curves, "eps1", "eps_v", "axial strain eps1 = dh/h0", "eps_v = -dV/V0 (contraction +)",
                               "volumetric strain vs axial strain"));
    else
      f.panels.push_back(panel(curves, "p", "q", "mean stress p [kPa]", "q [kPa]", "stress path"));
    f.panels.push_back(void_ratio_panel(curves, "eps1", "axial strain eps1 = dh/h0"));
  } else if (kind == "isotropic") {
    f.title = "Isotropic compression (compression positive)";
    plot::Panel a = panel(curves, "p", "e", "mean stress p [kPa]", "void ratio e", "compression curve");
    a.log_x = true;
    plot::Panel b = panel(curves, "p", "eps_v", "mean stress p [kPa]", "eps_v = -dV/V0", "volumetric strain");
    b.log_x = true;
    f.panels = {a, b};
  } else if (kind == "simple-shear") {
    f.title = "Simple shear (compression positive; gamma, tau in the direction of shearing)";
    f.panels.push_back(panel(curves, "gamma", "tau", "shear strain gamma", "shear stress tau [kPa]",
                             "shear stress vs shear strain"));
    f.panels.push_back(panel(curves, "gamma", "sigma1", "shear strain gamma", "normal stress sigma1 [kPa]",
                             "normal stress (held, or free at constant volume)"));
    f.panels.push_back(panel(curves, "gamma", "eps_v", "shear strain gamma", "eps_v = -dV/V0 (contraction +)",
                             "volumetric strain"));
    f.panels.push_back(void_ratio_panel(curves, "gamma", "shear strain gamma"));
  } else if (kind == "mixed") {
    f.title = "General mixed control (compression positive)";
    f.panels.push_back(panel(curves, "time", "q", "pseudo-time [s]", "q = sigma1 - sigma3 [kPa]", "stress difference"));
    f.panels.push_back(panel(curves, "p", "q", "mean stress p [kPa]", "q [kPa]", "stress path"));
    f.panels.push_back(panel(curves, "time", "eps_v", "pseudo-time [s]", "eps_v = -dV/V0", "volumetric strain"));
  } else {
    throw std::invalid_argument("no figure for test kind '" + kind + "'");
  }
  return f;
}

}  // namespace mfsoil::io
