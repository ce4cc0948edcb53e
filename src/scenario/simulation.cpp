#include "scenario/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>

#include "cloud/cloud_quality.hpp"
#include "scenario/deviatoric_strain.hpp"
#include "scenario/material_fields.hpp"
#include "scenario/nonlocal_void_ratio.hpp"
#include "scenario/observers.hpp"
#include "scenario/state_check.hpp"
#include "solve/petsc.hpp"

namespace mfsoil::scenario {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string point_description(const cloud::PointCloud& c, wmls::PointIndex p) {
  if (p < 0 || static_cast<std::size_t>(p) >= c.size()) return "";
  const Vector3& x = c.position[static_cast<std::size_t>(p)];
  return fmt::format(", point {} ({}, x = ({:.4g}, {:.4g}, {:.4g}) m)", p, cloud::to_string(c.tag[static_cast<std::size_t>(p)]),
                     x[0], x[1], x[2]);
}

// Whether the law admits a stress and void ratio at a point, with the point's state variables in states.
AdmissibleState admitted_by(const Material& material, const MaterialStates& states) {
  return [&material, &states](std::size_t i, const Tensor& stress, double void_ratio) {
    return !material.inadmissible(stress, void_ratio, states.at(i, 0.0).variables);
  };
}

std::string signal_name(int signal) {
  return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : fmt::format("signal {}", signal);
}

}  // namespace

std::string_view to_string(RunStatus status) {
  switch (status) {
    case RunStatus::complete: return "complete";
    case RunStatus::stopped: return "stopped";
    case RunStatus::interrupted: return "interrupted";
    case RunStatus::failed: return "failed";
  }
  return "unknown";
}

double phase_quantity(const LoadingPhase& p, const Measurement& m) {
  return p.target == LoadingPhase::Target::axial_stress ? m.sigma1 : m.eps1;
}

// The length of a step and what it does to its phase.
struct Simulation::StepPlan {
  const LoadingPhase* phase = nullptr;
  double dt = 0;
  double plate_velocity = 0;  // m/s, signed
  bool lands = false;         // the step ends on the phase's target
};

// The state before a step, to try it again from or to keep on failure.
struct Simulation::Snapshot {
  cloud::PointCloud cloud;
  long step = 0;
  double time = 0;
  int phase = 0;
  double top = 0, direction = 0, phase_from = 0;
  std::size_t rows = 0;
  Measurement last;
  MembraneLoad last_load;
};

struct Simulation::Failure {
  long step = 0;
  wmls::PointIndex point = -1;
  std::string why;
};

Simulation::Simulation(RunInput input, Scenario scenario, std::unique_ptr<Material> material,
                       std::unique_ptr<Scheme> scheme, std::filesystem::path out_dir,
                       std::optional<cloud::PointCloud> initial_cloud)
    : input_(std::move(input)),
      scenario_(std::move(scenario)),
      material_(std::move(material)),
      scheme_(std::move(scheme)),
      out_(std::move(out_dir)),
      apparatus_(Apparatus::of(scenario_)),
      operators_(scenario_.wmls) {
  cloud_ = initial_cloud ? std::move(*initial_cloud) : make_initial_cloud(scenario_);
  cloud_.add_scalar_field(kDeviatoricStrain);
  add_state_fields(*material_, cloud_);
  if (static_cast<std::size_t>(scenario_.wmls.neighbours) > cloud_.size())
    throw std::invalid_argument(fmt::format("key 'wmls.neighbours' = {}: the cloud has only {} points",
                                            scenario_.wmls.neighbours, cloud_.size()));
  assign_solid_volumes(cloud_, apparatus_);
  update_nonlocal_void_ratio(cloud_, scenario_.regularisation.length);
  if (const double l = scenario_.regularisation.length, s = mean_spacing(cloud_); l > 0 && l < s && solve::first_rank())
    fmt::print(stderr, "warning: regularisation.length = {:g} m is below the cloud's spacing {:.3g} m: the average reaches "
               "little beyond the nearest neighbours, and the width of a shear band is still the cloud's\n", l, s);
  if (scenario_.points.manage) {
    // h0 of the initial cloud, which a restart makes again from the config: the bounds stay the same.
    cloud::PointManagement& m = management_.emplace();
    m.spacing = cloud::cloud_quality(cloud_).mean_distance;
    m.insert_above = scenario_.points.insert_above;
    m.merge_below = scenario_.points.merge_below;
    m.fit = scenario_.wmls;
    m.neighbours = scenario_.wmls.neighbours;
    m.margin = scenario_.wmls.margin;
    m.solid_volume = kSolidVolume;
    cloud::number_points(cloud_, m.point_id);
  }
  reference_ = ReferenceSample::of(cloud_, apparatus_);
  // The membrane's reference geometry is the initial cloud's, which a restart makes again from the config.
  if (scenario_.membrane.rubber) membrane_.emplace(cloud_, scenario_.membrane, scenario_.wmls);
  last_ = measured(last_load_);
  state_.top = apparatus_.height0;
  columns_ = {"step",   "phase",       "time",   "dt",     "eps1", "eps1_log", "eps_v", "eps_v_geometry",
              "sigma1", "sigma1_virial", "sigma1_mean", "sigma2", "sigma3", "q", "p", "e"};
  if (last_.e_c) columns_.push_back("e_c");
  begin_phase();
}

