// `mfsoil run`: a laboratory test on a point cloud, from a scenario config (docs/scenarios.md).
#include <fmt/format.h>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/schemes.hpp"
#include "io/config.hpp"
#include "scenario/checkpoint.hpp"
#include "scenario/resources.hpp"
#include "scenario/scenario.hpp"
#include "scenario/simulation.hpp"

namespace mfsoil::app {
namespace {

struct RunArgs {
  std::string config;
  std::string method;              // overrides the config's `method` if given
  std::string out;                 // default: out/<config stem>
  std::vector<std::string> sets;   // KEY=VALUE
  std::string restart;             // a run folder to continue
  long stop_after_steps = 0;       // hidden: stop with a checkpoint after this step (tests, splitting runs)
  bool quiet = false;
  bool allow_large = false;        // run although the estimated memory or output exceeds the machine's
};

std::vector<std::pair<std::string, std::string>> parse_sets(const std::vector<std::string>& items) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument(fmt::format("--set '{}': expected KEY=VALUE, e.g. geometry.spacing=0.005", item));
    out.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  return out;
}

struct Prepared {
  scenario::Scenario scenario;
  std::unique_ptr<Material> material;
  std::unique_ptr<scenario::Scheme> scheme;
};

// Config text + overrides -> a validated scenario and its scheme; every error names key and line. Then the
// resources the run needs against the machine's (scenario/resources.hpp).
Prepared prepare(const scenario::RunInput& input, const std::filesystem::path& out, bool allow_large) {
  io::Config cfg = io::Config::parse(input.config_text, input.config_name);
  for (const auto& [k, v] : input.overrides) cfg.set(k, v);
  Prepared p;
  p.scenario = scenario::read_scenario(cfg);
  p.material = p.scenario.make_material();
  SchemeOptions options;
  options.jaumann = p.scenario.jaumann;
  const io::Config* table = p.scenario.method_table ? &*p.scenario.method_table : nullptr;
  try {
    p.scheme = make_scheme(p.scenario.method, *p.material, options, table);
  } catch (const io::ConfigError&) {
    throw;
  } catch (const std::invalid_argument& e) {  // not available: name where the method was chosen
    cfg.fail("method", e.what());
  }
  cfg.check_all_keys_used();
  scenario::check_resources(p.scenario, scenario::estimate_resources(p.scenario), scenario::machine_resources(out),
                            allow_large);
  return p;
}

// Files of an earlier run in the folder, removed before a fresh run so that nothing stale (a checkpoint
// with a higher step, a VTU beyond the new series) is mistaken for part of it.
void clear_previous_run(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) return;
  std::filesystem::remove_all(dir / "checkpoints");
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    const bool ours = n == "curves.csv" || n == "curves.incomplete.csv" || n == "curves.svg" || n == "element.csv" ||
                      n == "summary.json" || n == "fields.pvd" || (n.rfind("fields_", 0) == 0 && e.path().extension() == ".vtu");
    if (ours) std::filesystem::remove(e.path());
  }
}

void run(const RunArgs& a) {
  scenario::RunInput input;
  std::filesystem::path out;
  std::optional<scenario::Checkpoint> checkpoint;
  if (!a.restart.empty()) {
    if (!a.config.empty()) throw std::invalid_argument("--restart: the config comes from the checkpoint; give no CONFIG");
    if (!a.sets.empty() || !a.method.empty())
      throw std::invalid_argument("--restart: --set and --method would change the run; a restart continues it as it was");
    if (!a.out.empty() && std::filesystem::path(a.out) != std::filesystem::path(a.restart))
      throw std::invalid_argument("--restart: the run continues in its own folder; give no --out");
    out = a.restart;
    scenario::RestartPoint from = scenario::read_latest_checkpoint(out);
    if (!from.note.empty()) fmt::print(stderr, "mfsoil: warning: {}\n", from.note);
    checkpoint = std::move(from.checkpoint);
    input = checkpoint->input;
  } else {
    if (a.config.empty()) throw std::invalid_argument("run: give a CONFIG file or --restart DIR");
    input.config_name = a.config;
    input.config_text = io::read_config_file(a.config);
    input.overrides = parse_sets(a.sets);
    if (!a.method.empty()) input.overrides.emplace_back("method", a.method);
    out = a.out.empty() ? std::filesystem::path("out") / std::filesystem::path(a.config).stem() : std::filesystem::path(a.out);
  }
  Prepared p = prepare(input, out, a.allow_large);
  if (!checkpoint) clear_previous_run(out);
  scenario::Simulation sim(input, std::move(p.scenario), std::move(p.material), std::move(p.scheme), out);
  if (checkpoint) sim.resume(*checkpoint);
  if (!a.quiet)
    fmt::print(stderr, "{} {} with {} on {} points -> {}{}\n", checkpoint ? "continuing" : "running",
               scenario::to_string(sim.scenario().test), sim.scenario().method, sim.cloud().size(), out.string(),
               checkpoint ? fmt::format(" from step {}", sim.state().step) : "");
  scenario::RunOptions options;
  options.stop_after_steps = a.stop_after_steps;
  options.quiet = a.quiet;
  const scenario::RunResult r = sim.run(options);
  if (r.status == scenario::RunStatus::failed) throw std::runtime_error(r.message);
  fmt::print("{}: {} ({:.2f} s)\n", r.status == scenario::RunStatus::complete ? "done" : "stopped", r.message,
             r.wall_seconds);
  if (r.status == scenario::RunStatus::complete)
    fmt::print("curves: {}\nfigure: {}\nfields: {}\nsummary: {}\n", (out / "curves.csv").string(),
               (out / "curves.svg").string(), (out / "fields.pvd").string(), (out / "summary.json").string());
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "a laboratory test (oedometer, triaxial) on a point cloud");
  cmd->add_option("CONFIG", a->config, "scenario config (TOML), see docs/scenarios.md")->check(CLI::ExistingFile);
  cmd->add_option("--method", a->method, "time-step scheme, overriding the config's `method`")
      ->check(CLI::IsMember({"fpm", "sparc", "homogeneous"}));
  cmd->add_option("--out", a->out, "output folder (default out/<config name>)");
  cmd->add_option("--set", a->sets, "override a config value, KEY.PATH=VALUE (e.g. geometry.spacing=0.005), repeatable");
  cmd->add_option("--restart", a->restart, "continue the run in this folder from its last checkpoint")
      ->check(CLI::ExistingDirectory);
  cmd->add_flag("--quiet", a->quiet, "no progress and cloud-quality lines on stderr");
  cmd->add_flag("--allow-large", a->allow_large,
                "run although the estimated memory or output exceeds what this machine has free");
  // Hidden (no group): for the restart tests, and to split a long run by hand. Parsed here, since CLI11
  // gives hidden options no name in its messages.
  cmd->add_option_function<std::string>(
         "--stop-after-steps",
         [a](const std::string& text) {
           long steps = 0;
           const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), steps);
           if (ec != std::errc() || end != text.data() + text.size() || steps < 1)
             throw std::invalid_argument(fmt::format("--stop-after-steps {}: must be a whole number >= 1", text));
           a->stop_after_steps = steps;
         },
         "stop with a checkpoint after this step")
      ->group("");
  cmd->callback([a] { run(*a); });
}

}  // namespace mfsoil::app
