// `mfsoil element`: homogeneous element tests of the laboratory (isotropic, oedometric, drained and
// undrained triaxial), from the command line or from a config file with several samples.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>

#include "app/commands.hpp"
#include "element/lab_tests.hpp"
#include "io/config.hpp"
#include "io/lab_figures.hpp"
#include "io/table.hpp"
#include "material/material.hpp"

namespace mfsoil::app {
namespace {

using element::LabTest;

struct Sample {
  std::string name;   // file stem and legend entry
  LabTest test;
  std::filesystem::path csv;
};

struct ElementJob {
  std::string material = "hostun";
  std::map<std::string, double> parameters;
  element::IntegrationSettings settings;
  bool log_stress = false;
  std::vector<Sample> samples;
  std::filesystem::path figure_stem;  // figures go to <stem>.svg, or <stem>-<kind>.svg for mixed kinds
};

// The curve table of an element test: the columns every lab-test CSV of mfsoil has, compression positive.
io::Table curve_table(const element::ElementResult& r, const Material& m) {
  const bool has_ec = m.critical_void_ratio(-Tensor::Identity()).has_value();
  std::vector<std::string> names{"step", "phase", "time", "eps1", "eps1_log", "eps_v", "sigma1", "sigma2",
                                 "sigma3", "q", "p", "e"};
  if (has_ec) names.push_back("e_c");
  io::Table t(names);
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    const element::ElementState& s = r.states[i];
    const element::ElementRow o = element::observe(s);
    std::vector<double> row{double(i), double(s.phase + 1), s.time, o.eps1, o.eps1_log, o.eps_v, o.sigma[0],
                            o.sigma[1], o.sigma[2], o.q, o.p, s.void_ratio};
    if (has_ec) row.push_back(*m.critical_void_ratio(Tensor(s.stress.asDiagonal())));
    t.add_row(row);
  }
  return t;
}

std::string describe(const Sample& s, const element::ElementResult& r, const io::Table& t, double ms) {
  const auto& q = t.column("q");
  const auto& eps1 = t.column("eps1");
  std::size_t peak = 0;
  for (std::size_t i = 0; i < q.size(); ++i)
    if (q[i] > q[peak]) peak = i;
  std::string text = fmt::format("{}: {}, {} rows, {} steps ({} rejected), {:.1f} ms", s.name, s.test.kind, t.rows(),
                                 r.accepted_steps, r.rejected_steps, ms);
  if (s.test.kind.rfind("triaxial", 0) == 0)
    text += fmt::format("; q_max = {:.1f} kPa at eps1 = {:.4f}", q[peak], eps1[peak]);
  text += fmt::format("; end: eps1 = {:.4f}, sigma1 = {:.1f} kPa, e = {:.4f}", eps1.back(), t.column("sigma1").back(),
                      t.column("e").back());
  return text + fmt::format(" -> {}", s.csv.string());
}

// Runs every sample; writes the curves and figures only when all succeeded. A failed sample leaves
// its good rows in <name>.incomplete.csv and fails the command.
void run(const ElementJob& job) {
  const std::unique_ptr<Material> material = make_material(job.material, job.parameters);
  std::vector<io::Table> tables;
  std::vector<std::string> lines;
  for (const Sample& s : job.samples) {
    const auto start = std::chrono::steady_clock::now();
    const element::ElementResult r = element::run_element_test(*material, s.test.initial, s.test.phases, job.settings);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    io::Table t = curve_table(r, *material);
    if (!r.ok()) {
      auto partial = s.csv;
      partial.replace_extension(".incomplete.csv");
      io::write_csv(t, partial);
      throw std::runtime_error(fmt::format("{} (good rows kept in {})", r.failure, partial.string()));
    }
    lines.push_back(describe(s, r, t, ms));
    tables.push_back(std::move(t));
  }
  std::map<std::string, std::vector<io::LabCurve>> by_kind;
  for (std::size_t i = 0; i < job.samples.size(); ++i) {
    io::write_csv(tables[i], job.samples[i].csv);
    by_kind[job.samples[i].test.kind].push_back({job.samples[i].name, &tables[i]});
  }
  for (const auto& [kind, curves] : by_kind) {
    auto figure = job.figure_stem;
    figure += by_kind.size() == 1 ? ".svg" : "-" + kind + ".svg";
    plot::write_svg(io::lab_figure(kind, curves, job.log_stress), figure);
    lines.push_back(fmt::format("figure: {}", figure.string()));
  }
  for (const auto& l : lines) fmt::print("{}\n", l);
}

// ---- command line ----

// CLI11 validators with one-line messages in the user's terms (CLI11 prefixes the option name).
std::optional<double> to_number(const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

CLI::Validator positive() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const auto v = to_number(text);
        if (!v) return fmt::format("'{}' is not a number", text);
        return *v > 0 && std::isfinite(*v) ? "" : fmt::format("{} must be > 0", text);
      },
      "> 0");
}