Simulation::~Simulation() = default;

void Simulation::resume(const Checkpoint& c) {
  if (!management_ && c.cloud.size() != cloud_.size())
    throw std::invalid_argument("checkpoint: its cloud does not belong to this scenario");
  if (!c.cloud.scalar_fields.count(kSolidVolume) || !c.cloud.scalar_fields.count(kDeviatoricStrain) ||
      (!c.state.rows.empty() && c.state.rows[0].size() != columns_.size()))
    throw std::invalid_argument("checkpoint: written by an earlier version of mfsoil (no solid volumes or deviatoric "
                                "strains, other curve columns); start the run again");
  cloud_ = c.cloud;
  state_ = c.state;
  update_nonlocal_void_ratio(cloud_, scenario_.regularisation.length);
  if (state_.plate_area_scale > 0)
    reference_.triangulate_on(cloud_, apparatus_, state_.surface_volume0, state_.plate_area_scale);
  last_ = measured(last_load_);
  resumed_from_ = state_.step;
}

// With a rubber membrane its load at the current positions (into `load`) enters the virial.
Measurement Simulation::measured(MembraneLoad& load) const {
  if (!membrane_) return measure(cloud_, apparatus_, reference_, *material_);
  load = membrane_->load(cloud_);
  return measure(cloud_, apparatus_, reference_, *material_, &load);
}

void Simulation::begin_phase() {
  if (state_.phase >= static_cast<int>(scenario_.loading.phases.size())) return;
  const LoadingPhase& p = scenario_.loading.phases[static_cast<std::size_t>(state_.phase)];
  state_.phase_from = phase_quantity(p, last_);
  state_.direction = p.value > state_.phase_from ? -1.0 : 1.0;  // towards a higher stress or strain: down
}

io::Table Simulation::curves() const {
  io::Table t(columns_);
  for (const auto& row : state_.rows) t.add_row(row);
  return t;
}

void Simulation::record_row(double dt) {
  const Measurement& m = last_;
  const int phase = std::min(state_.phase, static_cast<int>(scenario_.loading.phases.size()) - 1);
  std::vector<double> row{double(state_.step), double(phase + 1), state_.time, dt,       m.eps1,   m.eps1_log, m.eps_v,
                          m.eps_v_geometry,    m.sigma1,          m.sigma1_virial, m.sigma1_mean, m.sigma2, m.sigma3,
                          m.q,                 m.p,               m.e};
  if (columns_.size() > row.size()) row.push_back(m.e_c.value_or(0.0));
  for (std::size_t k = 0; k < row.size(); ++k)
    if (!std::isfinite(row[k]))
      throw StepFailure(-1, fmt::format("the measured {} is not finite", columns_[k]));
  state_.rows.push_back(std::move(row));
}

// ---- the stages of a step ----

// The phase's dt at the step halvings in force; a strain target is landed on exactly (the last step is
// shortened to the plate position h0 (1 - target)).
Simulation::StepPlan Simulation::choose_step_length(const LoadingPhase& p) const {
  StepPlan plan{&p, std::ldexp(nominal_time_step(scenario_, p), -halvings_), state_.direction * p.plate_velocity, false};
  if (p.target == LoadingPhase::Target::axial_strain) {
    const double dt_end = (apparatus_.height0 * (1.0 - p.value) - state_.top) / plan.plate_velocity;
    if (dt_end <= plan.dt * (1.0 + 1e-9)) {
      plan.dt = dt_end;
      plan.lands = true;
    }
  }
  return plan;
}

