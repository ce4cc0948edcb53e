#include "scenario/observers.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <variant>
#include <nlohmann/json.hpp>

#include "cloud/cloud_quality.hpp"
#include "element/curve_table.hpp"
#include "element/element_test.hpp"
#include "io/atomic_file.hpp"
#include "io/lab_figures.hpp"
#include "io/svg_plot.hpp"
#include "solve/petsc.hpp"

#ifndef MFSOIL_VERSION
#define MFSOIL_VERSION "unknown"
#endif

namespace mfsoil::scenario {

void Observers::started(const Simulation& s) const {
  solve::on_first_rank([&] {
    for (Observer* o : list_) o->started(s);
  });
}
void Observers::stepped(const Simulation& s, const StepInfo& info) const {
  const solve::ProfiledEvent timed("Outputs");
  solve::on_first_rank([&] {
    for (Observer* o : list_) o->stepped(s, info);
  });
}
void Observers::ended(const Simulation& s, const RunResult& r) const {
  solve::on_first_rank([&] {
    for (Observer* o : list_) o->ended(s, r);
  });
}

bool at_interval(long step, int interval) { return step == 0 || (interval > 0 && step % interval == 0); }

void StepCallback::stepped(const Simulation& s, const StepInfo&) {
  if (f_) f_(s);
}

// ---- fields.pvd ----

FieldSeries::FieldSeries(std::filesystem::path dir, std::vector<io::PvdEntry>& entries, const OutputSettings& settings)
    : dir_(std::move(dir)), entries_(entries), settings_(settings) {}

void FieldSeries::started(const Simulation& s) {
  // A resumed run's newest VTU is of the checkpoint's step if its time is the state's.
  last_ = s.resumed_from();
  if (!entries_.empty() && entries_.back().time != s.state().time) last_ = -1;
}

void FieldSeries::stepped(const Simulation& s, const StepInfo&) {
  if (at_interval(s.state().step, settings_.field_interval)) write(s);
}

void FieldSeries::ended(const Simulation& s, const RunResult& r) {
  if (r.status == RunStatus::complete && last_ != s.state().step) write(s);
}

void FieldSeries::write(const Simulation& s) {
  io::PvdSeries series(dir_ / "fields.pvd", entries_, settings_.ascii_fields ? io::VtuEncoding::ascii : io::VtuEncoding::binary);
  series.write(s.state().time, s.cloud());
  entries_ = series.entries();
  last_ = s.state().step;
}

// ---- the cloud-quality line ----

void QualityLine::stepped(const Simulation& s, const StepInfo& info) {
  if (!print_ || !at_interval(s.state().step, interval_)) return;
  const Discretisation& d = info.operators;
  std::string counts;
  if (!d.stencils.empty())
    counts = fmt::format("; neighbours min/mean/max {}/{:.1f}/{}; condition max {:.3g} p99 {:.3g}, {} stencils grown",
                         d.neighbours_min, d.neighbours_mean, d.neighbours_max, d.condition_max, d.condition_p99, d.grown);
  fmt::print(stderr, "quality at step {}: {}{}\n", s.state().step, cloud::cloud_quality(s.cloud()).summary(), counts);
}

// ---- checkpoints ----

void Checkpoints::started(const Simulation& s) { last_ = s.resumed_from(); }

void Checkpoints::stepped(const Simulation& s, const StepInfo&) {
  if (at_interval(s.state().step, interval_)) write(s);
}

void Checkpoints::ended(const Simulation& s, const RunResult& r) {
  if (r.status != RunStatus::failed && last_ != s.state().step) write(s);
}

void Checkpoints::write(const Simulation& s) {
  const long step = s.state().step;
  const auto path = checkpoint_path(dir_, step);
  write_checkpoint(path, Checkpoint{s.input(), s.state(), s.cloud()});
  // Keep the newest two: the one just written and its predecessor, in case the newest is damaged.
  if (last_ >= 0 && last_ != step) {
    for (const auto& e : std::filesystem::directory_iterator(path.parent_path())) {
      const auto p = e.path();
      if (p != path && p != checkpoint_path(dir_, last_) && p.extension() == ".bin") std::filesystem::remove(p);
    }
  }
  last_ = step;
}

// ---- curves ----

void CurveFiles::stepped(const Simulation& s, const StepInfo&) {
  if (checkpoints_.last_step() == s.state().step) io::write_csv(s.curves(), dir_ / "curves.incomplete.csv");
}

void CurveFiles::ended(const Simulation& s, const RunResult& r) {
  if (r.status != RunStatus::complete) {
    io::write_csv(s.curves(), dir_ / "curves.incomplete.csv");
    return;
  }
  const io::Table run_curves = s.curves();
  io::write_csv(run_curves, dir_ / "curves.csv");
  std::filesystem::remove(dir_ / "curves.incomplete.csv");
  // The element test of the same path, for the figure: the homogeneous reference.
  const element::LabTest ref = s.scenario().element_test();
  const element::ElementResult e = element::run_element_test(s.material(), ref.initial, ref.phases);
  const io::Table et = element::curve_table(e, s.material(), ref.kind);
  io::write_csv(et, dir_ / "element.csv");
  const std::string label = fmt::format("{} ({} points)", s.method(), s.cloud().size());
  const std::vector<io::LabCurve> figure{{label, &run_curves, false}, {"element test", &et, true}};
  plot::write_svg(io::lab_figure(std::string(to_string(s.scenario().test)), figure), dir_ / "curves.svg");
}

// ---- summary.json ----

namespace {

using Json = nlohmann::ordered_json;  // keys in the order written

Json scenario_json(const Scenario& s) {
  Json o;
  o["test"] = std::string(to_string(s.test));
  o["method"] = s.method;
  o["jaumann"] = s.jaumann;
  const Geometry& g = s.geometry;
  Json geometry;
  geometry["height"] = g.height;
  if (s.test == TestKind::oedometer) {
    geometry["width_y"] = g.width_y;
    geometry["width_z"] = g.width_z;
  } else {
    geometry["diameter"] = g.diameter;
  }
  geometry["cloud"] = g.cloud == Geometry::Cloud::lattice ? "lattice" : g.cloud == Geometry::Cloud::blue_noise ? "blue-noise" : "file";
  if (!g.points_file.empty()) geometry["points_file"] = g.points_file;
  geometry["spacing"] = g.spacing;
  geometry["jitter"] = g.jitter;
  geometry["seed"] = g.seed;
  o["geometry"] = geometry;
  Json material;
  material["name"] = s.material.name;
  for (const auto& [k, v] : s.material.parameters) std::visit([&, key = k](const auto& x) { material[key] = x; }, v);
  o["material"] = material;
  const bool oedometer = s.test == TestKind::oedometer;
  o["initial"] = {{"e0", s.initial.e0},
                  {"sigma0", oedometer ? s.initial.sigma0 : s.loading.sigma_c},
                  {"k0", oedometer ? s.initial.k0 : 1.0},
                  {"grain_density", s.initial.grain_density},
                  {"gravity", s.initial.gravity}};
  if (const auto& f = s.initial.imperfections.field)
    o["initial"]["e0_field"] = {{"std", f->std},
                                {"correlation_length", f->correlation_length},
                                {"covariance", f->covariance == RandomFieldSpec::Covariance::gaussian ? "gaussian" : "exponential"},
                                {"seed", f->seed},
                                {"modes", f->modes}};
  if (const auto& z = s.initial.imperfections.zone) {
    Json zone = {{"shape", z->shape == WeakZone::Shape::sphere ? "sphere" : "slab"},
                 {"centre", {z->centre[0], z->centre[1], z->centre[2]}},
                 {"e0", z->e0}};
    if (z->shape == WeakZone::Shape::sphere) zone["radius"] = z->radius;
    else zone["thickness"] = z->thickness, zone["normal"] = {z->normal[0], z->normal[1], z->normal[2]};
    o["initial"]["weak_zone"] = zone;
  }
  Json phases = Json::array();
  for (const LoadingPhase& p : s.loading.phases)
    phases.push_back({{p.target == LoadingPhase::Target::axial_stress ? "sigma1" : "eps1", p.value},
                      {"plate_velocity", p.plate_velocity}});
  Json loading;
  loading["phases"] = phases;
  if (!oedometer) {
    loading["sigma_c"] = s.loading.sigma_c;
    loading["plates"] = s.loading.plates == Plates::smooth ? "smooth" : "rough";
    loading["rough_plate_stress"] = s.loading.rough_plate_extension_rate ? "extension" : "own";
  }
  o["loading"] = loading;
  if (!oedometer)
    o["membrane"] = {{"rubber", s.membrane.rubber},
                     {"thickness", s.membrane.thickness},
                     {"youngs_modulus", s.membrane.youngs_modulus},
                     {"poisson_ratio", s.membrane.poisson_ratio}};
  o["time"] = {{"dt", s.time.dt},
               {"strain_increment", s.time.strain_increment},
               {"target_tolerance", s.time.target_tolerance},
               {"max_steps", s.time.max_steps},
               {"max_step_halvings", s.time.max_step_halvings}};
  o["wmls"] = {{"degree", s.wmls.degree},
               {"weight", std::string(wmls::name(s.wmls.weight.kind))},
               {"gamma", s.wmls.weight.gamma},
               {"neighbours", s.wmls.neighbours},
               {"plate_neighbours", s.wmls.plate_neighbours},
               {"margin", s.wmls.margin}};
  o["regularisation"] = {{"length", s.regularisation.length}};
  o["output"] = {{"field_interval", s.output.field_interval},
                 {"checkpoint_interval", s.output.checkpoint_interval},
                 {"encoding", s.output.ascii_fields ? "ascii" : "binary"},
                 {"progress", s.output.progress}};
  return o;
}

}  // namespace

void Summary::started(const Simulation& s) { write(s, "running", "", 0.0); }

void Summary::ended(const Simulation& s, const RunResult& r) { write(s, std::string(to_string(r.status)), r.message, r.wall_seconds); }

void Summary::write(const Simulation& s, const std::string& status, const std::string& message, double wall_seconds) const {
  Json o;
  o["status"] = status;
  o["message"] = message;
  o["version"] = MFSOIL_VERSION;
  o["method"] = std::string(s.method());
  o["config_file"] = s.input().config_name;
  Json overrides = Json::array();
  for (const auto& [k, v] : s.input().overrides) overrides.push_back(k + "=" + v);
  o["overrides"] = overrides;
  o["configuration"] = scenario_json(s.scenario());
  o["config_text"] = s.input().config_text;
  o["points"] = s.cloud().size();
  o["steps"] = s.state().step;
  o["restarted_from_step"] = s.resumed_from() >= 0 ? Json(s.resumed_from()) : Json(nullptr);
  o["wall_seconds"] = wall_seconds;
  o["last_checkpoint_step"] = checkpoints_.last_step() >= 0 ? Json(checkpoints_.last_step()) : Json(nullptr);
  const Measurement& m = s.measurement();
  o["final"] = {{"time", s.state().time}, {"eps1", m.eps1},           {"eps1_log", m.eps1_log},
                {"eps_v", m.eps_v},       {"eps_v_geometry", m.eps_v_geometry}, {"sigma1", m.sigma1},
                {"sigma1_virial", m.sigma1_virial}, {"sigma1_mean", m.sigma1_mean}, {"sigma2", m.sigma2}, {"sigma3", m.sigma3},
                {"q", m.q},               {"p", m.p},                 {"e", m.e}};
  if (s.scenario().test == TestKind::triaxial) {
    const BarrelProfile b = barrel_profile(s.cloud());
    o["barrel"] = b.layers.empty() ? Json(nullptr)
                                   : Json{{"layers", b.layers.size()},
                                          {"bulge", b.bulge},
                                          {"residual", b.residual},
                                          {"zig_zag", b.zig_zag ? Json(*b.zig_zag) : Json(nullptr)}};
  }
  o["warnings"] = warnings(s);
  o["convention"] = "compression positive: eps1 = dh/h0, eps_v = -dV/V0, sigma = -T in kPa";
  io::AtomicFile f(path_);
  // JSON has no NaN or infinity: such numbers are written null (never by a healthy run, whose state is
  // checked finite every step); bytes of a config file that are not UTF-8 are replaced, not refused.
  f.stream() << o.dump(2, ' ', false, Json::error_handler_t::replace) << '\n';
  f.commit();
}

std::vector<std::string> warnings(const Simulation& s) {
  const auto& cols = s.columns();
  const auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(cols.begin(), cols.end(), name) - cols.begin());
  };
  const std::size_t step = column("step"), eps1 = column("eps1"), v = column("eps_v"), vg = column("eps_v_geometry");
  double largest = 0;
  const std::vector<double>* first = nullptr;
  for (const auto& row : s.state().rows) {
    const double d = std::abs(row[v] - row[vg]);
    if (d > kVolumeStrainMismatch && !first) first = &row;
    largest = std::max(largest, d);
  }
  if (!first) return {};
  return {fmt::format("eps_v (mass balance) and eps_v_geometry (boundary surface) differ by more than {:g} from step {} "
                      "(eps1 = {:.5f}), by up to {:.3g}: the void ratios and the boundary points disagree on the volume",
                      kVolumeStrainMismatch, (*first)[step], (*first)[eps1], largest)};
}