CLI::Validator within(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        const auto v = to_number(text);
        if (!v) return fmt::format("'{}' is not a number", text);
        return *v >= lo && *v <= hi ? "" : fmt::format("{} must lie in [{:g}, {:g}]", text, lo, hi);
      },
      fmt::format("in [{:g}, {:g}]", lo, hi));
}

struct CommonOptions {
  std::string material = "hostun";
  std::vector<std::string> parameters;  // KEY=VALUE
  element::IntegrationSettings settings;
  bool log_stress = false;
  std::string out;
};

std::map<std::string, double> parse_parameters(const std::vector<std::string>& items) {
  std::map<std::string, double> out;
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument(fmt::format("--param '{}': expected KEY=VALUE, e.g. c5=-4175", item));
    try {
      std::size_t used = 0;
      const double v = std::stod(item.substr(eq + 1), &used);
      if (used != item.size() - eq - 1) throw std::invalid_argument("");
      out[item.substr(0, eq)] = v;
    } catch (const std::exception&) {
      throw std::invalid_argument(fmt::format("--param '{}': the value is not a number", item));
    }
  }
  return out;
}

void add_common(CLI::App* cmd, CommonOptions& o, const std::string& default_out) {
  o.out = default_out;
  cmd->add_option("--out", o.out, "curve CSV file; the figure is written beside it as .svg")->capture_default_str();
  cmd->add_option("--material", o.material, "hostun | barodesy | linear-elastic")->capture_default_str();
  cmd->add_option("--param", o.parameters, "material parameter KEY=VALUE (c1..c6, e_c0; E, nu), repeatable");
  cmd->add_option("--tolerance", o.settings.tolerance, "relative local error per integration step")
      ->capture_default_str()
      ->check(within(1e-14, 1e-2));
  cmd->add_option("--output-interval", o.settings.output_interval,
                  "axial strain between output rows; 0: one row per accepted step")
      ->capture_default_str()
      ->check(within(0.0, 0.999));
}

ElementJob job_from(const CommonOptions& o, const std::string& kind, const std::vector<double>& e0s,
                    const std::function<LabTest(double)>& make) {
  ElementJob job;
  job.material = o.material;
  job.parameters = parse_parameters(o.parameters);
  job.settings = o.settings;
  job.log_stress = o.log_stress;
  std::filesystem::path out = o.out;
  if (out.extension() != ".csv") throw std::invalid_argument(fmt::format("--out '{}': must end in .csv", o.out));
  job.figure_stem = out;
  job.figure_stem.replace_extension();
  for (double e0 : e0s) {
    Sample s{fmt::format("{} e0 = {:g}", kind, e0), make(e0), out};
    if (e0s.size() > 1) s.csv = fmt::format("{}-e0-{:g}.csv", job.figure_stem.string(), e0);
    job.samples.push_back(std::move(s));
  }
  return job;
}

// ---- config file ----

