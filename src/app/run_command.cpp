// `mfsoil run`: a laboratory test on a point cloud, from a scenario config (docs/scenarios.md).
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/schemes.hpp"
#include "io/config.hpp"
#include "scenario/checkpoint.hpp"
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

// Config text + overrides -> a validated scenario and its scheme; every error names key and line.
Prepared prepare(const scenario::RunInput& input) {
  io::Config cfg = io::Config::parse(input.config_text, input.config_name);
  for (const auto& [k, v] : input.overrides) cfg.set(k, v);
  Prepared p;
  p.scenario = scenario::read_scenario(cfg);
  p.material = p.scenario.make_material();
  SchemeOptions options;
  options.jaumann = p.scenario.jaumann;
  // [solver]: the linear solves of the schemes that have them; kept (unchecked) for the homogeneous
  // scheme, so that --method can switch, as the other method's table is.
  const std::optional<io::Config> solver = p.scenario.method == "homogeneous" ? std::nullopt : cfg.table("solver");
  if (p.scenario.method == "homogeneous") cfg.skip("solver");
  options.solver_table = solver ? &*solver : nullptr;
  const io::Config* table = p.scenario.method_table ? &*p.scenario.method_table : nullptr;
  try {
    p.scheme = make_scheme(p.scenario.method, *p.material, options, table);
  } catch (const io::ConfigError&) {
    throw;
  } catch (const solve::SettingsError&) {  // the command line's PETSc options: no key of the file to name
    throw;
  } catch (const std::invalid_argument& e) {  // not available: name where the method was chosen
    cfg.fail("method", e.what());
  }
  cfg.check_all_keys_used();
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
    checkpoint = scenario::read_checkpoint(scenario::latest_checkpoint(out));
    input = checkpoint->input;
  } else {
    if (a.config.empty()) throw std::invalid_argument("run: give a CONFIG file or --restart DIR");
    std::ifstream in(a.config, std::ios::binary);
    if (!in) throw std::invalid_argument(fmt::format("CONFIG '{}': cannot be read", a.config));
    std::stringstream text;
    text << in.rdbuf();
    input.config_name = a.config;
    input.config_text = text.str();
    input.overrides = parse_sets(a.sets);
    if (!a.method.empty()) input.overrides.emplace_back("method", a.method);
    out = a.out.empty() ? std::filesystem::path("out") / std::filesystem::path(a.config).stem() : std::filesystem::path(a.out);
  }
  Prepared p = prepare(input);
  if (!checkpoint) clear_previous_run(out);
  const scenario::Scheme& scheme = *p.scheme;
  scenario::Simulation sim(input, std::move(p.scenario), std::move(p.material), std::move(p.scheme), out);
  if (checkpoint) sim.resume(*checkpoint);
  if (!a.quiet) {
    // The linear solver follows the cloud ([solver] preset "auto"): the line says which one this run takes.
    const std::string solver = linear_solver_of(scheme, sim.cloud().size());
    fmt::print(stderr, "{} {} with {} on {} points -> {}{}{}\n", checkpoint ? "continuing" : "running",
               scenario::to_string(sim.scenario().test), sim.scenario().method, sim.cloud().size(), out.string(),
               checkpoint ? fmt::format(" from step {}", sim.state().step) : "",
               solver.empty() ? "" : fmt::format("; linear solver {}", solver));
  }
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
  // Hidden (no group): for the restart tests, and to split a long run by hand.
  cmd->add_option("--stop-after-steps", a->stop_after_steps, "stop with a checkpoint after this step")
      ->group("")
      ->check(CLI::PositiveNumber);
  cmd->callback([a] { run(*a); });
}

}  // namespace mfsoil::app