// The scheme's step from the current state (whose membrane load is last_load_), the move, and what the
// lab measures then, with the membrane's load there (into `load`).
Measurement Simulation::step_once(const Discretisation& ops, double dt, double plate_velocity, StepReport& report,
                                  MembraneLoad& load) {
  BoundaryConditions bc;
  bc.plate_velocity = plate_velocity;
  bc.plates = scenario_.loading.plates;
  bc.confining_pressure = apparatus_.sigma_c;
  bc.gravity = Vector3(-apparatus_.gravity, 0, 0);
  if (membrane_) {
    // Lagged: from the positions at the step's start (docs/scenarios.md, "The rubber membrane").
    bc.membrane_pressure = last_load_.pressure;
    bc.membrane_traction = last_load_.traction;
  }
  material_->set_time(analysis_time(state_));
  std::optional<RoughPlateStress> plates;
  if (bc.plates == Plates::rough && scenario_.loading.rough_plate_extension_rate) {
    const MaterialStates states(*material_, cloud_);
    plates.emplace(cloud_, dt, admitted_by(*material_, states));
  }
  {
    const solve::ProfiledEvent timed("SchemeStep");
    report = scheme_->step(cloud_, ops, bc, dt);
  }
  check_state(cloud_, *material_, fmt::format("after the {} step", scheme_->name()));
  accumulate_deviatoric_strain(cloud_, ops, dt);
  state_.top += dt * plate_velocity;
  lagrangian_update(cloud_, apparatus_, dt, state_.top, ops);
  if (bc.plates == Plates::rough) {
    const MaterialStates states(*material_, cloud_);
    if (plates)
      plates->extend(cloud_, ops, admitted_by(*material_, states));
    else
      extend_interior_to_rough_plates(cloud_, ops, admitted_by(*material_, states));
  }
  check_state(cloud_, *material_, "after the move");
  // e_nl of every state, made where the state is (here, at the start, after a change of the points, on
  // resuming): what the outputs of this state show and the next step's law is handed.
  update_nonlocal_void_ratio(cloud_, scenario_.regularisation.length);
  if (!(state_.top > 0)) throw StepFailure(-1, "the top plate has reached the bottom plate");
  return measured(load);
}

// A stress target that the step crossed: the step is repeated from the state before it with the length
// found by Illinois regula falsi on sigma1(dt) - target.
void Simulation::land_on_stress_target(const Discretisation& ops, const LoadingPhase& p, StepPlan& plan, Measurement& m,
                                       const Snapshot& before, StepReport& report, MembraneLoad& load) {
  const double sense = -state_.direction;  // +1 where the stress is to rise
  const double tol = scenario_.time.target_tolerance * p.value;
  if (sense * (m.sigma1 - p.value) < -tol) return;  // not reached yet
  plan.lands = true;
  double a = 0, fa = before.last.sigma1 - p.value, b = plan.dt, fb = m.sigma1 - p.value;
  for (int k = 0; std::abs(m.sigma1 - p.value) > tol; ++k) {
    if (k == 40)
      throw StepFailure(-1, fmt::format("the step landing on {} was not found (sigma1 = {:.6g} kPa)", p.label, m.sigma1));
    const double trial = b - fb * (b - a) / (fb - fa);
    cloud_ = before.cloud;
    state_.top = before.top;
    m = step_once(ops, trial, plan.plate_velocity, report, load);
    const double f = m.sigma1 - p.value;
    if ((f > 0) != (fb > 0)) {
      a = b;
      fa = fb;
    } else {
      fa *= 0.5;
    }
    b = trial;
    fb = f;
    plan.dt = trial;
  }
}

Measurement Simulation::take_step(const Discretisation& ops, StepPlan& plan, const Snapshot& before, StepReport& report,
                                  MembraneLoad& load) {
  Measurement m = step_once(ops, plan.dt, plan.plate_velocity, report, load);
  if (plan.phase->target == LoadingPhase::Target::axial_stress)
    land_on_stress_target(ops, *plan.phase, plan, m, before, report, load);
  return m;
}

void Simulation::record(const StepPlan& plan, const Measurement& m, MembraneLoad load) {
  last_ = m;
  last_load_ = std::move(load);
  state_.step += 1;
  state_.time += plan.dt;
  record_row(plan.dt);
  if (plan.lands) {
    state_.phase += 1;
    begin_phase();
  }
}

