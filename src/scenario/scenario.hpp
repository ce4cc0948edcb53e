// A laboratory test as a user describes it in a config file: the sample (cuboid for the oedometer,
// cylinder for the triaxial test), the material, the initial state, the loading program, the time step,
// the WMLS settings and the outputs. docs/scenarios.md is the reference of every key; the defaults
// below are the documented ones.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cloud/point_cloud.hpp"
#include "element/lab_tests.hpp"
#include "io/config.hpp"
#include "material/material.hpp"
#include "scenario/imperfection.hpp"
#include "scenario/material_config.hpp"
#include "scenario/scheme.hpp"
#include "wmls/fit_settings.hpp"
#include "wmls/weight.hpp"

namespace mfsoil::scenario {

enum class TestKind { oedometer, triaxial };
std::string_view to_string(TestKind kind);

struct Geometry {
  double height = 0.1;    // m, along e1 (both tests)
  double width_y = 0.1;   // m, cuboid extent along e2 (oedometer)
  double width_z = 0.1;   // m, cuboid extent along e3 (oedometer)
  double diameter = 0.1;  // m, cylinder (triaxial)
  // How the cloud is made: a lattice (cloud/generators.hpp), a blue-noise filling (cloud/blue_noise.hpp),
  // or the points of a file (points_file).
  enum class Cloud { lattice, blue_noise, file };
  Cloud cloud = Cloud::lattice;
  // Target mean point spacing, m (cloud/generators.hpp). 0.01 gives 1331 points in the 0.1 m cube and
  // 1045 in the 0.1 m x 0.1 m cylinder: coarse, so that an example runs in seconds. For a cloud from a
  // file: the median nearest-neighbour distance of its points.
  double spacing = 0.01;
  double jitter = 0.0;     // lattice: random displacement as a fraction of the spacing, [0, 0.35]
  std::uint64_t seed = 1;  // of the jitter or the blue noise
  // Cloud::file: the file as given (relative to the config file's folder) and its points, tagged from
  // the shape (cloud::import_cloud), in the file's order.
  std::string points_file;
  std::shared_ptr<const cloud::PointCloud> points;
};

struct InitialState {
  double e0 = 0.0;  // initial void ratio, required, > 0: uniform, or the mean of the random field
  // Initial axial stress sigma0 (kPa, compression positive) and lateral/axial ratio k0 of the
  // oedometer: T = -diag(sigma0, k0 sigma0, k0 sigma0). The triaxial sample starts isotropic at sigma_c.
  double sigma0 = 10.0;
  double k0 = 1.0;
  // Density of the solid grains rho_s (t/m^3). The dry density follows from the void ratio,
  // rho = rho_s / (1 + e0); 2.65 is that of quartz, the mineral of Hostun sand.
  double grain_density = 2.65;
  bool gravity = false;  // g = 9.81 m/s^2 along -e1 in the momentum balance
  // A random field of the void ratio about e0 and a weak zone (initial.e0_field, initial.weak_zone).
  Imperfections imperfections;
};

// One phase of the loading program: the top plate moves at `plate_velocity` (m/s, a speed: the sign
// follows from the target, down when the target lies above the current value) until the axial stress
// sigma1 (kPa) or the axial strain eps1 = dh/h0 reaches the target.
struct LoadingPhase {
  enum class Target { axial_stress, axial_strain };
  Target target = Target::axial_stress;
  double value = 0.0;
  double plate_velocity = 1e-3;
  std::string label;  // "load to 400 kPa", for messages
};

struct Loading {
  std::vector<LoadingPhase> phases;
  double sigma_c = 100.0;          // triaxial cell pressure, kPa
  Plates plates = Plates::smooth;  // triaxial end plates (the oedometer's always slip)
  // Rough plates: each step starts the plate points from the last step's rate of their extended stress
  // (scenario::RoughPlateStress) where true; their own update alone where false.
  bool rough_plate_extension_rate = false;
};

// The rubber membrane around the triaxial sample ([membrane], scenario/membrane.hpp): with rubber = false
// the free surface carries the cell pressure alone (T n = -sigma_c n, Sect. 6.2); with rubber = true
// also the tension of a thin elastic sheet glued to it. The defaults are those of a usual latex membrane
// (docs/scenarios.md, "The rubber membrane": E_m = 1400 kPa, the typical value of ASTM D4767).
struct MembraneSettings {
  bool rubber = false;
  double thickness = 3e-4;        // t_m, m
  double youngs_modulus = 1400;   // E_m, kPa
  double poisson_ratio = 0.5;     // nu_m, [0, 0.5]: rubber is nearly incompressible
};

struct TimeStepping {
  // Time step, s. 0: dt = strain_increment * height / plate_velocity of each phase, so that every step
  // moves the plate by the same axial strain whatever the plate velocity.
  double dt = 0.0;
  double strain_increment = 2e-4;  // eps1 per step when dt = 0
  // A stress target counts as reached within this fraction of the target; the step that crosses it is
  // shortened (secant on the step length, from the state before the step) until it lands there.
  double target_tolerance = 1e-6;
  long max_steps = 1000000;  // a run that has not finished after this many steps fails
  // A step that fails (Newton or the FPM corrections do not converge, a non-finite state) is tried again
  // from the state before it with half the time step, at most this many times in a row; the steps after
  // a retried one double their length again, one halving per successful step. 0: the first failure stops
  // the run.
  int max_step_halvings = 4;
};

// degree (1..4), weight and gamma of every WMLS fit of the run, and the condition bound of the stencils
// (wmls::FitSettings); the neighbourhood of the stencils:
struct WmlsSettings : wmls::FitSettings {
  // Smoothing length of point i: h_i = margin x the distance to its `neighbours`-th nearest point
  // (itself counted; cloud::adapt_smoothing_length), refreshed before every step. 30 is three times
  // the 10 unknowns of the quadratic basis; margin 1.25 keeps the last of them off the weight's zero.
  int neighbours = 30;
  // The count for the points on an end plate (the larger of it and `neighbours` is taken): their
  // neighbourhood is half a ball, and with 30 of them on a lattice jittered by 0.35 the loose sand's
  // step turned singular at eps1 = 0.0325 in a smooth sideways shear of the sample (the smallest
  // singular value of its Jacobian 0.33; 221, 286 and 232 with 35, 40 and 50 at the plates alone, 1 519
  // on the regular lattice; docs/sparc.md, "A singular step on irregular clouds"). 40: the rough-plate
  // example's q_virial moves by at most 0.2 % to eps1 = 0.04.
  int plate_neighbours = 40;
  double margin = 1.25;
  // beta of wmls::correct_boundary_gradient at the boundary points: without it (0) the membrane of a
  // sample between rough plates zig-zags layer by layer and jittered clouds fail (docs/wmls.md,
  // "Boundary points"); 10 is the smallest of 0.5, 1, 3, 10 with which both were cured.
  double boundary_correction = 10.0;
};

// The law's internal length ([regularisation], scenario/nonlocal_void_ratio.hpp): the law is handed the
// void ratio averaged with a Gaussian of this length. 0: the local law, as without the table.
struct Regularisation {
  double length = 0.0;  // l, m
};

// [points]: point management at large strain (cloud::manage_points, docs/cloud.md "Point management"),
// off by default. The bounds are in units of the initial cloud's mean nearest-neighbour distance h0.
struct PointSettings {
  bool manage = false;
  double insert_above = 2.5;  // a hole wider than this gets a point
  double merge_below = 0.5;   // pairs closer than this are merged
};

struct OutputSettings {
  int field_interval = 25;        // steps between ParaView outputs (and cloud-quality lines); 0: first and last only
  int checkpoint_interval = 100;  // steps between checkpoints; 0: only at the end
  bool ascii_fields = false;      // VTU encoding: binary (exact, compact) or ascii (exact, readable)
  bool progress = true;           // the progress line on stderr, at most once a second
};

struct Scenario {
  TestKind test = TestKind::oedometer;
  std::string method;    // a registered scheme's name (scenario/scheme_registry.hpp); default: default_scheme()
  bool jaumann = true;   // Jaumann-Zaremba spin terms in the stress rate (off: T' = H)
  Geometry geometry;
  MaterialChoice material;  // [material]: the law and every parameter, defaults filled in
  InitialState initial;
  Loading loading;
  MembraneSettings membrane;
  TimeStepping time;
  WmlsSettings wmls;
  Regularisation regularisation;
  PointSettings points;
  OutputSettings output;
  // The table [<method>] of the chosen method (read by its scheme's registration), if present.
  std::optional<io::Config> method_table;

  std::unique_ptr<Material> make_material() const;
  // The homogeneous element test of the same path: the reference curve of a run.
  element::LabTest element_test() const;
};

// Reads and validates a scenario from the root of a config file (with any --set overrides applied).
// Every error is a ConfigError naming the key and its line. Does not call check_all_keys_used: the
// scheme (make_scheme) reads method_table first. config_dir: the folder of the config file, against
// which a relative geometry.points_file is resolved.
Scenario read_scenario(const io::Config& config, const std::filesystem::path& config_dir = {});

// The initial cloud: generated sample (sorted for locality), initial stress, void ratio (with the
// imperfections) and density, and the point field initial_void_ratio.
cloud::PointCloud make_initial_cloud(const Scenario& s);

// dt of a step of `phase`: the configured dt, or the one that moves the plate by strain_increment.
double nominal_time_step(const Scenario& s, const LoadingPhase& phase);

}  // namespace mfsoil::scenario
