#include "scenario/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "cloud/cloud_quality.hpp"
#include "element/element_test.hpp"
#include "io/atomic_file.hpp"
#include "io/lab_figures.hpp"
#include "io/svg_plot.hpp"
#include "io/vtk_writer.hpp"
#include "scenario/state_check.hpp"

#ifndef MFSOIL_VERSION
#define MFSOIL_VERSION "unknown"
#endif

namespace mfsoil::scenario {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// ---- a little JSON, enough for summary.json (no JSON library is a dependency) ----
std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20)
          out += fmt::format("\\u{:04x}", static_cast<int>(ch));
        else
          out += ch;
    }
  }
  return out + "\"";
}
// Shortest round-trip form; JSON has no NaN or infinity, so those become null (never written by a
// healthy run, whose state is checked finite every step).
std::string json_number(double v) { return std::isfinite(v) ? fmt::format("{}", v) : "null"; }

std::string scenario_json(const Scenario& s, const std::string& indent) {
  const std::string i1 = indent + "  ";
  std::string o = "{\n";
  const auto kv = [&](const std::string& k, const std::string& v, bool last = false) {
    o += fmt::format("{}{}: {}{}\n", i1, json_string(k), v, last ? "" : ",");
  };
  kv("test", json_string(std::string(to_string(s.test))));
  kv("method", json_string(s.method));
  kv("jaumann", s.jaumann ? "true" : "false");
  const Geometry& g = s.geometry;
  if (s.test == TestKind::oedometer)
    kv("geometry", fmt::format("{{\"height\": {}, \"width_y\": {}, \"width_z\": {}, \"spacing\": {}, \"jitter\": {}, \"seed\": {}}}",
                               json_number(g.height), json_number(g.width_y), json_number(g.width_z), json_number(g.spacing),
                               json_number(g.jitter), g.seed));
  else
    kv("geometry", fmt::format("{{\"height\": {}, \"diameter\": {}, \"spacing\": {}, \"jitter\": {}, \"seed\": {}}}",
                               json_number(g.height), json_number(g.diameter), json_number(g.spacing), json_number(g.jitter),
                               g.seed));
  std::string mat = fmt::format("{{\"name\": {}", json_string(s.material_name));
  for (const auto& [k, v] : s.make_material()->parameters()) mat += fmt::format(", {}: {}", json_string(k), json_number(v));
  kv("material", mat + "}");
  kv("initial", fmt::format("{{\"e0\": {}, \"sigma0\": {}, \"k0\": {}, \"grain_density\": {}, \"gravity\": {}}}",
                            json_number(s.initial.e0),
                            json_number(s.test == TestKind::oedometer ? s.initial.sigma0 : s.loading.sigma_c),
                            json_number(s.test == TestKind::oedometer ? s.initial.k0 : 1.0),
                            json_number(s.initial.grain_density), s.initial.gravity ? "true" : "false"));
  std::string phases = "[";
  for (const LoadingPhase& p : s.loading.phases)
    phases += fmt::format("{}{{\"{}\": {}, \"plate_velocity\": {}}}", phases.size() > 1 ? ", " : "",
                          p.target == LoadingPhase::Target::axial_stress ? "sigma1" : "eps1", json_number(p.value),
                          json_number(p.plate_velocity));
  std::string loading = fmt::format("{{\"phases\": {}]", phases);
  if (s.test == TestKind::triaxial)
    loading += fmt::format(", \"sigma_c\": {}, \"plates\": {}", json_number(s.loading.sigma_c),
                           json_string(s.loading.plates == Plates::smooth ? "smooth" : "rough"));
  kv("loading", loading + "}");
  kv("time", fmt::format("{{\"dt\": {}, \"strain_increment\": {}, \"target_tolerance\": {}, \"max_steps\": {}}}",
                         json_number(s.time.dt), json_number(s.time.strain_increment), json_number(s.time.target_tolerance),
                         s.time.max_steps));
  kv("wmls", fmt::format("{{\"degree\": {}, \"weight\": {}, \"gamma\": {}, \"neighbours\": {}, \"margin\": {}}}",
                         s.wmls.degree, json_string(std::string(wmls::name(s.wmls.weight.kind))),
                         json_number(s.wmls.weight.gamma), s.wmls.neighbours, json_number(s.wmls.margin)));
  kv("output", fmt::format("{{\"field_interval\": {}, \"checkpoint_interval\": {}, \"encoding\": {}, \"progress\": {}}}",
                           s.output.field_interval, s.output.checkpoint_interval,
                           json_string(s.output.ascii_fields ? "ascii" : "binary"), s.output.progress ? "true" : "false"),
     true);
  return o + indent + "}";
}