void Simulation::manage_points(bool talk) {
  if (!management_) return;
  const cloud::PointCloud before = cloud_;
  const std::size_t was = cloud_.size();
  cloud::ManagementReport r;
  try {  // a failure keeps the last good state
    r = cloud::manage_points(cloud_, *management_);
    if (r.changed()) check_state(cloud_, *material_, "after point management");
  } catch (const wmls::StencilError& e) {
    cloud_ = before;
    throw StepFailure(e.point(), fmt::format("point management: {}", e.what()));
  } catch (const StepFailure&) {
    cloud_ = before;
    throw;
  }
  if (!r.changed()) return;
  update_nonlocal_void_ratio(cloud_, scenario_.regularisation.length);
  state_.points_added += static_cast<long>(r.added);
  state_.points_merged += static_cast<long>(r.merged);
  scheme_->points_changed();
  follow_surface(before);
  if (talk && solve::first_rank())
    fmt::print(stderr, "after step {}: {} points added, {} merged ({} -> {} points)\n", state_.step, r.added, r.merged,
               was, cloud_.size());
}

// The boundary surface triangulated again on the current points, so that a checkpoint's cloud alone
// gives it again (a restart continues exactly), and what the lab measures on it.
void Simulation::follow_surface(const cloud::PointCloud& before) {
  reference_.follow(before, cloud_, apparatus_);
  state_.surface_volume0 = reference_.surface_volume0;
  state_.plate_area_scale = reference_.plate_area_scale;
  last_ = measured(last_load_);
}

const Discretisation& Simulation::build_operators() {
  const bool rough = scenario_.loading.plates == Plates::rough;
  return operators_.current(cloud_, rough || scheme_->reads_every_operator(cloud_.size()));
}

Simulation::Snapshot Simulation::snapshot() const {
  return Snapshot{cloud_,     state_.step,      state_.time,         state_.phase, state_.top,
                  state_.direction, state_.phase_from, state_.rows.size(), last_, last_load_};
}

void Simulation::restore(const Snapshot& s) {
  cloud_ = s.cloud;
  state_.step = s.step;
  state_.time = s.time;
  state_.phase = s.phase;
  state_.top = s.top;
  state_.direction = s.direction;
  state_.phase_from = s.phase_from;
  state_.rows.resize(s.rows);
  last_ = s.last;
  last_load_ = s.last_load;
}

bool Simulation::halve_time_step(const std::string& why, bool talk) {  // time.max_step_halvings
  if (halvings_ >= scenario_.time.max_step_halvings) return false;
  ++halvings_;
  if (talk && solve::first_rank()) fmt::print(stderr, "step {} failed ({}); trying again with dt / {}\n", state_.step + 1, why, 1 << halvings_);
  return true;
}

std::optional<Simulation::Failure> Simulation::initial_step(const Observers& observers) {
  const auto start = Clock::now();
  record_row(0.0);
  const Discretisation* ops = nullptr;
  try {
    ops = &build_operators();
  } catch (const StepFailure& e) {
    return Failure{1, e.point(), e.what()};
  }
  observers.stepped(*this, StepInfo{*ops, seconds_since(start)});
  return std::nullopt;
}

// Point management, the operators of the current configuration, step length, the step (tried again from
// the state before it with half the length after a failure), the landing on a target, the record, then
// the observers.
std::optional<Simulation::Failure> Simulation::advance(const Observers& observers, bool talk) {
  const LoadingPhase& phase = scenario_.loading.phases[static_cast<std::size_t>(state_.phase)];
  try {
    manage_points(talk);
  } catch (const StepFailure& e) {
    return Failure{state_.step + 1, e.point(), e.what()};
  }
  for (;;) {
    const auto start = Clock::now();
    const Discretisation* ops = nullptr;
    std::optional<Snapshot> before;  // taken after the operators, which set the smoothing lengths
    // On several ranks each holds the whole problem and takes every decision itself: alike, unless
    // something failed on one alone (solve::expect_same_on_all_ranks).
    const auto agree = [&](bool failed) {
      solve::expect_same_on_all_ranks(failed ? 1 : 0, fmt::format("the outcome of step {}", state_.step + 1));
    };
    try {
      ops = &build_operators();
      before = snapshot();
      StepPlan plan = choose_step_length(phase);
      StepReport report;
      MembraneLoad load;
      const Measurement m = take_step(*ops, plan, *before, report, load);
      record(plan, m, std::move(load));
    } catch (const StepFailure& e) {
      agree(true);
      if (before) restore(*before);
      if (halve_time_step(e.what(), talk)) continue;
      return Failure{state_.step + 1, e.point(), e.what()};
    } catch (const MaterialError& e) {
      agree(true);
      if (before) restore(*before);
      if (halve_time_step(e.what(), talk)) continue;
      return Failure{state_.step + 1, e.point(), e.what()};
    } catch (const std::runtime_error& e) {
      // Not the step's numerical failure but an error of its work (PETSc's, a stencil that cannot be
      // built, a broken surface), which a shorter step would meet again: the run stops at this step, from
      // the state before it, as after a failure.
      agree(true);
      if (before) restore(*before);
      const auto* stencil = dynamic_cast<const wmls::StencilError*>(&e);
      return Failure{state_.step + 1, stencil ? stencil->point() : -1, e.what()};
    }
    agree(false);
    halvings_ = std::max(0, halvings_ - 1);
    if (management_) follow_surface(cloud_);
    observers.stepped(*this, StepInfo{*ops, seconds_since(start)});
    return std::nullopt;
  }
}

