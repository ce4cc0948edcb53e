// Line plots as SVG, for the curves an engineer looks at (stress-strain, volumetric strain, void
// ratio). Written here rather than by an external plotting program so that a sub-second element test
// stays sub-second and the figure needs nothing at run time; any browser or ParaView-free viewer opens it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace mfsoil::plot {

struct Series {
  std::string label;  // legend entry; empty for none
  std::vector<double> x, y;
  bool dashed = false;   // e.g. a reference curve overlaid on a computed one
  bool markers = false;  // draw the points too (data points, few samples)
  bool line = true;      // draw the connecting line
  int colour = -1;       // index into the palette; -1: the series' position in its panel
};

struct Panel {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;  // decimal log axes; non-positive values are then skipped
  std::vector<Series> series;
};

struct Figure {
  std::string title;
  std::vector<Panel> panels;  // laid out row by row, `columns` per row
  int columns = 1;
  double panel_width = 640, panel_height = 360;  // in SVG user units (px)
};

// Writes the figure atomically (io/atomic_file.hpp). Non-finite points are left out of the drawing.
void write_svg(const Figure& figure, const std::filesystem::path& path);

}  // namespace mfsoil::plot