ElementJob job_from_config(const std::filesystem::path& file, const std::filesystem::path& out_dir) {
  const io::Config cfg = io::Config::load(file);
  ElementJob job;
  if (auto m = cfg.table("material")) {
    job.material = m->string("name", "hostun");
    for (const std::string& key : m->keys())
      if (key != "name") job.parameters[key] = m->number(key);
    try {  // reject a bad parameter set here, where its line is known
      make_material(job.material, job.parameters);
    } catch (const MaterialError& e) {
      const std::string why = e.what();
      for (const auto& [key, value] : job.parameters)
        if (why.find("parameter " + key + " ") != std::string::npos || why.find("'" + key + "'") != std::string::npos)
          m->fail(key, why);
      m->fail("name", why);
    }
  }
  const auto positive = [](double v) { return v > 0; };
  if (auto integ = cfg.table("integration")) {
    job.settings.tolerance = integ->number("tolerance", job.settings.tolerance,
                                           [](double v) { return v >= 1e-14 && v <= 1e-2; }, "must lie in [1e-14, 1e-2]");
    job.settings.output_interval = integ->number("output_interval", 0.0, [](double v) { return v >= 0 && v < 1; },
                                                 "must lie in [0, 1)");
    job.settings.max_strain_increment =
        integ->number("max_strain_increment", job.settings.max_strain_increment, positive, "must be > 0");
  }
  if (auto fig = cfg.table("figure")) job.log_stress = fig->boolean("log_stress", false);
  const auto tests = cfg.tables("test");
  if (tests.empty()) cfg.fail("test", "give at least one [[test]] table");
  std::set<std::string> names;
  for (const io::Config& t : tests) {
    const std::string name = t.string("name");
    if (name.empty() || name.find_first_of("/\\") != std::string::npos) t.fail("name", "must be a plain file name");
    if (!names.insert(name).second) t.fail("name", "is used by another test");
    const std::string kind = t.string("kind");
    const double e0 = t.required_number("e0", positive, "must be > 0");
    auto program = [&] {
      std::string text;
      for (const std::string& item : t.items("program")) text += (text.empty() ? "" : "/") + item;
      try {
        return element::parse_program(text);
      } catch (const std::invalid_argument& e) {
        t.fail("program", e.what());
      }
    };
    LabTest test;
    try {
      if (kind == "triaxial" || kind == "triaxial-undrained") {
        const double sigma_c = t.required_number("sigma_c", positive, "must be > 0 (kPa)");
        const double eps1_max =
            t.required_number("eps1_max", [](double v) { return v > 0 && v < 1; }, "must lie in (0, 1)");
        test = kind == "triaxial" ? element::triaxial_test(e0, sigma_c, eps1_max)
                                  : element::undrained_triaxial_test(e0, sigma_c, eps1_max);
      } else if (kind == "oedometer") {
        const double sigma0 = t.required_number("sigma0", positive, "must be > 0 (kPa)");
        const double k0 = t.number("k0", 1.0, positive, "must be > 0");
        test = element::oedometer_test(e0, sigma0, k0, program());
      } else if (kind == "isotropic") {
        const double sigma0 = t.required_number("sigma0", positive, "must be > 0 (kPa)");
        test = element::isotropic_test(e0, sigma0, program());
      } else {
        t.fail("kind", "must be one of isotropic, oedometer, triaxial, triaxial-undrained");
      }
    } catch (const io::ConfigError&) {
      throw;
    } catch (const std::invalid_argument& e) {  // the keys were checked above: what is left is the program
      t.fail(t.contains("program") ? "program" : "kind", e.what());
    }
    job.samples.push_back({name, std::move(test), out_dir / (name + ".csv")});
  }
  cfg.check_all_keys_used();
  job.figure_stem = out_dir / "element";
  return job;
}

}  // namespace