// ---- the run ----

RunResult Simulation::run(const RunOptions& options) {
  const auto start = Clock::now();
  solve::on_first_rank([&] { std::filesystem::create_directories(out_); });
  const bool talk = scenario_.output.progress && !options.quiet;
  StepCallback callback(options.on_step);
  FieldSeries fields(out_, state_.fields, scenario_.output);
  QualityLine quality(scenario_.output.field_interval, !options.quiet);
  Checkpoints checkpoints(out_, scenario_.output.checkpoint_interval);
  CurveFiles curve_files(out_, checkpoints);
  Summary summary(out_ / "summary.json", checkpoints);
  ProgressLine progress(talk);
  const Observers observers{&callback, &fields, &quality, &checkpoints, &curve_files, &summary, &progress};

  const auto result = [&](RunStatus status, std::string message, int signal = 0) {
    return RunResult{status, std::move(message), state_.step, seconds_since(start), signal};
  };
  const auto failure = [&](const Failure& f) {
    return result(RunStatus::failed,
                  fmt::format("step {} ({} eps1 = {:.6g}){}: {}; last good checkpoint: step {} in {}; curves up to step {} in {}",
                              f.step, f.step > state_.step ? "from" : "at", last_.eps1,
                              point_description(cloud_, f.point), f.why, checkpoints.last_step(),
                              (out_ / "checkpoints").string(), state_.step, (out_ / "curves.incomplete.csv").string()));
  };
  const auto end = [&](const RunResult& r) {
    observers.ended(*this, r);
    return r;
  };
  const auto& phases = scenario_.loading.phases;
  try {
    observers.started(*this);
    if (state_.step == 0 && state_.rows.empty())
      if (const auto f = initial_step(observers)) return end(failure(*f));
    const long first_step = state_.step;
    while (state_.phase < static_cast<int>(phases.size())) {
      if (options.stop_after_steps > 0 && state_.step >= options.stop_after_steps)
        return end(result(RunStatus::stopped, fmt::format("stopped after step {} as asked; continue with --restart {}",
                                                          state_.step, out_.string())));
      if (const int signal = options.interruption ? options.interruption() : 0)
        return end(result(RunStatus::interrupted, fmt::format("interrupted by {} after step {}; continue with --restart {}",
                                                              signal_name(signal), state_.step, out_.string()),
                          signal));
      if (state_.step >= scenario_.time.max_steps)
        return end(failure(
            {state_.step + 1, -1, fmt::format("the program is not done after time.max_steps = {} steps", scenario_.time.max_steps)}));
      // -log_view: the first step of this process (from rest, unless resumed) apart from the later ones.
      const solve::ProfiledStage stage(state_.step == first_step ? "First step" : "Later steps");
      if (const auto f = advance(observers, talk)) return end(failure(*f));
    }
    return end(result(RunStatus::complete, fmt::format("{} steps, eps1 = {:.5f}, sigma1 = {:.2f} kPa, e = {:.5f}", state_.step,
                                                       last_.eps1, last_.sigma1, last_.e)));
  } catch (const std::runtime_error& e) {
    // An output that could not be written (a full disk, a folder taken away): the run fails at the step
    // whose outputs they were, naming it, and says so in the summary if that can still be written. (An
    // error within a step is that step's failure: advance.)
    const RunResult r = failure({state_.step, -1, e.what()});
    try {
      if (solve::first_rank()) {
        curve_files.ended(*this, r);
        summary.ended(*this, r);
      }
    } catch (const std::runtime_error&) {
    }
    return r;
  }
}

}  // namespace mfsoil::scenario