std::string point_description(const cloud::PointCloud& c, wmls::PointIndex p) {
  if (p < 0 || static_cast<std::size_t>(p) >= c.size()) return "";
  const Vector3& x = c.position[static_cast<std::size_t>(p)];
  return fmt::format(", point {} ({}, x = ({:.4g}, {:.4g}, {:.4g}) m)", p, cloud::to_string(c.tag[static_cast<std::size_t>(p)]),
                     x[0], x[1], x[2]);
}

}  // namespace

Simulation::Simulation(RunInput input, Scenario scenario, std::unique_ptr<Material> material,
                       std::unique_ptr<Scheme> scheme, std::filesystem::path out_dir)
    : input_(std::move(input)),
      scenario_(std::move(scenario)),
      material_(std::move(material)),
      scheme_(std::move(scheme)),
      out_(std::move(out_dir)),
      apparatus_(Apparatus::of(scenario_)),
      operators_(scenario_.wmls) {
  cloud_ = make_initial_cloud(scenario_);
  if (static_cast<std::size_t>(scenario_.wmls.neighbours) > cloud_.size())
    throw std::invalid_argument(fmt::format("key 'wmls.neighbours' = {}: the cloud has only {} points",
                                            scenario_.wmls.neighbours, cloud_.size()));
  apparatus_.volume0 = measure(cloud_, apparatus_, *material_).volume;
  last_ = measure(cloud_, apparatus_, *material_);
  state_.top = apparatus_.height0;
  columns_ = {"step", "phase", "time", "dt", "eps1", "eps1_log", "eps_v", "sigma1", "sigma2", "sigma3", "q", "p", "e"};
  if (last_.e_c) columns_.push_back("e_c");
  begin_phase();
}

void Simulation::resume(const Checkpoint& c) {
  if (c.cloud.size() != cloud_.size())
    throw std::invalid_argument("checkpoint: its cloud does not belong to this scenario");
  cloud_ = c.cloud;
  state_ = c.state;
  last_ = measure(cloud_, apparatus_, *material_);
  resumed_from_ = last_checkpoint_ = last_fields_ = state_.step;
  if (!state_.fields.empty() && state_.fields.back().time != state_.time) last_fields_ = -1;
}

double Simulation::phase_quantity(const LoadingPhase& p, const Measurement& m) const {
  return p.target == LoadingPhase::Target::axial_stress ? m.sigma1 : m.eps1;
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
  std::vector<double> row{double(state_.step), double(phase + 1), state_.time, dt, m.eps1, m.eps1_log, m.eps_v,
                          m.sigma1, m.sigma2, m.sigma3, m.q, m.p, m.e};
  if (columns_.size() > row.size()) row.push_back(m.e_c.value_or(0.0));
  for (std::size_t k = 0; k < row.size(); ++k)
    if (!std::isfinite(row[k]))
      throw StepFailure(-1, fmt::format("the measured {} is not finite", columns_[k]));
  state_.rows.push_back(std::move(row));
}

Measurement Simulation::step_once(const Discretisation& ops, double dt, double plate_velocity, StepReport& report) {
  BoundaryConditions bc;
  bc.plate_velocity = plate_velocity;
  bc.plates = scenario_.loading.plates;
  bc.confining_pressure = scenario_.test == TestKind::triaxial ? scenario_.loading.sigma_c : 0.0;
  if (scenario_.initial.gravity) bc.gravity = Vector3(-9.81, 0, 0);
  report = scheme_->step(cloud_, ops, bc, dt);
  check_state(cloud_, *material_, fmt::format("after the {} step", scheme_->name()));
  state_.top += dt * plate_velocity;
  lagrangian_update(cloud_, apparatus_, dt, state_.top, ops);
  if (bc.plates == Plates::rough) extend_interior_to_rough_plates(cloud_, ops);
  check_state(cloud_, *material_, "after the move");
  if (!(state_.top > 0)) throw StepFailure(-1, "the top plate has reached the bottom plate");
  return measure(cloud_, apparatus_, *material_);
}

