// The run loop of `mfsoil run`: phases and their end conditions, the operators before every step, the
// scheme's step, the Lagrangian update, the measurements and the observers (curves, figure, ParaView
// series, checkpoints, summary, progress). docs/scenarios.md describes the loop and every output file.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "cloud/point_cloud.hpp"
#include "io/table.hpp"
#include "material/material.hpp"
#include "scenario/apparatus.hpp"
#include "scenario/checkpoint.hpp"
#include "scenario/scenario.hpp"
#include "scenario/scheme.hpp"

namespace mfsoil::scenario {

class Simulation;

struct RunOptions {
  // > 0: stop after this many accepted steps (in all, counted from the start of the run), with a
  // checkpoint there; for tests of the restart and for splitting a long run by hand.
  long stop_after_steps = 0;
  // Called after every accepted step (and once for the initial state), e.g. by tests that compare
  // every point with the element test.
  std::function<void(const Simulation&)> on_step;
  bool quiet = false;  // no progress or quality lines on stderr
};

enum class RunStatus { complete, stopped, failed };

struct RunResult {
  RunStatus status = RunStatus::complete;
  std::string message;  // one line: what failed where (failed), or where it stopped
  long steps = 0;
  double wall_seconds = 0;
};

class Simulation {
 public:
  // A fresh run into out_dir (created): the initial cloud of the scenario. material: the one the scheme
  // uses (it must outlive the scheme, so the simulation owns both).
  Simulation(RunInput input, Scenario scenario, std::unique_ptr<Material> material, std::unique_ptr<Scheme> scheme,
             std::filesystem::path out_dir);
  // Continues from a checkpoint (its input must be the one this scenario was built from).
  void resume(const Checkpoint& checkpoint);

  // Runs to the end of the loading program (or the stop / a failure). Writes into the out folder:
  // curves.csv (curves.incomplete.csv while running and after a failure), curves.svg, element.csv,
  // fields.pvd + fields_*.vtu, checkpoints/, summary.json.
  RunResult run(const RunOptions& options = {});

  const Scenario& scenario() const { return scenario_; }
  const Apparatus& apparatus() const { return apparatus_; }
  const cloud::PointCloud& cloud() const { return cloud_; }
  const RunState& state() const { return state_; }
  const Measurement& measurement() const { return last_; }  // of the current state
  const Material& material() const { return *material_; }
  io::Table curves() const;  // the rows so far, with the column names of curves.csv
  const std::filesystem::path& out_dir() const { return out_; }

 private:
  struct Attempt;
  Measurement step_once(const Discretisation& ops, double dt, double plate_velocity, StepReport& report);
  void begin_phase();
  double phase_quantity(const LoadingPhase& p, const Measurement& m) const;
  void record_row(double dt);
  void write_fields();
  void write_checkpoint_now();
  void write_summary(const RunResult& result, const std::string& status) const;
  void finish_outputs();

  RunInput input_;
  Scenario scenario_;
  std::unique_ptr<Material> material_;  // declared before scheme_: destroyed after it
  std::unique_ptr<Scheme> scheme_;
  std::filesystem::path out_;
  Apparatus apparatus_;
  OperatorBuilder operators_;
  cloud::PointCloud cloud_;
  RunState state_;
  Measurement last_;
  long resumed_from_ = -1;
  long last_checkpoint_ = -1;
  long last_fields_ = -1;
  double wall_ = 0;
  int halvings_ = 0;  // of the time step in force after failed steps (time.max_step_halvings)
  std::vector<std::string> columns_;
};

}  // namespace mfsoil::scenario