// ---- the progress line ----

double program_fraction(const Simulation& s) {
  const auto& phases = s.scenario().loading.phases;
  const int n = static_cast<int>(phases.size());
  const RunState& st = s.state();
  if (st.phase >= n) return 1.0;
  const LoadingPhase& p = phases[static_cast<std::size_t>(st.phase)];
  const double span = p.value - st.phase_from;
  const double f = span != 0 ? std::clamp((phase_quantity(p, s.measurement()) - st.phase_from) / span, 0.0, 1.0) : 0.0;
  return (st.phase + f) / n;
}

std::string readable_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  // The bounds where three significant digits would round up to the next unit ("1e+03 ms", "60 s").
  if (seconds < 0.9995) return fmt::format("{:.3g} ms", 1e3 * seconds);
  if (seconds < 59.95) return fmt::format("{:.3g} s", seconds);
  const auto whole = static_cast<long long>(std::llround(seconds));
  if (whole < 3600) return fmt::format("{} min {:02d} s", whole / 60, whole % 60);
  const long long minutes = (whole + 30) / 60;
  return fmt::format("{} h {:02d} min", minutes / 60, minutes % 60);
}

void ProgressLine::started(const Simulation& s) {
  start_ = last_ = Clock::now();
  first_step_ = printed_step_ = s.state().step;
  fraction_at_start_ = program_fraction(s);
}

