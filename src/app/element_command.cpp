// `mfsoil element`: homogeneous element tests of the laboratory (isotropic, oedometric, drained and
// undrained triaxial, cyclic programs of them, simple shear, general mixed control) and response
// envelopes, from the command line or from a config file with several samples.
#include <fmt/format.h>

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>

#include "app/commands.hpp"
#include "element/curve_table.hpp"
#include "element/envelope.hpp"
#include "element/lab_tests.hpp"
#include "io/config.hpp"
#include "io/lab_figures.hpp"
#include "io/table.hpp"
#include "material/registry.hpp"
#include "scenario/material_config.hpp"

namespace mfsoil::app {
namespace {

using element::LabTest;

struct Sample {
  std::string name;  // file stem and legend entry
  LabTest test;
  std::filesystem::path csv;
};

struct ElementJob {
  std::shared_ptr<const Material> material;
  element::IntegrationSettings settings;
  bool log_stress = false;
  std::vector<Sample> samples;
  std::filesystem::path figure_stem;  // figures go to <stem>.svg, or <stem>-<kind>.svg for mixed kinds
};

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
  if (s.test.kind == "simple-shear")
    text += fmt::format("; end: gamma = {:.4f}, tau = {:.1f} kPa", t.column("gamma").back(), t.column("tau").back());
  text += fmt::format("; end: eps1 = {:.4f}, sigma1 = {:.1f} kPa, e = {:.4f}", eps1.back(), t.column("sigma1").back(),
                      t.column("e").back());
  return text + fmt::format(" -> {}", s.csv.string());
}

// Runs every sample; writes the curves and figures only when all succeeded. A failed sample leaves
// its good rows in <name>.incomplete.csv and fails the command.
void run(const ElementJob& job) {
  std::vector<io::Table> tables;
  std::vector<std::string> lines;
  for (const Sample& s : job.samples) {
    const auto start = std::chrono::steady_clock::now();
    element::ElementResult r;
    try {
      r = element::run_element_test(*job.material, s.test.initial, s.test.phases, job.settings);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("{}: {}", s.name, e.what()));
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    io::Table t = element::curve_table(r, *job.material, s.test.kind);
    if (!r.ok()) {
      auto partial = s.csv;
      partial.replace_extension(".incomplete.csv");
      io::write_csv(t, partial);
      throw std::runtime_error(fmt::format("{}: {} (good rows kept in {})", s.name, r.failure, partial.string()));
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

// The law and its parameters from the options; each error names its option.
struct MaterialOptions {
  std::string name = "hostun";
  std::vector<std::string> parameters;  // KEY=VALUE
  // The UMAT's, each with its option (the parameter's key, the option's name, the text given).
  std::vector<std::array<std::string, 3>> umat;
};

const std::map<std::string, std::string> kUmatOptions{
    {"library", "--umat-library"},   {"umat_name", "--umat-name"},        {"props", "--umat-props"},
    {"statev", "--umat-statev"},     {"void_ratio_statev", "--umat-void-ratio"}, {"isolation", "--umat-isolation"}};

std::shared_ptr<const Material> make_material(const MaterialOptions& o) {
  const auto option_of = [&](const std::string& key) -> std::string {
    if (key == "name" || key.empty()) return "--material";
    if (const auto it = kUmatOptions.find(key); it != kUmatOptions.end()) return it->second;
    return "--param " + key;
  };
  Parameters given;
  try {
    for (const std::string& item : o.parameters) {
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0)
        throw std::invalid_argument(fmt::format("--param '{}': expected KEY=VALUE, e.g. c5=-4175", item));
      try {
        given[item.substr(0, eq)] = parse_parameter(o.name, item.substr(0, eq), item.substr(eq + 1));
      } catch (const MaterialError& e) {
        throw std::invalid_argument(fmt::format("--param '{}': {}", item, e.what()));
      }
    }
    for (const auto& [key, option, value] : o.umat) {
      if (o.name != "umat")
        throw std::invalid_argument(fmt::format("{} '{}': belongs to --material umat", option, value));
      try {
        given[key] = parse_parameter("umat", key, value);
      } catch (const MaterialError& e) {
        throw std::invalid_argument(fmt::format("{} '{}': {}", option, value, e.what()));
      }
    }
    return mfsoil::make_material(o.name, given);
  } catch (const MaterialError& e) {
    throw std::invalid_argument(fmt::format("{}: {}", option_of(e.key()), e.what()));
  }
}

struct CommonOptions {
  MaterialOptions material;
  element::IntegrationSettings settings;
  bool log_stress = false;
  std::string out;
  int cycles = 1;
};

void add_common(CLI::App* cmd, CommonOptions& o, const std::string& default_out) {
  o.out = default_out;
  cmd->add_option("--out", o.out, "curve CSV file; the figure is written beside it as .svg")->capture_default_str();
  cmd->add_option("--material", o.material.name,
                  "law or preset (mfsoil materials): hostun, barodesy, hypoplasticity-hostun, hypoplasticity, "
                  "linear-elastic, umat")
      ->capture_default_str();
  cmd->add_option("--param", o.material.parameters, "material parameter KEY=VALUE (mfsoil materials lists them), repeatable");
  for (const auto& [key, option] : kUmatOptions) {
    auto* umat = &o.material.umat;
    const std::string k = key, name = option;
    const char* help = key == "library"           ? "the UMAT's shared library (.so exporting umat_)"
                       : key == "umat_name"       ? "CMNAME"
                       : key == "props"           ? "PROPS, comma separated"
                       : key == "statev"          ? "STATEV at the start, comma separated (NSTATV is their number)"
                       : key == "void_ratio_statev" ? "1-based STATEV slot holding the void ratio"
                                                    : "process (a worker process, the default) or none (in mfsoil's)";
    cmd->add_option_function<std::string>(name, [umat, k, name](const std::string& v) { umat->push_back({k, name, v}); },
                                          help);
  }
  cmd->add_option("--tolerance", o.settings.tolerance, "relative local error per integration step")
      ->capture_default_str()
      ->check(within(1e-14, 1e-2));
  cmd->add_option("--output-interval", o.settings.output_interval,
                  "axial strain between output rows; 0: one row per accepted step")
      ->capture_default_str()
      ->check(within(0.0, 0.999));
}

void add_cycles(CLI::App* cmd, CommonOptions& o) {
  cmd->add_option("--cycles", o.cycles, "run the program this many times over (a cyclic program)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
}

ElementJob job_from(const CommonOptions& o, const std::string& kind, const std::vector<double>& e0s,
                    const std::function<LabTest(double)>& make) {
  ElementJob job;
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
  job.material = make_material(o.material);
  return job;
}

// A program option: its targets (the test's stress and strain named as given), cycles times over; an
// error names the option.
std::vector<element::ProgramTarget> program_of(const std::string& text, int cycles, const char* stress_name,
                                               const char* strain_name) {
  try {
    return element::repeat(element::parse_program(text, stress_name, strain_name), cycles);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("--program '{}': {}", text, e.what()));
  }
}

// The test of a program (built once to check it, so that its error names --program).
std::function<LabTest(double)> checked(const std::string& program_text, const std::function<LabTest(double)>& make,
                                       double e0) {
  try {
    make(e0);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("--program '{}': {}", program_text, e.what()));
  }
  return make;
}

// ---- config file ----

std::vector<double> numbers(const io::Config& t, const std::string& key) {
  std::vector<double> out;
  for (const std::string& item : t.items(key)) {
    const auto v = to_number(item);
    if (!v) t.fail(key, "must be a list of numbers");
    out.push_back(*v);
  }
  return out;
}

LabTest test_from_config(const io::Config& t, const std::string& kind) {
  const auto positive = [](double v) { return v > 0; };
  const double e0 = t.required_number("e0", positive, "must be > 0");
  const int cycles = static_cast<int>(t.number("cycles", 1, [](double v) { return v >= 1 && v == std::floor(v); },
                                               "must be a whole number >= 1"));
  auto program = [&](const char* stress_name, const char* strain_name) {
    std::string text;
    for (const std::string& item : t.items("program")) text += (text.empty() ? "" : "/") + item;
    try {
      return element::repeat(element::parse_program(text, stress_name, strain_name), cycles);
    } catch (const std::invalid_argument& e) {
      t.fail("program", e.what());
    }
  };
  if (kind == "triaxial" || kind == "triaxial-undrained") {
    const double sigma_c = t.required_number("sigma_c", positive, "must be > 0 (kPa)");
    const bool drained = kind == "triaxial";
    if (t.contains("program")) {
      if (t.contains("eps1_max")) t.fail("eps1_max", "give either eps1_max or a program");
      return element::triaxial_program_test(e0, sigma_c, program("q", "eps1"), drained);
    }
    const double eps1_max = t.required_number("eps1_max", [](double v) { return v > 0 && v < 1; }, "must lie in (0, 1)");
    return drained ? element::triaxial_test(e0, sigma_c, eps1_max) : element::undrained_triaxial_test(e0, sigma_c, eps1_max);
  }
  if (kind == "oedometer") {
    const double sigma0 = t.required_number("sigma0", positive, "must be > 0 (kPa)");
    const double k0 = t.number("k0", 1.0, positive, "must be > 0");
    return element::oedometer_test(e0, sigma0, k0, program("sigma1", "eps1"));
  }
  if (kind == "isotropic") {
    const double sigma0 = t.required_number("sigma0", positive, "must be > 0 (kPa)");
    return element::isotropic_test(e0, sigma0, program("p", "eps1"));
  }
  if (kind == "simple-shear") {
    const double sigma0 = t.required_number("sigma0", positive, "must be > 0 (kPa)");
    const double k0 = t.number("k0", 1.0, positive, "must be > 0");
    const bool constant_volume = t.boolean("constant_volume", false);
    std::vector<element::ProgramTarget> targets;
    if (t.contains("program")) {
      if (t.contains("gamma_max")) t.fail("gamma_max", "give either gamma_max or a program");
      targets = program("tau", "gamma");
    } else {
      targets = {element::StrainTarget{t.required_number("gamma_max", positive, "must be > 0")}};
    }
    return element::simple_shear_test(e0, sigma0, k0, targets, constant_volume);
  }
  if (kind == "mixed") {
    const std::vector<double> sigma = numbers(t, "sigma0");
    if (sigma.size() != 3 && sigma.size() != 6)
      t.fail("sigma0", "give 3 (11 22 33) or 6 (11 22 33 12 13 23) stresses in kPa, compression positive");
    std::array<double, 6> sigma0{};
    std::copy(sigma.begin(), sigma.end(), sigma0.begin());
    const auto tables = t.tables("phase");
    if (tables.empty()) t.fail("phase", "give at least one [[test.phase]] table");
    std::vector<element::MixedPhase> phases;
    for (const io::Config& p : tables) {
      std::vector<std::pair<std::string, double>> entries;
      for (const std::string& key : p.keys()) entries.emplace_back(key, p.number(key));
      try {
        phases.push_back(element::mixed_phase(entries, p.path("")));
      } catch (const std::invalid_argument& e) {
        t.fail("phase", e.what());
      }
    }
    std::vector<element::MixedPhase> all;
    for (int c = 0; c < cycles; ++c) all.insert(all.end(), phases.begin(), phases.end());
    return element::mixed_test(e0, sigma0, all);
  }
  t.fail("kind", "must be one of isotropic, oedometer, triaxial, triaxial-undrained, simple-shear, mixed");
}

ElementJob job_from_config(const std::filesystem::path& file, const std::filesystem::path& out_dir) {
  const io::Config cfg = io::Config::load(file);
  ElementJob job;
  scenario::MaterialChoice material;
  if (auto m = cfg.table("material")) material = scenario::read_material(*m);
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
    LabTest test;
    try {
      test = test_from_config(t, kind);
    } catch (const io::ConfigError&) {
      throw;
    } catch (const std::invalid_argument& e) {  // the keys were checked: what is left is the program
      t.fail(t.contains("program") ? "program" : "kind", e.what());
    }
    job.samples.push_back({name, std::move(test), out_dir / (name + ".csv")});
  }
  cfg.check_all_keys_used();
  job.figure_stem = out_dir / "element";
  job.material = mfsoil::make_material(material.name, material.parameters);
  return job;
}

// ---- response envelopes ----

void run_envelope(const CommonOptions& o, double e0, const std::vector<double>& sigma1, double sigma3, int directions) {
  const std::shared_ptr<const Material> material = make_material(o.material);
  std::filesystem::path out = o.out;
  if (out.extension() != ".csv") throw std::invalid_argument(fmt::format("--out '{}': must end in .csv", o.out));
  io::Table table({"state", "sigma1", "sigma3", "angle_deg", "d1", "d3", "dsigma1", "dsigma3"});
  plot::Figure figure;
  figure.title = fmt::format("Response envelopes of {} at e = {:g} (compression positive)", material->name(), e0);
  figure.columns = 2;
  figure.panel_width = 480;
  figure.panel_height = 420;
  plot::Panel rates{"responses to |D| = 1", "sqrt 2 dsigma3 [kPa per unit strain]", "dsigma1 [kPa per unit strain]",
                    false, false, {}};
  plot::Panel plane{"in the Rendulic plane, scaled", "sqrt 2 sigma3 [kPa]", "sigma1 [kPa]", false, false, {}};
  std::vector<std::vector<element::EnvelopePoint>> envelopes;
  double largest = 0, smallest_stress = 1e300;
  for (std::size_t s = 0; s < sigma1.size(); ++s) {
    element::ElementState state;
    state.stress = Tensor(Vector3(-sigma1[s], -sigma3, -sigma3).asDiagonal());
    state.void_ratio = e0;
    envelopes.push_back(element::response_envelope(*material, state, directions));
    for (const auto& p : envelopes.back()) largest = std::max(largest, norm(p.response));
    smallest_stress = std::min(smallest_stress, std::hypot(sigma1[s], std::sqrt(2.0) * sigma3));
  }
  // The envelopes drawn around their states at the scale that makes the largest a quarter of the
  // smallest stress: the strain increment of the plotted responses.
  const double strain = largest > 0 ? 0.25 * smallest_stress / largest : 0.0;
  for (std::size_t s = 0; s < sigma1.size(); ++s) {
    plot::Series r{fmt::format("sigma1 = {:g} kPa", sigma1[s]), {}, {}}, around{r.label, {}, {}};
    r.colour = around.colour = static_cast<int>(s);
    for (const auto& p : envelopes[s]) {
      const double d1 = -p.response(0, 0), d3 = -p.response(1, 1);
      table.add_row({double(s + 1), sigma1[s], sigma3, p.angle * 180 / 3.14159265358979323846, -p.stretching(0, 0),
                     -p.stretching(1, 1), d1, d3});
      r.x.push_back(std::sqrt(2.0) * d3);
      r.y.push_back(d1);
      around.x.push_back(std::sqrt(2.0) * (sigma3 + strain * d3));
      around.y.push_back(sigma1[s] + strain * d1);
    }
    r.x.push_back(r.x.front());  // closed curves
    r.y.push_back(r.y.front());
    around.x.push_back(around.x.front());
    around.y.push_back(around.y.front());
    plane.series.push_back(around);
    plot::Series point{"", {std::sqrt(2.0) * sigma3}, {sigma1[s]}};
    point.markers = true;
    point.line = false;
    point.colour = static_cast<int>(s);
    plane.series.push_back(point);
    rates.series.push_back(std::move(r));
  }
  plane.title = fmt::format("in the Rendulic plane: stress increments for |D| dt = {:.3g}", strain);
  figure.panels = {rates, plane};
  io::write_csv(table, out);
  auto svg = out;
  svg.replace_extension(".svg");
  plot::write_svg(figure, svg);
  fmt::print("envelopes of {} states, {} directions -> {}\nfigure: {}\n", sigma1.size(), directions, out.string(),
             svg.string());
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

  {  // triaxial
    auto o = std::make_shared<CommonOptions>();
    auto e0 = std::make_shared<std::vector<double>>();
    auto sigma_c = std::make_shared<double>(100.0);
    auto eps1_max = std::make_shared<double>(0.3);
    auto undrained = std::make_shared<bool>(false);
    auto program = std::make_shared<std::string>();
    CLI::App* cmd = element->add_subcommand("triaxial", "triaxial compression at constant sigma_c (Fig. 2b), or a "
                                                        "(cyclic) program of q and eps1 targets");
    cmd->add_option("--e0", *e0, "initial void ratio; several (0.67,0.9) give one figure")
        ->required()
        ->delimiter(',')
        ->check(positive());
    cmd->add_option("--sigma-c", *sigma_c, "confining pressure in kPa")->capture_default_str()->check(positive());
    CLI::Option* max = cmd->add_option("--eps1-max", *eps1_max, "final axial strain dh/h0")
                           ->capture_default_str()
                           ->check(within(1e-9, 0.999));
    cmd->add_flag("--undrained", *undrained, "isochoric (undrained) instead of drained");
    cmd->add_option("--program", *program, "targets q (kPa, bare or q=80; negative: extension) and eps1=0.01, "
                                           "/-separated, instead of --eps1-max")
        ->excludes(max);
    add_common(cmd, *o, "triaxial.csv");
    add_cycles(cmd, *o);
    cmd->callback([=] {
      refuse_config();
      const std::string kind = *undrained ? "triaxial-undrained" : "triaxial";
      std::function<LabTest(double)> make = [=](double e) {
        return *undrained ? element::undrained_triaxial_test(e, *sigma_c, *eps1_max) : element::triaxial_test(e, *sigma_c, *eps1_max);
      };
      if (!program->empty()) {
        const auto targets = program_of(*program, o->cycles, "q", "eps1");
        make = checked(*program, [=](double e) { return element::triaxial_program_test(e, *sigma_c, targets, !*undrained); },
                       e0->front());
      } else if (o->cycles != 1) {
        throw std::invalid_argument("--cycles: repeats a --program");
      }
      run(job_from(*o, kind, *e0, make));
    });
  }

  for (const std::string kind : {"oedometer", "isotropic"}) {
    auto o = std::make_shared<CommonOptions>();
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
      cmd->add_flag("--log-stress", o->log_stress, "log scale for sigma1 in the figure");
    }
    add_common(cmd, *o, kind + ".csv");
    add_cycles(cmd, *o);
    cmd->callback([=] {
      refuse_config();
      const auto targets = program_of(*program, o->cycles, kind == "oedometer" ? "sigma1" : "p", "eps1");
      const auto make = [=](double e) {
        return kind == "oedometer" ? element::oedometer_test(e, *sigma0, *k0, targets)
                                   : element::isotropic_test(e, *sigma0, targets);
      };
      run(job_from(*o, kind, {*e0}, checked(*program, make, *e0)));
    });
  }