void Simulation::write_fields() {
  io::PvdSeries series(out_ / "fields.pvd", state_.fields,
                       scenario_.output.ascii_fields ? io::VtuEncoding::ascii : io::VtuEncoding::binary);
  series.write(state_.time, cloud_);
  state_.fields = series.entries();
  last_fields_ = state_.step;
}

void Simulation::write_checkpoint_now() {
  const auto path = checkpoint_path(out_, state_.step);
  write_checkpoint(path, Checkpoint{input_, state_, cloud_});
  // Keep the newest two: the one just written and its predecessor, in case the newest is damaged.
  if (last_checkpoint_ >= 0 && last_checkpoint_ != state_.step) {
    for (const auto& e : std::filesystem::directory_iterator(path.parent_path())) {
      const auto p = e.path();
      if (p != path && p != checkpoint_path(out_, last_checkpoint_) && p.extension() == ".bin") std::filesystem::remove(p);
    }
  }
  last_checkpoint_ = state_.step;
  io::write_csv(curves(), out_ / "curves.incomplete.csv");
}

void Simulation::write_summary(const RunResult& r, const std::string& status) const {
  io::AtomicFile f(out_ / "summary.json");
  auto& o = f.stream();
  o << "{\n";
  o << fmt::format("  \"status\": {},\n", json_string(status));
  o << fmt::format("  \"message\": {},\n", json_string(r.message));
  o << fmt::format("  \"version\": {},\n", json_string(MFSOIL_VERSION));
  o << fmt::format("  \"method\": {},\n", json_string(std::string(scheme_->name())));
  o << fmt::format("  \"config_file\": {},\n", json_string(input_.config_name));
  std::string overrides;
  for (const auto& [k, v] : input_.overrides) overrides += (overrides.empty() ? "" : ", ") + json_string(k + "=" + v);
  o << fmt::format("  \"overrides\": [{}],\n", overrides);
  o << fmt::format("  \"configuration\": {},\n", scenario_json(scenario_, "  "));
  o << fmt::format("  \"config_text\": {},\n", json_string(input_.config_text));
  o << fmt::format("  \"points\": {},\n", cloud_.size());
  o << fmt::format("  \"steps\": {},\n", state_.step);
  o << fmt::format("  \"restarted_from_step\": {},\n", resumed_from_ >= 0 ? std::to_string(resumed_from_) : "null");
  o << fmt::format("  \"wall_seconds\": {},\n", json_number(r.wall_seconds));
  o << fmt::format("  \"last_checkpoint_step\": {},\n", last_checkpoint_ >= 0 ? std::to_string(last_checkpoint_) : "null");
  const Measurement& m = last_;
  o << fmt::format("  \"final\": {{\"time\": {}, \"eps1\": {}, \"eps1_log\": {}, \"eps_v\": {}, \"sigma1\": {}, "
                   "\"sigma2\": {}, \"sigma3\": {}, \"q\": {}, \"p\": {}, \"e\": {}}},\n",
                   json_number(state_.time), json_number(m.eps1), json_number(m.eps1_log), json_number(m.eps_v),
                   json_number(m.sigma1), json_number(m.sigma2), json_number(m.sigma3), json_number(m.q), json_number(m.p),
                   json_number(m.e));
  o << "  \"convention\": \"compression positive: eps1 = dh/h0, eps_v = -dV/V0, sigma = -T in kPa\"\n";
  o << "}\n";
  f.commit();
}

void Simulation::finish_outputs() {
  if (last_fields_ != state_.step) write_fields();
  if (last_checkpoint_ != state_.step) write_checkpoint_now();
  const io::Table run_curves = curves();
  io::write_csv(run_curves, out_ / "curves.csv");
  std::filesystem::remove(out_ / "curves.incomplete.csv");
  // The element test of the same path, for the figure: the homogeneous reference.
  const element::LabTest ref = scenario_.element_test();
  const element::ElementResult r = element::run_element_test(*material_, ref.initial, ref.phases);
  io::Table et({"step", "phase", "time", "eps1", "eps1_log", "eps_v", "sigma1", "sigma2", "sigma3", "q", "p", "e"});
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    const element::ElementState& s = r.states[i];
    const element::ElementRow o = element::observe(s);
    et.add_row({double(i), double(s.phase + 1), s.time, o.eps1, o.eps1_log, o.eps_v, o.sigma[0], o.sigma[1], o.sigma[2],
                o.q, o.p, s.void_ratio});
  }
  io::write_csv(et, out_ / "element.csv");
  const std::string label = fmt::format("{} ({} points)", scheme_->name(), cloud_.size());
  const std::vector<io::LabCurve> figure{{label, &run_curves, false}, {"element test", &et, true}};
  plot::write_svg(io::lab_figure(std::string(to_string(scenario_.test)), figure), out_ / "curves.svg");
}