void ProgressLine::stepped(const Simulation& s, const StepInfo& info) {
  last_step_seconds_ = info.seconds;
  if (!print_ || s.state().step == first_step_ || std::chrono::duration<double>(Clock::now() - last_).count() < 1.0) return;
  print(s);
}

void ProgressLine::ended(const Simulation& s, const RunResult&) {
  if (print_ && s.state().step != printed_step_) print(s);
}

void ProgressLine::print(const Simulation& s) {
  last_ = Clock::now();
  const long step = printed_step_ = s.state().step;
  const auto& phases = s.scenario().loading.phases;
  const int n = static_cast<int>(phases.size());
  const double f = program_fraction(s), elapsed = std::chrono::duration<double>(last_ - start_).count();
  const double per_step = elapsed / double(std::max(1L, step - first_step_));
  const std::string left = f > fraction_at_start_
                               ? readable_duration(elapsed * (1.0 - f) / (f - fraction_at_start_)) + " left"
                               : "time left unknown";
  const Measurement& m = s.measurement();
  const std::string mismatch =
      std::abs(m.eps_v - m.eps_v_geometry) > kVolumeStrainMismatch
          ? fmt::format(" | warning: eps_v {:.5f} (mass balance) but {:.5f} (boundary surface)", m.eps_v, m.eps_v_geometry)
          : "";
  const int phase = std::min(s.state().phase, n - 1);
  const std::string points = s.scenario().points.manage
                                 ? fmt::format(" | {} points ({} added, {} merged)", s.cloud().size(),
                                               s.state().points_added, s.state().points_merged)
                                 : "";
  fmt::print(stderr, "step {} | phase {}/{} {} | eps1 {:.5f} | sigma1 {:.1f} kPa{} | {}/step (last {}) | {}{}\n", step,
             phase + 1, n, phases[static_cast<std::size_t>(phase)].label, m.eps1, m.sigma1, points,
             readable_duration(per_step), readable_duration(last_step_seconds_), left, mismatch);
}

}  // namespace mfsoil::scenario
