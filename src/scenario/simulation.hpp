// The run loop of `mfsoil run`: phases and their end conditions, and for every step the operators of the
// current configuration, the step length, the scheme's step (tried again at half the length after a
// failure), the Lagrangian update, the landing on a target, the measurements and the record; the outputs
// (curves, ParaView series, checkpoints, summary, progress and cloud-quality lines) are observers of the
// step (scenario/observers.hpp). docs/scenarios.md describes the loop and every output file.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cloud/point_cloud.hpp"
#include "cloud/point_management.hpp"
#include "io/table.hpp"
#include "material/material.hpp"
#include "scenario/apparatus.hpp"
#include "scenario/checkpoint.hpp"
#include "scenario/measurement.hpp"
#include "scenario/membrane.hpp"
#include "scenario/scenario.hpp"
#include "scenario/scheme.hpp"

namespace mfsoil::scenario {

class Simulation;
class Observers;

struct RunOptions {
  // > 0: stop after this many accepted steps (in all, counted from the start of the run), with a
  // checkpoint there; for tests of the restart and for splitting a long run by hand.
  long stop_after_steps = 0;
  // Called after every accepted step (and once for the initial state), e.g. by tests that compare
  // every point with the element test; on several ranks on the first rank alone, as every observer.
  std::function<void(const Simulation&)> on_step;
  // Asked after every accepted step: a signal number (SIGINT, SIGTERM) ends the run there with a
  // checkpoint and the status interrupted; 0 goes on. On several ranks every rank must give the same
  // answer (solve::largest_of_ranks).
  std::function<int()> interruption;
  bool quiet = false;  // no progress or quality lines on stderr
};

enum class RunStatus { complete, stopped, interrupted, failed };
std::string_view to_string(RunStatus status);

struct RunResult {
  RunStatus status = RunStatus::complete;
  std::string message;  // one line: what failed where (failed), or where it stopped
  long steps = 0;
  double wall_seconds = 0;
  int signal = 0;  // interrupted: the signal
};

// The quantity a phase's target is on: sigma1 or eps1.
double phase_quantity(const LoadingPhase& phase, const Measurement& m);

class Simulation {
 public:
  // A fresh run into out_dir (created): the initial cloud of the scenario, made here or given (the one
  // make_initial_cloud(scenario) made, e.g. to check it first). material: the one the scheme uses (it
  // must outlive the scheme, so the simulation owns both).
  Simulation(RunInput input, Scenario scenario, std::unique_ptr<Material> material, std::unique_ptr<Scheme> scheme,
             std::filesystem::path out_dir, std::optional<cloud::PointCloud> initial_cloud = std::nullopt);
  ~Simulation();
  // Continues from a checkpoint (its input must be the one this scenario was built from).
  void resume(const Checkpoint& checkpoint);

  // Runs to the end of the loading program (or the stop, an interruption, a failure). Writes into the
  // out folder: curves.csv (curves.incomplete.csv while running and after a failure), curves.svg,
  // element.csv, fields.pvd + fields_*.vtu, checkpoints/, summary.json.
  RunResult run(const RunOptions& options = {});

  const RunInput& input() const { return input_; }
  const Scenario& scenario() const { return scenario_; }
  std::string_view method() const { return scheme_->name(); }
  const Apparatus& apparatus() const { return apparatus_; }
  const ReferenceSample& reference() const { return reference_; }
  const cloud::PointCloud& cloud() const { return cloud_; }
  const RunState& state() const { return state_; }
  const Measurement& measurement() const { return last_; }  // of the current state
  const Material& material() const { return *material_; }
  io::Table curves() const;  // the rows so far, with the column names of curves.csv
  const std::vector<std::string>& columns() const { return columns_; }  // of curves.csv
  const std::filesystem::path& out_dir() const { return out_; }
  long resumed_from() const { return resumed_from_; }  // the checkpoint's step, or -1 for a fresh run

 private:
  struct StepPlan;
  struct Snapshot;
  struct Failure;
  // The stages of a step, in order.
  StepPlan choose_step_length(const LoadingPhase& phase) const;
  Measurement take_step(const Discretisation& ops, StepPlan& plan, const Snapshot& before, StepReport& report,
                        MembraneLoad& load);
  Measurement step_once(const Discretisation& ops, double dt, double plate_velocity, StepReport& report,
                        MembraneLoad& load);
  void land_on_stress_target(const Discretisation& ops, const LoadingPhase& phase, StepPlan& plan, Measurement& m,
                             const Snapshot& before, StepReport& report, MembraneLoad& load);
  void record(const StepPlan& plan, const Measurement& m, MembraneLoad load);
  // Between steps, with [points] manage: the cloud's holes filled and crowded pairs merged; the
  // measurements' surface then follows the points (after every accepted step too).
  void manage_points(bool talk);
  void follow_surface(const cloud::PointCloud& before);
  // One accepted step with its retries and its observers; the failure that stopped it, if any.
  std::optional<Failure> advance(const Observers& observers, bool talk);
  std::optional<Failure> initial_step(const Observers& observers);
  // The operators of the current configuration, of every point or of this rank's share: those the
  // scheme's step reads (Scheme::reads_every_operator) and, between rough plates, the plate points'
  // neighbourhoods, which the extension of the interior's stress reads (extend_interior_to_rough_plates).
  const Discretisation& build_operators();
  Snapshot snapshot() const;
  void restore(const Snapshot& s);
  bool halve_time_step(const std::string& why, bool talk);
  void begin_phase();
  Measurement measured(MembraneLoad& load) const;  // of the current state
  void record_row(double dt);

  RunInput input_;
  Scenario scenario_;
  std::unique_ptr<Material> material_;  // declared before scheme_: destroyed after it
  std::unique_ptr<Scheme> scheme_;
  std::filesystem::path out_;
  Apparatus apparatus_;
  OperatorBuilder operators_;
  cloud::PointCloud cloud_;
  ReferenceSample reference_;
  std::optional<RubberMembrane> membrane_;  // with membrane.rubber
  std::optional<cloud::PointManagement> management_;  // with points.manage
  RunState state_;
  // What the lab measures in the current state and, with a rubber membrane, the membrane's load at its
  // positions, which the measurement takes and the next step takes as its lagged load: computed once a
  // state. Both belong to the state: set by an accepted step, a restore or a resume, never by a trial.
  Measurement last_;
  MembraneLoad last_load_;
  long resumed_from_ = -1;
  int halvings_ = 0;  // of the time step in force after failed steps (time.max_step_halvings)
  std::vector<std::string> columns_;
};

}  // namespace mfsoil::scenario
