#include "scenario/scenario.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cloud/blue_noise.hpp"
#include "cloud/generators.hpp"
#include "cloud/imported_cloud.hpp"
#include "io/point_file.hpp"
#include "scenario/apparatus.hpp"
#include "scenario/deviatoric_strain.hpp"
#include "scenario/material_config.hpp"
#include "scenario/scheme_registry.hpp"

namespace mfsoil::scenario {

std::string_view to_string(TestKind kind) { return kind == TestKind::oedometer ? "oedometer" : "triaxial"; }

namespace {

const auto positive = [](double v) { return v > 0 && std::isfinite(v); };
const auto non_negative = [](double v) { return v >= 0 && std::isfinite(v); };
bool whole(double v) { return std::isfinite(v) && v == std::floor(v); }

int integer(const io::Config& c, std::string_view key, int fallback, int lo, int hi) {
  return static_cast<int>(c.number(key, fallback, [=](double v) { return whole(v) && v >= lo && v <= hi; },
                                   fmt::format("must be a whole number in [{}, {}]", lo, hi)));
}

void read_material(const io::Config& root, Scenario& s) {
  const auto m = root.table("material");
  if (m) s.material = scenario::read_material(*m);
  else s.material.parameters = mfsoil::make_material(s.material.name)->parameters();
}

cloud::SampleShape shape_of(const Scenario& s) {
  const Geometry& g = s.geometry;
  return s.test == TestKind::oedometer ? cloud::SampleShape::cuboid(g.height, g.width_y, g.width_z)
                                       : cloud::SampleShape::cylinder(g.height, g.diameter);
}

// The points of geometry.points_file, tagged from the shape; every error names the file and the line
// (CSV) or the point.
void read_points_file(const io::Config& g, Scenario& s, const std::filesystem::path& config_dir) {
  Geometry& x = s.geometry;
  for (const char* key : {"cloud", "spacing", "jitter", "seed"})
    if (g.contains(key))
      g.fail(key, "is not used with points_file: the points come from the file (its spacing is their median "
                  "nearest-neighbour distance)");
  x.cloud = Geometry::Cloud::file;
  const std::filesystem::path path = std::filesystem::path(x.points_file).is_absolute() ? std::filesystem::path(x.points_file)
                                                                                         : config_dir / x.points_file;
  io::PointFile file;
  try {
    file = io::read_point_file(path);
    cloud::ImportedCloud imported = cloud::import_cloud(file.points, shape_of(s));
    x.spacing = imported.spacing;
    x.points = std::make_shared<const cloud::PointCloud>(std::move(imported.cloud));
  } catch (const cloud::PointError& e) {
    g.fail("points_file", fmt::format("{}: {}", file.where(e.point()), e.what()));
  } catch (const std::invalid_argument& e) {
    g.fail("points_file", file.points.empty() ? std::string(e.what()) : fmt::format("{}: {}", path.string(), e.what()));
  }
}

void read_geometry(const io::Config& root, Scenario& s, const std::filesystem::path& config_dir) {
  const auto g = root.table("geometry");
  if (!g) return;
  Geometry& x = s.geometry;
  x.height = g->number("height", x.height, positive, "must be > 0 (m)");
  if (s.test == TestKind::oedometer) {
    x.width_y = g->number("width_y", x.width_y, positive, "must be > 0 (m)");
    x.width_z = g->number("width_z", x.width_z, positive, "must be > 0 (m)");
  } else {
    x.diameter = g->number("diameter", x.diameter, positive, "must be > 0 (m)");
  }
  if (g->contains("points_file")) {
    x.points_file = g->string("points_file");
    read_points_file(*g, s, config_dir);
    return;
  }
  const std::string kind = g->string("cloud", "lattice");
  if (kind == "blue-noise")
    x.cloud = Geometry::Cloud::blue_noise;
  else if (kind != "lattice")
    g->fail("cloud", "must be \"lattice\" or \"blue-noise\" (or give points_file)");
  x.spacing = g->number("spacing", x.spacing, positive, "must be > 0 (m)");
  x.jitter = g->number("jitter", x.jitter, [](double v) { return v >= 0 && v <= 0.35; }, "must lie in [0, 0.35]");
  if (x.cloud == Geometry::Cloud::blue_noise && x.jitter != 0)
    g->fail("jitter", "displaces the points of a lattice; a blue-noise cloud has none to displace (give 0 or leave it out)");
  x.seed = static_cast<std::uint64_t>(
      g->number("seed", 1.0, [](double v) { return whole(v) && v >= 0 && v < 9e15; }, "must be a whole number >= 0"));
  const double size = std::min(x.height, s.test == TestKind::oedometer ? std::min(x.width_y, x.width_z) : x.diameter / 2);
  if (x.spacing > size / 2)
    g->fail("spacing", fmt::format("must be at most half the smallest extent ({:g} m): the sample needs interior points",
                                   size / 2));
}

// A cloud from a file must carry the stencils of the [wmls] settings: enough points, and no point whose
// neighbourhood is degenerate (all its neighbours on a plane, say) even with a grown smoothing length.
void check_points_file_stencils(const io::Config& root, const Scenario& s) {
  if (!s.geometry.points) return;
  const auto g = root.table("geometry");
  cloud::PointCloud c = *s.geometry.points;
  if (static_cast<std::size_t>(s.wmls.neighbours) > c.size())
    g->fail("points_file", fmt::format("{} points are too few for wmls.neighbours = {}", c.size(), s.wmls.neighbours));
  try {
    OperatorBuilder(s.wmls).build(c);
  } catch (const StepFailure& e) {
    g->fail("points_file", fmt::format("too sparse for the WMLS stencils: {}", e.what()));
  }
}

// The range of a phase's target, the same however the program is given ([[loading.phase]] tables or
// program = [...]): a stress the sand is pushed to, a strain short of crushing the sample flat.
bool target_in_range(LoadingPhase::Target target, double value) {
  return target == LoadingPhase::Target::axial_stress ? positive(value) : value >= 0 && value < 0.9;
}
const char* target_range(LoadingPhase::Target target) {
  return target == LoadingPhase::Target::axial_stress ? "must be > 0 (kPa)" : "must lie in [0, 0.9)";
}

LoadingPhase phase_to(LoadingPhase::Target target, double value, double velocity) {
  LoadingPhase p;
  p.target = target;
  p.value = value;
  p.plate_velocity = velocity;
  p.label = target == LoadingPhase::Target::axial_stress ? fmt::format("to sigma1 = {:g} kPa", value)
                                                         : fmt::format("to eps1 = {:g}", value);
  return p;
}

void read_loading(const io::Config& root, Scenario& s) {
  const auto l = root.table("loading");
  if (!l) root.fail("loading", "is required: the loading program");
  Loading& x = s.loading;
  const double velocity = l->number("plate_velocity", 1e-3, positive, "must be > 0 (m/s, a speed)");
  if (s.test == TestKind::triaxial) {
    x.sigma_c = l->required_number("sigma_c", positive, "must be > 0 (kPa)");
    const double eps1_max = l->required_number("eps1_max", [](double v) { return v > 0 && v < 0.9; }, "must lie in (0, 0.9)");
    const std::string plates = l->string("plates", "smooth");
    if (plates == "smooth")
      x.plates = Plates::smooth;
    else if (plates == "rough")
      x.plates = Plates::rough;
    else
      l->fail("plates", "must be \"smooth\" or \"rough\"");
    const std::string stress = l->string("rough_plate_stress", "own");
    if (stress == "extension")
      x.rough_plate_extension_rate = true;
    else if (stress != "own")
      l->fail("rough_plate_stress", "must be \"own\" or \"extension\"");
    x.phases.push_back(phase_to(LoadingPhase::Target::axial_strain, eps1_max, velocity));
    return;
  }
  const auto tables = l->tables("phase");
  if (l->contains("program") == !tables.empty())
    l->fail(tables.empty() ? "program" : "phase", "give the program either as program = [...] or as [[loading.phase]] tables");
  if (!tables.empty()) {
    for (const io::Config& t : tables) {
      const bool stress = t.contains("sigma1");
      if (stress == t.contains("eps1")) t.fail(stress ? "eps1" : "sigma1", "give exactly one of sigma1 (kPa) and eps1");
      const auto target = stress ? LoadingPhase::Target::axial_stress : LoadingPhase::Target::axial_strain;
      const char* key = stress ? "sigma1" : "eps1";
      const double v = t.required_number(key, [&](double e) { return target_in_range(target, e); }, target_range(target));
      const double u = t.number("plate_velocity", velocity, positive, "must be > 0 (m/s, a speed)");
      x.phases.push_back(phase_to(target, v, u));
    }
  } else {
    std::string text;
    for (const std::string& item : l->items("program")) text += (text.empty() ? "" : "/") + item;
    try {
      for (const element::ProgramTarget& t : element::parse_program(text)) {
        if (const auto* st = std::get_if<element::StressTarget>(&t))
          x.phases.push_back(phase_to(LoadingPhase::Target::axial_stress, st->value, velocity));
        else
          x.phases.push_back(phase_to(LoadingPhase::Target::axial_strain, std::get<element::StrainTarget>(t).value, velocity));
      }
    } catch (const std::invalid_argument& e) {
      l->fail("program", e.what());
    }
    for (std::size_t i = 0; i < x.phases.size(); ++i)
      if (!target_in_range(x.phases[i].target, x.phases[i].value))
        l->fail("program", fmt::format("entry {} ({} = {:g}): {}", i + 1,
                                       x.phases[i].target == LoadingPhase::Target::axial_stress ? "sigma1" : "eps1",
                                       x.phases[i].value, target_range(x.phases[i].target)));
  }
  // A phase must move: its target differs from where the previous one ended (or the initial state).
  double sigma = s.initial.sigma0, eps = 0;
  for (std::size_t i = 0; i < x.phases.size(); ++i) {
    const LoadingPhase& p = x.phases[i];
    const double from = p.target == LoadingPhase::Target::axial_stress ? sigma : eps;
    if (std::abs(p.value - from) <= 1e-12 * std::max(1.0, std::abs(p.value)))
      l->fail(tables.empty() ? "program" : "phase",
              fmt::format("phase {} ({}) starts where it would end: successive targets must differ", i + 1, p.label));
    if (p.target == LoadingPhase::Target::axial_stress) sigma = p.value; else eps = p.value;
  }
}

void read_membrane(const io::Config& root, Scenario& s) {
  const auto m = root.table("membrane");
  if (!m) return;
  if (s.test != TestKind::triaxial) root.fail("membrane", "belongs to the triaxial test: the oedometer has rigid walls");
  MembraneSettings& x = s.membrane;
  x.rubber = m->boolean("rubber", x.rubber);
  x.thickness = m->number("thickness", x.thickness, positive, "must be > 0 (m)");
  x.youngs_modulus = m->number("youngs_modulus", x.youngs_modulus, positive, "must be > 0 (kPa)");
  x.poisson_ratio = m->number("poisson_ratio", x.poisson_ratio, [](double v) { return v >= 0 && v <= 0.5; },
                              "must lie in [0, 0.5]");
  if (x.thickness > 0.1 * s.geometry.diameter)
    m->fail("thickness", fmt::format("must be at most a tenth of the diameter ({:g} m): a membrane is a thin sheet",
                                     0.1 * s.geometry.diameter));
}

void read_time(const io::Config& root, Scenario& s) {
  const auto t = root.table("time");
  if (!t) return;
  TimeStepping& x = s.time;
  if (t->contains("dt") && t->contains("strain_increment"))
    t->fail("strain_increment", "give either dt or strain_increment, not both");
  x.dt = t->number("dt", 0.0, positive, "must be > 0 (s)");
  x.strain_increment = t->number("strain_increment", x.strain_increment, [](double v) { return v > 0 && v <= 0.1; },
                                 "must lie in (0, 0.1]");
  x.target_tolerance = t->number("target_tolerance", x.target_tolerance, [](double v) { return v >= 1e-12 && v <= 0.1; },
                                 "must lie in [1e-12, 0.1]");
  x.max_steps = static_cast<long>(t->number("max_steps", double(x.max_steps), [](double v) { return whole(v) && v >= 1; },
                                            "must be a whole number >= 1"));
  x.max_step_halvings = static_cast<int>(t->number("max_step_halvings", double(x.max_step_halvings),
                                                   [](double v) { return whole(v) && v >= 0 && v <= 20; },
                                                   "must be a whole number in [0, 20]"));
}

void read_wmls(const io::Config& root, Scenario& s) {
  const auto w = root.table("wmls");
  if (!w) return;
  WmlsSettings& x = s.wmls;
  x.degree = integer(*w, "degree", x.degree, 1, 4);
  const std::string kind = w->string("weight", "gaussian");
  try {
    x.weight.kind = wmls::weight_kind_from_name(kind);
  } catch (const std::invalid_argument&) {
    w->fail("weight", "must be \"gaussian\", \"exponential\" or \"wendland\"");
  }
  x.weight.gamma = w->number("gamma", x.weight.gamma, positive, "must be > 0");
  x.neighbours = integer(*w, "neighbours", x.neighbours, 4, 1000);
  x.plate_neighbours = integer(*w, "plate_neighbours", x.plate_neighbours, 4, 1000);
  x.margin = w->number("margin", x.margin, [](double v) { return v > 1 && v <= 4; }, "must lie in (1, 4]");
  x.boundary_correction = w->number("boundary_correction", x.boundary_correction,
                                    [](double v) { return v >= 0 && v <= 100; }, "must lie in [0, 100]");
}

void read_regularisation(const io::Config& root, Scenario& s) {
  const auto r = root.table("regularisation");
  if (!r) return;
  // Longer than the sample the average is the sample's mean: nothing is left to regularise, and the
  // cost grows with the square of the points.
  const double size = s.test == TestKind::triaxial ? std::max(s.geometry.height, s.geometry.diameter)
                                                   : std::max({s.geometry.height, s.geometry.width_y, s.geometry.width_z});
  s.regularisation.length =
      r->number("length", s.regularisation.length, [&](double v) { return v >= 0 && v <= size; },
                fmt::format("must lie in [0, {:g}] (m, at most the sample's size; 0: the local law)", size));
}

void read_points(const io::Config& root, Scenario& s) {
  const auto t = root.table("points");
  if (!t) return;
  PointSettings& x = s.points;
  x.manage = t->boolean("manage", x.manage);
  x.merge_below = t->number("merge_below", x.merge_below, [](double v) { return v > 0 && v < 1; }, "must lie in (0, 1)");
  x.insert_above = t->number("insert_above", x.insert_above, [](double v) { return v > 1 && v <= 10; },
                             "must lie in (1, 10]");
  if (x.insert_above < 2 * x.merge_below)
    t->fail("insert_above", fmt::format("must be at least twice points.merge_below ({:g}): a new point would be merged "
                                        "again",
                                        2 * x.merge_below));
  // The rubber membrane's stretches refer to the initial positions of its points, which a new point
  // does not have.
  if (x.manage && s.membrane.rubber)
    t->fail("manage", "cannot be used with membrane.rubber = true: a new membrane point has no initial position");
}

void read_output(const io::Config& root, Scenario& s) {
  const auto o = root.table("output");
  if (!o) return;
  OutputSettings& x = s.output;
  x.field_interval = integer(*o, "field_interval", x.field_interval, 0, 1000000000);
  x.checkpoint_interval = integer(*o, "checkpoint_interval", x.checkpoint_interval, 0, 1000000000);
  const std::string encoding = o->string("encoding", "binary");
  if (encoding != "binary" && encoding != "ascii") o->fail("encoding", "must be \"binary\" or \"ascii\"");
  x.ascii_fields = encoding == "ascii";
  x.progress = o->boolean("progress", x.progress);
}

}  // namespace

Scenario read_scenario(const io::Config& c, const std::filesystem::path& config_dir) {
  Scenario s;
  const std::string test = c.string("test");
  if (test == "oedometer")
    s.test = TestKind::oedometer;
  else if (test == "triaxial")
    s.test = TestKind::triaxial;
  else
    c.fail("test", "must be \"oedometer\" or \"triaxial\"");
  s.method = c.string("method", default_scheme());
  if (!find_scheme(s.method)) c.fail("method", "must be " + quoted_choices(scheme_names()));
  s.jaumann = c.boolean("jaumann", s.jaumann);

  read_geometry(c, s, config_dir);
  read_material(c, s);
  const auto init = c.table("initial");
  if (!init) c.fail("initial", "is required: give at least initial.e0");
  s.initial.e0 = init->required_number("e0", positive, "must be > 0");
  if (s.test == TestKind::oedometer) {
    s.initial.sigma0 = init->number("sigma0", s.initial.sigma0, positive, "must be > 0 (kPa)");
    s.initial.k0 = init->number("k0", s.initial.k0, positive, "must be > 0");
  }
  s.initial.grain_density = init->number("grain_density", s.initial.grain_density, positive, "must be > 0 (t/m^3)");
  s.initial.gravity = init->boolean("gravity", s.initial.gravity);
  s.initial.imperfections = read_imperfections(*init, shape_of(s), s.initial.e0);
  read_loading(c, s);
  read_membrane(c, s);
  read_time(c, s);
  read_wmls(c, s);
  check_points_file_stencils(c, s);
  read_regularisation(c, s);
  read_points(c, s);
  read_output(c, s);

  // The table of the method that runs goes to its scheme (make_scheme); the other schemes' tables may
  // stay in the file (to switch with --method) and are not checked.
  for (const std::string& m : scheme_names()) {
    if (m == s.method)
      s.method_table = c.table(m);
    else
      c.skip(m);
  }
  return s;
}

std::unique_ptr<Material> Scenario::make_material() const {
  return mfsoil::make_material(material.name, material.parameters);
}

element::LabTest Scenario::element_test() const {
  if (test == TestKind::triaxial) return element::triaxial_test(initial.e0, loading.sigma_c, loading.phases.at(0).value);
  std::vector<element::ProgramTarget> program;
  for (const LoadingPhase& p : loading.phases) {
    if (p.target == LoadingPhase::Target::axial_stress)
      program.emplace_back(element::StressTarget{p.value});
    else
      program.emplace_back(element::StrainTarget{p.value});
  }
  return element::oedometer_test(initial.e0, initial.sigma0, initial.k0, program);
}

cloud::PointCloud make_initial_cloud(const Scenario& s) {
  const Geometry& g = s.geometry;
  cloud::PointCloud c;
  Tensor T = Tensor::Zero();
  if (s.test == TestKind::oedometer)
    T.diagonal() << -s.initial.sigma0, -s.initial.k0 * s.initial.sigma0, -s.initial.k0 * s.initial.sigma0;
  else
    T = -s.loading.sigma_c * Tensor::Identity();
  if (g.cloud == Geometry::Cloud::file) {
    c = *g.points;
  } else if (g.cloud == Geometry::Cloud::blue_noise) {
    cloud::BlueNoiseSpec spec;
    spec.spacing = g.spacing;
    spec.seed = g.seed;
    c = cloud::make_blue_noise(shape_of(s), spec);
  } else if (s.test == TestKind::oedometer) {
    cloud::CuboidSpec spec;
    spec.height = g.height;
    spec.width_y = g.width_y;
    spec.width_z = g.width_z;
    spec.spacing = g.spacing;
    spec.jitter = g.jitter;
    spec.seed = g.seed;
    c = cloud::make_cuboid(spec);
  } else {
    cloud::CylinderSpec spec;
    spec.height = g.height;
    spec.diameter = g.diameter;
    spec.spacing = g.spacing;
    spec.jitter = g.jitter;
    spec.seed = g.seed;
    c = cloud::make_cylinder(spec);
  }
  cloud::sort_for_locality(c, g.spacing);
  c.void_ratio = initial_void_ratios(s.initial.imperfections, s.initial.e0, c.position);
  for (std::size_t i = 0; i < c.size(); ++i) {
    c.stress[i] = T;
    c.density[i] = s.initial.grain_density / (1.0 + c.void_ratio[i]);  // dry density of the grain skeleton
  }
  c.add_scalar_field(kInitialVoidRatio) = c.void_ratio;
  return c;
}

double nominal_time_step(const Scenario& s, const LoadingPhase& phase) {
  if (s.time.dt > 0) return s.time.dt;
  return s.time.strain_increment * s.geometry.height / phase.plate_velocity;
}

}  // namespace mfsoil::scenario