  {  // simple shear
    auto o = std::make_shared<CommonOptions>();
    auto e0 = std::make_shared<double>();
    auto sigma0 = std::make_shared<double>(100.0);
    auto k0 = std::make_shared<double>(1.0);
    auto gamma_max = std::make_shared<double>(0.2);
    auto constant_volume = std::make_shared<bool>(false);
    auto program = std::make_shared<std::string>();
    CLI::App* cmd = element->add_subcommand("simple-shear", "simple shear at constant normal stress (or volume), "
                                                            "monotonic or a (cyclic) program of gamma and tau targets");
    cmd->add_option("--e0", *e0, "initial void ratio")->required()->check(positive());
    cmd->add_option("--sigma0", *sigma0, "normal stress sigma1 in kPa (the lateral: k0 sigma0)")
        ->capture_default_str()
        ->check(positive());
    cmd->add_option("--k0", *k0, "initial lateral/normal stress ratio")->capture_default_str()->check(positive());
    CLI::Option* max = cmd->add_option("--gamma-max", *gamma_max, "final shear strain gamma")
                           ->capture_default_str()
                           ->check(within(1e-9, 10));
    cmd->add_option("--program", *program, "targets gamma=0.01 and tau (kPa, bare or tau=30), /-separated")->excludes(max);
    cmd->add_flag("--constant-volume", *constant_volume, "hold the height (undrained-like) instead of the normal stress");
    add_common(cmd, *o, "simple-shear.csv");
    add_cycles(cmd, *o);
    cmd->callback([=] {
      refuse_config();
      std::vector<element::ProgramTarget> targets{element::StrainTarget{*gamma_max}};
      if (!program->empty())
        targets = program_of(*program, o->cycles, "tau", "gamma");
      else if (o->cycles != 1)
        throw std::invalid_argument("--cycles: repeats a --program");
      const auto make = [=](double e) { return element::simple_shear_test(e, *sigma0, *k0, targets, *constant_volume); };
      run(job_from(*o, "simple-shear", {*e0}, checked(program->empty() ? "" : *program, make, *e0)));
    });
  }

