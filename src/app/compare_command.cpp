// `mfsoil compare`: several runs' curves side by side, as a user compares methods, resolutions or
// options (FPM against SPARC, rough against lubricated plates): one figure with each quantity against
// eps1 for every run, and a table of the first quantity at chosen eps1 with each run's relative
// difference to the first run, as CSV and (on standard output) Markdown.
#include <fmt/format.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "io/svg_plot.hpp"
#include "io/table.hpp"

namespace mfsoil::app {
namespace {

namespace fs = std::filesystem;

struct Options {
  std::vector<std::string> runs;
  std::vector<std::string> labels;
  std::vector<std::string> quantities{"q", "eps_v"};
  std::vector<double> at;
  std::string out;
};

struct Run {
  std::string label;
  io::Table curves{{}};
};

// A run's curves: its folder's curves.csv, else the curves.incomplete.csv of a run that stopped early
// (labelled so), or a CSV file given directly.
Run read_run(const std::string& where, const std::string& label) {
  Run run;
  fs::path path = where;
  fs::path name = fs::path(where).lexically_normal();
  if (name.filename().empty()) name = name.parent_path();  // "out/run/"
  run.label = label.empty() ? name.filename().string() : label;
  if (run.label.empty()) run.label = where;
  if (!fs::exists(path)) throw std::invalid_argument(fmt::format("compare: run '{}' does not exist", where));
  if (fs::is_directory(path)) {
    if (fs::exists(path / "curves.csv")) {
      path /= "curves.csv";
    } else if (fs::exists(path / "curves.incomplete.csv")) {
      path /= "curves.incomplete.csv";
      run.label += " (stopped early)";
    } else {
      throw std::invalid_argument(fmt::format("run '{}' has neither curves.csv nor curves.incomplete.csv", where));
    }
  }
  run.curves = io::read_csv(path);
  if (!run.curves.has("eps1")) throw std::invalid_argument(fmt::format("'{}' has no column 'eps1'", path.string()));
  // An axial strain dh/h0 lies in (-1, 1); this also bounds the table's default rows (one per 0.01).
  const auto& eps1 = run.curves.column("eps1");
  for (std::size_t k = 0; k < eps1.size(); ++k)
    if (!(std::abs(eps1[k]) < 1))
      throw std::invalid_argument(fmt::format("'{}' row {}: eps1 = {:g} is not an axial strain (must lie in (-1, 1))",
                                              path.string(), k + 1, eps1[k]));
  return run;
}

// y at x = e along the first stretch of rows whose eps1 brackets e (linear); nullopt outside the run.
std::optional<double> at_strain(const io::Table& t, const std::string& quantity, double e) {
  const auto& x = t.column("eps1");
  const auto& y = t.column(quantity);
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    const double lo = std::min(x[k], x[k + 1]), hi = std::max(x[k], x[k + 1]);
    if (e < lo - 1e-12 || e > hi + 1e-12) continue;
    if (hi - lo < 1e-15) return y[k];
    const double w = std::clamp((e - x[k]) / (x[k + 1] - x[k]), 0.0, 1.0);
    return (1 - w) * y[k] + w * y[k + 1];
  }
  if (x.size() == 1 && std::abs(x[0] - e) < 1e-12) return y[0];
  return std::nullopt;
}

void compare(const Options& opt) {
  if (opt.runs.size() < 2) throw std::invalid_argument("compare: give at least two runs");
  for (double e : opt.at)
    if (!(std::abs(e) < 1)) throw std::invalid_argument(fmt::format("--at {:g}: must lie in (-1, 1) (an axial strain)", e));
  if (!opt.labels.empty() && opt.labels.size() != opt.runs.size()) {
    throw std::invalid_argument(
        fmt::format("compare: {} labels for {} runs (give one per run, or none)", opt.labels.size(), opt.runs.size()));
  }
  std::vector<Run> runs;
  for (std::size_t i = 0; i < opt.runs.size(); ++i)
    runs.push_back(read_run(opt.runs[i], opt.labels.empty() ? "" : opt.labels[i]));
  for (const auto& q : opt.quantities)
    for (std::size_t i = 0; i < runs.size(); ++i)
      if (!runs[i].curves.has(q))
        throw std::invalid_argument(fmt::format("compare: run '{}' has no column '{}'", opt.runs[i], q));

  std::vector<double> at = opt.at;
  if (at.empty()) {  // every 0.01 of axial strain that the first run reaches
    const auto& x = runs[0].curves.column("eps1");
    const double top = x.empty() ? 0.0 : *std::max_element(x.begin(), x.end());
    for (int k = 1; 0.01 * k <= top + 1e-12; ++k) at.push_back(0.01 * k);
  }

  plot::Figure figure;
  figure.title = "comparison of " + std::to_string(runs.size()) + " runs";
  figure.columns = static_cast<int>(std::min<std::size_t>(2, opt.quantities.size()));
  for (const auto& q : opt.quantities) {
    plot::Panel panel;
    panel.title = q + " against eps1";
    panel.x_label = "eps1";
    panel.y_label = q == "q" || q.rfind("sigma", 0) == 0 || q == "p" ? q + " (kPa)" : q;
    for (std::size_t i = 0; i < runs.size(); ++i)
      panel.series.push_back({.label = runs[i].label, .x = runs[i].curves.column("eps1"), .y = runs[i].curves.column(q),
                              .dashed = i > 0});
    figure.panels.push_back(std::move(panel));
  }

  // The table: eps1, the quantity of each run, each later run's relative difference to the first; rows
  // only where every run has a value (the Markdown shows the others with a dash).
  const std::string& q = opt.quantities.front();
  std::vector<std::string> names{"eps1"};
  for (std::size_t i = 0; i < runs.size(); ++i) names.push_back(fmt::format("{}_{}", q, i + 1));
  for (std::size_t i = 1; i < runs.size(); ++i) names.push_back(fmt::format("difference_{}", i + 1));
  io::Table table(names);
  std::string md = fmt::format("| eps1 |");
  for (const auto& r : runs) md += fmt::format(" {} {} |", q, r.label);
  for (std::size_t i = 1; i < runs.size(); ++i) md += fmt::format(" {} vs {} |", runs[i].label, runs[0].label);
  md += "\n|---|";
  for (std::size_t i = 0; i < 2 * runs.size() - 1; ++i) md += "---|";
  md += "\n";
  for (double e : at) {
    std::vector<std::optional<double>> v;
    for (const auto& r : runs) v.push_back(at_strain(r.curves, q, e));
    md += fmt::format("| {:g} |", e);
    for (const auto& x : v) md += x ? fmt::format(" {:.2f} |", *x) : std::string(" — |");
    std::vector<double> row{e};
    for (const auto& x : v) row.push_back(x.value_or(0.0));
    bool complete = v[0].has_value();
    for (std::size_t i = 1; i < v.size(); ++i) {
      const bool both = v[0] && v[i] && *v[0] != 0.0;
      md += both ? fmt::format(" {:+.2f} % |", 100.0 * (*v[i] / *v[0] - 1.0)) : std::string(" — |");
      row.push_back(both ? *v[i] / *v[0] - 1.0 : 0.0);
      complete = complete && both;
    }
    md += "\n";
    if (complete) table.add_row(row);
  }

  const fs::path out = opt.out;
  fs::create_directories(out);
  io::write_csv(table, out / "comparison.csv");
  plot::write_svg(figure, out / "comparison.svg");
  fmt::print("{}", md);
  fmt::print("table: {}\nfigure: {}\n", (out / "comparison.csv").string(), (out / "comparison.svg").string());
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("compare", "several runs' curves in one figure and table (methods, clouds, options)");
  cmd->add_option("runs", opt->runs, "run folders (their curves.csv, or curves.incomplete.csv) or CSV files; the first is the reference")
      ->required();
  cmd->add_option("--label", opt->labels, "a legend label per run, in order (default: the folder's name)");
  cmd->add_option("--quantities", opt->quantities, "columns drawn against eps1; the table uses the first")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--at", opt->at, "eps1 of the table's rows, comma separated (default: every 0.01 the first run reaches)")
      ->delimiter(',');
  cmd->add_option("--out", opt->out, "folder for comparison.csv and comparison.svg")->required();
  cmd->callback([opt] { compare(*opt); });
}

}  // namespace mfsoil::app