RunResult Simulation::run(const RunOptions& options) {
  const auto start = Clock::now();
  std::filesystem::create_directories(out_);
  const bool talk = scenario_.output.progress && !options.quiet;
  const auto& phases = scenario_.loading.phases;
  const int n_phases = static_cast<int>(phases.size());
  const auto quality_line = [&](const Discretisation* ops) {
    if (options.quiet) return;
    std::string counts;
    if (ops) {
      std::size_t lo = SIZE_MAX, hi = 0, sum = 0;
      for (std::size_t i = 0; i < ops->neighbours.size(); ++i) {
        const std::size_t k = ops->neighbours.of(i).size();
        lo = std::min(lo, k);
        hi = std::max(hi, k);
        sum += k;
      }
      counts = fmt::format("; neighbours min/mean/max {}/{:.1f}/{}", lo, double(sum) / double(ops->neighbours.size()), hi);
    }
    fmt::print(stderr, "quality at step {}: {}{}\n", state_.step, cloud::cloud_quality(cloud_).summary(), counts);
  };

  RunResult result;
  const long first_step = state_.step;
  double progress_at_start = -1;
  auto last_progress = start;
  const auto progress_fraction = [&] {
    if (state_.phase >= n_phases) return 1.0;
    const LoadingPhase& p = phases[static_cast<std::size_t>(state_.phase)];
    const double span = p.value - state_.phase_from;
    const double f = span != 0 ? std::clamp((phase_quantity(p, last_) - state_.phase_from) / span, 0.0, 1.0) : 0.0;
    return (state_.phase + f) / n_phases;
  };
  const auto fail = [&](long step, wmls::PointIndex point, const std::string& why) {
    result.status = RunStatus::failed;
    result.steps = state_.step;
    result.wall_seconds = wall_ + seconds_since(start);
    io::write_csv(curves(), out_ / "curves.incomplete.csv");
    result.message = fmt::format("step {}{}: {}; last good checkpoint: step {} in {}; curves up to step {} in {}", step,
                                 point_description(cloud_, point), why, last_checkpoint_,
                                 (out_ / "checkpoints").string(), state_.step, (out_ / "curves.incomplete.csv").string());
    write_summary(result, "failed");
    return result;
  };

  if (state_.step == 0 && state_.rows.empty()) {
    record_row(0.0);
    if (options.on_step) options.on_step(*this);
    write_fields();
    Discretisation ops;
    try {
      ops = operators_.build(cloud_);
    } catch (const StepFailure& e) {
      return fail(1, e.point(), e.what());
    }
    quality_line(&ops);
    write_checkpoint_now();
  }
  progress_at_start = progress_fraction();
  const auto halve_time_step = [&](const char* why) {  // time.max_step_halvings
    if (halvings_ >= scenario_.time.max_step_halvings) return false;
    ++halvings_;
    if (talk) fmt::print(stderr, "step {} failed ({}); trying again with dt / {}\n", state_.step + 1, why, 1 << halvings_);
    return true;
  };

  while (state_.phase < n_phases) {
    if (options.stop_after_steps > 0 && state_.step >= options.stop_after_steps) {
      if (last_checkpoint_ != state_.step) write_checkpoint_now();
      result.status = RunStatus::stopped;
      result.steps = state_.step;
      result.wall_seconds = wall_ + seconds_since(start);
      result.message = fmt::format("stopped after step {} as asked; continue with --restart {}", state_.step, out_.string());
      write_summary(result, "stopped");
      return result;
    }
    if (state_.step >= scenario_.time.max_steps)
      return fail(state_.step, -1, fmt::format("the program is not done after time.max_steps = {} steps", scenario_.time.max_steps));
    const LoadingPhase& p = phases[static_cast<std::size_t>(state_.phase)];
    const double v = state_.direction * p.plate_velocity;
    double dt = std::ldexp(nominal_time_step(scenario_, p), -halvings_);
    bool lands = false;
    if (p.target == LoadingPhase::Target::axial_strain) {
      const double dt_end = (apparatus_.height0 * (1.0 - p.value) - state_.top) / v;  // the step that lands on it
      if (dt_end <= dt * (1.0 + 1e-9)) {
        dt = dt_end;
        lands = true;
      }
    }
    std::optional<cloud::PointCloud> before;  // the last good state, to retry from or to keep on failure
    const double top_before = state_.top;
    const RunState scalars_before{state_.step, state_.time, state_.phase, state_.top, state_.direction, state_.phase_from, {}, {}};
    const std::size_t rows_before = state_.rows.size();
    const Measurement last_before = last_;
    const auto restore = [&] {  // back to the last good state, which a failure keeps
      if (before) cloud_ = *before;
      state_.step = scalars_before.step;
      state_.time = scalars_before.time;
      state_.phase = scalars_before.phase;
      state_.top = top_before;
      state_.direction = scalars_before.direction;
      state_.phase_from = scalars_before.phase_from;
      state_.rows.resize(rows_before);
      last_ = last_before;
    };
    StepReport report;
    const auto step_start = Clock::now();
    try {
      const Discretisation ops = operators_.build(cloud_);
      before = cloud_;
      Measurement m = step_once(ops, dt, v, report);
      if (p.target == LoadingPhase::Target::axial_stress) {
        const double sense = -state_.direction;  // +1 where the stress is to rise
        const double tol = scenario_.time.target_tolerance * p.value;
        if (sense * (m.sigma1 - p.value) >= -tol) {
          lands = true;
          // Crossed: Illinois regula falsi on the step length, each trial a full step from the state before.
          double a = 0, fa = last_.sigma1 - p.value, b = dt, fb = m.sigma1 - p.value;
          for (int k = 0; std::abs(m.sigma1 - p.value) > tol; ++k) {
            if (k == 40)
              throw StepFailure(-1, fmt::format("the step landing on {} was not found (sigma1 = {:.6g} kPa)", p.label, m.sigma1));
            const double trial = b - fb * (b - a) / (fb - fa);
            cloud_ = *before;
            state_.top = top_before;
            m = step_once(ops, trial, v, report);
            const double f = m.sigma1 - p.value;
            if ((f > 0) != (fb > 0)) {
              a = b;
              fa = fb;
            } else {
              fa *= 0.5;
            }
            b = trial;
            fb = f;
            dt = trial;
          }
        }
      }
      last_ = m;
      state_.step += 1;
      state_.time += dt;
      record_row(dt);
      if (lands) {
        state_.phase += 1;
        begin_phase();
      }
      if (options.on_step) options.on_step(*this);
      const int fi = scenario_.output.field_interval, ci = scenario_.output.checkpoint_interval;
      if (fi > 0 && state_.step % fi == 0) {
        write_fields();
        quality_line(&ops);
      }
      if (ci > 0 && state_.step % ci == 0) write_checkpoint_now();
      halvings_ = std::max(0, halvings_ - 1);
    } catch (const StepFailure& e) {
      restore();
      if (halve_time_step(e.what())) continue;
      return fail(state_.step + 1, e.point(), e.what());
    } catch (const MaterialError& e) {
      restore();
      if (halve_time_step(e.what())) continue;
      return fail(state_.step + 1, -1, e.what());
    }
    if (talk && seconds_since(last_progress) >= 1.0) {
      last_progress = Clock::now();
      const double f = progress_fraction();
      const double elapsed = seconds_since(start);
      const double per_step = elapsed / double(std::max(1L, state_.step - first_step));
      const std::string left = f > progress_at_start
                                   ? fmt::format("{:.0f} s left", elapsed * (1.0 - f) / (f - progress_at_start))
                                   : "time left unknown";
      fmt::print(stderr, "step {} | phase {}/{} {} | eps1 {:.5f} | sigma1 {:.1f} kPa | {:.3g} ms/step (last {:.3g} ms) | {}\n",
                 state_.step, std::min(state_.phase + 1, n_phases), n_phases,
                 phases[static_cast<std::size_t>(std::min(state_.phase, n_phases - 1))].label, last_.eps1, last_.sigma1,
                 1e3 * per_step, 1e3 * seconds_since(step_start), left);
    }
  }
  finish_outputs();
  result.status = RunStatus::complete;
  result.steps = state_.step;
  result.wall_seconds = wall_ + seconds_since(start);
  result.message = fmt::format("{} steps, eps1 = {:.5f}, sigma1 = {:.2f} kPa, e = {:.5f}", state_.step, last_.eps1,
                               last_.sigma1, last_.e);
  write_summary(result, "complete");
  return result;
}

}  // namespace mfsoil::scenario