  {  // general mixed control
    auto o = std::make_shared<CommonOptions>();
    auto e0 = std::make_shared<double>();
    auto sigma0 = std::make_shared<std::vector<double>>();
    auto phases = std::make_shared<std::vector<std::string>>();
    CLI::App* cmd = element->add_subcommand("mixed", "general mixed control: each of the six components stress- or "
                                                     "strain-controlled, phase by phase");
    cmd->add_option("--e0", *e0, "initial void ratio")->required()->check(positive());
    cmd->add_option("--sigma0", *sigma0, "initial stresses in kPa, compression positive: 11,22,33 or 11,22,33,12,13,23")
        ->required()
        ->delimiter(',');
    cmd->add_option("--phase", *phases,
                    "one phase: targets eps11=0.05, sigma22=100 (or rates deps11=, dsigma22=) and duration=1, comma "
                    "separated; components not given keep their strain; repeatable")
        ->required();
    add_common(cmd, *o, "mixed.csv");
    add_cycles(cmd, *o);
    cmd->callback([=] {
      refuse_config();
      if (sigma0->size() != 3 && sigma0->size() != 6)
        throw std::invalid_argument(fmt::format("--sigma0: give 3 or 6 stresses, not {}", sigma0->size()));
      std::array<double, 6> s{};
      std::copy(sigma0->begin(), sigma0->end(), s.begin());
      std::vector<element::MixedPhase> list;
      for (const std::string& text : *phases) {
        try {
          list.push_back(element::parse_mixed_phase(text));
        } catch (const std::invalid_argument& e) {
          throw std::invalid_argument(fmt::format("--phase: {}", e.what()));
        }
      }
      std::vector<element::MixedPhase> all;
      for (int c = 0; c < o->cycles; ++c) all.insert(all.end(), list.begin(), list.end());
      run(job_from(*o, "mixed", {*e0}, [=](double e) { return element::mixed_test(e, s, all); }));
    });
  }

