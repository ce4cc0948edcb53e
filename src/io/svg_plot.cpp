#include "io/svg_plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "io/atomic_file.hpp"

namespace mfsoil::plot {
namespace {

constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
constexpr double kLeft = 78, kRight = 30, kTop = 34, kBottom = 52;  // panel margins around the plot area

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// One axis: data range, mapping to pixels, and tick positions.
struct Axis {
  bool log = false;
  double lo = 0, hi = 1;  // in axis units (log10 of the value on a log axis)
  double step = 1;        // between ticks, in axis units

  bool usable(double v) const { return std::isfinite(v) && (!log || v > 0); }
  double to_axis(double v) const { return log ? std::log10(v) : v; }

  void fit(double min_v, double max_v) {
    if (!(min_v <= max_v)) min_v = 0, max_v = log ? 10 : 1;
    lo = to_axis(min_v);
    hi = to_axis(max_v);
    if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {  // a constant series: open a window around it
      const double pad = log ? 0.5 : std::max(1e-12, std::abs(lo) * 0.1 + (lo == 0 ? 1 : 0));
      lo -= pad;
      hi += pad;
    }
    if (log) {
      lo = std::floor(lo);
      hi = std::ceil(hi);
      step = 1;
    } else {
      step = tick_step();
      lo = std::floor(lo / step + 1e-9) * step;
      hi = std::ceil(hi / step - 1e-9) * step;
    }
  }

  double tick_step() const {  // 1, 2 or 5 times a power of ten, about six ticks
    const double raw = (hi - lo) / 6.0;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double r = raw / mag;
    return mag * (r < 1.5 ? 1 : r < 3.5 ? 2 : r < 7.5 ? 5 : 10);
  }

  std::vector<double> ticks() const {  // in axis units
    std::vector<double> t;
    for (int k = 0; lo + k * step <= hi + 1e-9 * step; ++k) {
      const double v = lo + k * step;
      t.push_back(std::abs(v) < 1e-9 * step ? 0.0 : v);
    }
    return t;
  }