void add_element_command(CLI::App& app) {
  CLI::App* element = app.add_subcommand("element", "homogeneous element tests (one material point)");
  element->require_subcommand(0, 1);
  auto config = std::make_shared<std::string>();
  auto out_dir = std::make_shared<std::string>("out/element");
  element->add_option("--config", *config, "config file (TOML) with several [[test]] samples")
      ->check(CLI::ExistingFile);
  element->add_option("--out", *out_dir, "folder for the curves and figures of --config")->capture_default_str();

  // A test subcommand runs before the callback of `element` itself: it refuses --config first, so that
  // nothing is written for the contradiction.
  const auto refuse_config = [config] {
    if (!config->empty()) throw std::invalid_argument("--config and a test subcommand exclude each other");
  };

  auto tri = std::make_shared<CommonOptions>();
  auto tri_e0 = std::make_shared<std::vector<double>>();
  auto sigma_c = std::make_shared<double>(100.0);
  auto eps1_max = std::make_shared<double>(0.3);
  auto undrained = std::make_shared<bool>(false);
  CLI::App* triaxial = element->add_subcommand("triaxial", "triaxial compression at constant sigma_c (Fig. 2b)");
  triaxial->add_option("--e0", *tri_e0, "initial void ratio; several (0.67,0.9) give one figure")
      ->required()
      ->delimiter(',')
      ->check(positive());
  triaxial->add_option("--sigma-c", *sigma_c, "confining pressure in kPa")->capture_default_str()->check(positive());
  triaxial->add_option("--eps1-max", *eps1_max, "final axial strain dh/h0")->capture_default_str()->check(within(1e-9, 0.999));
  triaxial->add_flag("--undrained", *undrained, "isochoric (undrained) instead of drained");
  add_common(triaxial, *tri, "triaxial.csv");
  triaxial->callback([=] {
    refuse_config();
    const std::string kind = *undrained ? "triaxial-undrained" : "triaxial";
    run(job_from(*tri, kind, *tri_e0, [=](double e0) {
      return *undrained ? element::undrained_triaxial_test(e0, *sigma_c, *eps1_max)
                        : element::triaxial_test(e0, *sigma_c, *eps1_max);
    }));
  });

  for (const std::string kind : {"oedometer", "isotropic"}) {
    auto opts = std::make_shared<CommonOptions>();
    auto e0 = std::make_shared<double>();
    auto sigma0 = std::make_shared<double>(10.0);
    auto k0 = std::make_shared<double>(1.0);
    auto program = std::make_shared<std::string>();
    CLI::App* cmd = element->add_subcommand(
        kind, kind == "oedometer" ? "oedometric loading and unloading (Fig. 1b)" : "isotropic compression");
    cmd->add_option("--e0", *e0, "initial void ratio")->required()->check(positive());
    cmd->add_option("--sigma0", *sigma0, "initial isotropic stress in kPa")->capture_default_str()->check(positive());
    cmd->add_option("--program", *program,
                    kind == "oedometer" ? "target axial stresses in kPa, load/unload/...: 400/100/800; eps1=0.05 for a strain target"
                                        : "target mean stresses in kPa: 400/100/800")
        ->required();
    if (kind == "oedometer") {
      cmd->add_option("--k0", *k0, "initial lateral/axial stress ratio")->capture_default_str()->check(positive());
      cmd->add_flag("--log-stress", opts->log_stress, "log scale for sigma1 in the figure");
    }
    add_common(cmd, *opts, kind + ".csv");
    cmd->callback([=] {
      refuse_config();
      const auto make = [=](const std::vector<element::ProgramTarget>& targets, double e) {
        return kind == "oedometer" ? element::oedometer_test(e, *sigma0, *k0, targets)
                                   : element::isotropic_test(e, *sigma0, targets);
      };
      std::vector<element::ProgramTarget> targets;
      try {  // the other options were checked by CLI11: what is left to go wrong is the program
        targets = element::parse_program(*program);
        make(targets, *e0);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(fmt::format("--program '{}': {}", *program, e.what()));
      }
      run(job_from(*opts, kind, {*e0}, [=](double e) { return make(targets, e); }));
    });
  }

  element->callback([=] {
    if (!element->get_subcommands().empty()) return;  // the test ran (refuse_config)
    if (config->empty())
      throw std::invalid_argument("element: give a test (triaxial, oedometer, isotropic) or --config FILE");
    run(job_from_config(*config, *out_dir));
  });
}

}  // namespace mfsoil::app