  {  // response envelopes
    auto o = std::make_shared<CommonOptions>();
    auto e0 = std::make_shared<double>();
    auto sigma1 = std::make_shared<std::vector<double>>();
    auto sigma3 = std::make_shared<double>(100.0);
    auto directions = std::make_shared<int>(72);
    CLI::App* cmd = element->add_subcommand("envelope", "response envelopes: the stress rates of unit stretchings in all "
                                                        "directions of the Rendulic plane, at one or more states");
    cmd->add_option("--e0", *e0, "void ratio of the states")->required()->check(positive());
    cmd->add_option("--sigma1", *sigma1, "axial stresses of the states in kPa, comma separated")
        ->required()
        ->delimiter(',')
        ->check(positive());
    cmd->add_option("--sigma3", *sigma3, "lateral stress of the states in kPa")->capture_default_str()->check(positive());
    cmd->add_option("--directions", *directions, "number of directions")->capture_default_str()->check(CLI::Range(4, 100000));
    add_common(cmd, *o, "envelope.csv");
    cmd->callback([=] {
      refuse_config();
      run_envelope(*o, *e0, *sigma1, *sigma3, *directions);
    });
  }

  element->callback([=] {
    if (!element->get_subcommands().empty()) return;  // the test ran (refuse_config)
    if (config->empty())
      throw std::invalid_argument(
          "element: give a test (triaxial, oedometer, isotropic, simple-shear, mixed, envelope) or --config FILE");
    run(job_from_config(*config, *out_dir));
  });
}

}  // namespace mfsoil::app