  std::string label(double a) const {
    if (log) return fmt::format("{:g}", std::pow(10.0, a));
    return fmt::format("{:g}", a);
  }
};

void draw_panel(std::string& svg, const Panel& panel, double x0, double y0, double w, double h) {
  Axis ax{panel.log_x}, ay{panel.log_y};
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const Series& s : panel.series) {
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!ax.usable(s.x[i]) || !ay.usable(s.y[i])) continue;
      xmin = std::min(xmin, s.x[i]), xmax = std::max(xmax, s.x[i]);
      ymin = std::min(ymin, s.y[i]), ymax = std::max(ymax, s.y[i]);
    }
  }
  ax.fit(xmin, xmax);
  ay.fit(ymin, ymax);
  const double px = x0 + kLeft, py = y0 + kTop, pw = w - kLeft - kRight, ph = h - kTop - kBottom;
  auto X = [&](double v) { return px + (ax.to_axis(v) - ax.lo) / (ax.hi - ax.lo) * pw; };
  auto Y = [&](double v) { return py + ph - (ay.to_axis(v) - ay.lo) / (ay.hi - ay.lo) * ph; };

  svg += fmt::format(R"(<rect x="{}" y="{}" width="{}" height="{}" fill="white" stroke="#333"/>)" "\n", px, py, pw, ph);
  for (double t : ax.ticks()) {
    const double x = px + (t - ax.lo) / (ax.hi - ax.lo) * pw;
    svg += fmt::format(R"(<line x1="{0}" y1="{1}" x2="{0}" y2="{2}" stroke="#ddd"/>)" "\n", x, py, py + ph);
    svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="middle">{}</text>)" "\n", x, py + ph + 16, ax.label(t));
  }
  for (double t : ay.ticks()) {
    const double y = py + ph - (t - ay.lo) / (ay.hi - ay.lo) * ph;
    svg += fmt::format(R"(<line x1="{1}" y1="{0}" x2="{2}" y2="{0}" stroke="#ddd"/>)" "\n", y, px, px + pw);
    svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="end">{}</text>)" "\n", px - 6, y + 4, ay.label(t));
  }
  svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="middle" font-weight="bold">{}</text>)" "\n", px + pw / 2,
                     y0 + 20, escape(panel.title));
  svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="middle">{}</text>)" "\n", px + pw / 2, py + ph + 38,
                     escape(panel.x_label));
  svg += fmt::format(R"~(<text transform="translate({},{}) rotate(-90)" text-anchor="middle">{}</text>)~" "\n",
                     x0 + 18, py + ph / 2, escape(panel.y_label));

  std::size_t labelled = 0, longest = 0;
  for (const Series& s : panel.series)
    if (!s.label.empty()) ++labelled, longest = std::max(longest, s.label.size());
  if (labelled > 0)
    svg += fmt::format(R"(<rect x="{}" y="{}" width="{}" height="{}" fill="white" fill-opacity="0.85" stroke="#bbb"/>)" "\n",
                       px + 4, py + 4, 46 + 7.5 * static_cast<double>(longest), 18 * static_cast<double>(labelled) + 6);
  int legend_row = 0;
  for (std::size_t k = 0; k < panel.series.size(); ++k) {
    const Series& s = panel.series[k];
    const char* colour = kColours[static_cast<std::size_t>(s.colour >= 0 ? s.colour : static_cast<int>(k)) % std::size(kColours)];
    std::string points;
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      if (ax.usable(s.x[i]) && ay.usable(s.y[i])) points += fmt::format("{:.2f},{:.2f} ", X(s.x[i]), Y(s.y[i]));
    const std::string dash = s.dashed ? R"( stroke-dasharray="6,4")" : "";
    if (s.line && !points.empty())
      svg += fmt::format(R"(<polyline fill="none" stroke="{}" stroke-width="1.8"{} points="{}"/>)" "\n", colour, dash,
                         points);
    if (s.markers)
      for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
        if (ax.usable(s.x[i]) && ay.usable(s.y[i]))
          svg += fmt::format(R"(<circle cx="{:.2f}" cy="{:.2f}" r="3" fill="{}"/>)" "\n", X(s.x[i]), Y(s.y[i]), colour);
    if (!s.label.empty()) {
      const double ly = py + 16 + 18 * legend_row++;
      svg += fmt::format(R"(<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="2"{}/>)" "\n", px + 10, ly - 4,
                         px + 36, ly - 4, colour, dash);
      svg += fmt::format(R"(<text x="{}" y="{}">{}</text>)" "\n", px + 42, ly, escape(s.label));
    }
  }
}

}  // namespace

void write_svg(const Figure& figure, const std::filesystem::path& path) {
  const int columns = std::max(1, figure.columns);
  const int rows = static_cast<int>((figure.panels.size() + columns - 1) / columns);
  const double title_h = figure.title.empty() ? 0 : 30;
  const double width = columns * figure.panel_width, height = title_h + rows * figure.panel_height;
  std::string svg = fmt::format(
      R"(<svg xmlns="http://www.w3.org/2000/svg" width="{0}" height="{1}" viewBox="0 0 {0} {1}" )"
      R"(font-family="DejaVu Sans, Arial, sans-serif" font-size="13">)" "\n"
      R"(<rect width="100%" height="100%" fill="white"/>)" "\n",
      width, height);
  if (!figure.title.empty())
    svg += fmt::format(R"(<text x="{}" y="22" text-anchor="middle" font-size="16">{}</text>)" "\n", width / 2,
                       escape(figure.title));
  for (std::size_t k = 0; k < figure.panels.size(); ++k) {
    const double x0 = static_cast<double>(k % columns) * figure.panel_width;
    const double y0 = title_h + static_cast<double>(k / columns) * figure.panel_height;
    draw_panel(svg, figure.panels[k], x0, y0, figure.panel_width, figure.panel_height);
  }
  svg += "</svg>\n";
  io::AtomicFile file(path);
  file.stream() << svg;
  file.commit();
}

}  // namespace mfsoil::plot
