#include "scenario/resources.hpp"

#include <fmt/format.h>

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "element/element_test.hpp"
#include "scenario/scheme_registry.hpp"

namespace mfsoil::scenario {

namespace {

// The columns of curves.csv (Simulation: 16, and e_c for a critical-state law).
constexpr double kCurveColumns = 17, kCsvBytesPerValue = 25;

// The generators' lattice steps along an extent: max(1, round(length / spacing)) (cloud/generators.hpp).
double lattice_steps(double length, double spacing) { return std::max(1.0, std::round(length / spacing)); }

// Points of the initial cloud as cloud::make_cuboid and cloud::make_cylinder generate it, in double:
// exact as long as the counts are below 2^53, whatever the geometry.
double cloud_points(const Scenario& s) {
  const Geometry& g = s.geometry;
  const double nx = lattice_steps(g.height, g.spacing);
  if (s.test == TestKind::oedometer)
    return (nx + 1) * (lattice_steps(g.width_y, g.spacing) + 1) * (lattice_steps(g.width_z, g.spacing) + 1);
  const double nr = lattice_steps(0.5 * g.diameter, g.spacing);
  double per_layer = 1;  // the axis point, then ring k with round(2 pi k) points
  if (nr <= 1e6)
    for (double k = 1; k <= nr; ++k) per_layer += std::round(2 * std::numbers::pi * k);
  else
    per_layer += std::numbers::pi * nr * (nr + 1);
  return (nx + 1) * per_layer;
}

// Steps to the end of the program: the strain of each phase (for stress targets, from the element test of
// the same path) over the strain of one step. A program the element test cannot follow to its end is
// counted as far as it got.
double program_steps(const Scenario& s) {
  const auto material = s.make_material();
  const element::LabTest test = s.element_test();
  const element::ElementResult r = element::run_element_test(*material, test.initial, test.phases);
  double steps = 0, eps_before = 0;
  for (std::size_t i = 0; i < s.loading.phases.size(); ++i) {
    const LoadingPhase& p = s.loading.phases[i];
    double eps_end = eps_before;
    if (p.target == LoadingPhase::Target::axial_strain) {
      eps_end = p.value;
    } else {
      bool reached = false;
      for (const element::ElementState& st : r.states)
        if (st.phase == static_cast<int>(i)) eps_end = element::observe(st).eps1, reached = true;
      if (!reached) break;
    }
    const double per_step = nominal_time_step(s, p) * p.plate_velocity / s.geometry.height;
    steps += std::abs(eps_end - eps_before) / per_step;
    eps_before = eps_end;
  }
  return std::ceil(steps);
}

// The scheme's own figures; one not measured yet counts as the largest registered.
OutputBytes output_bytes(std::string_view method) {
  if (const SchemeRegistration* r = find_scheme(method); r && r->output_bytes) return *r->output_bytes;
  OutputBytes largest;
  for (const std::string& name : scheme_names())
    if (const auto& o = find_scheme(name)->output_bytes; o && o->checkpoint > largest.checkpoint) largest = *o;
  return largest;
}

std::optional<double> read_number(const std::filesystem::path& file) {
  std::ifstream in(file);
  double v = 0;
  if (in >> v) return v;
  return std::nullopt;
}

std::string gib(double bytes) { return fmt::format("{:.3g} GiB", bytes / double(1ull << 30)); }

}  // namespace

double StepMemory::operator()(double points) const {
  return kBaseBytes + bytes_per_point * points * std::pow(std::max(1.0, points / kMeasuredPoints), growth - 1);
}

SolveKind solve_kind(std::string_view linear_solver) {
  if (linear_solver.empty()) return SolveKind::none;
  if (linear_solver.find("+ lu") == std::string_view::npos && linear_solver.find("+ cholesky") == std::string_view::npos)
    return SolveKind::iterative;
  return linear_solver.starts_with("preonly") ? SolveKind::direct : SolveKind::krylov_lu;
}

double StepMemoryBySolve::operator()(double points, std::string_view linear_solver) const {
  switch (solve_kind(linear_solver)) {
    case SolveKind::direct: return direct(points);
    case SolveKind::krylov_lu: return krylov_lu(points);
    default: return iterative(points);
  }
}

ResourceEstimate estimate_resources(const Scenario& s, const Scheme& scheme) {
  ResourceEstimate e;
  const Geometry& g = s.geometry;
  e.points = cloud_points(s);
  const std::pair<double, const char*> extents[] = {
      {g.height, "geometry.height"},
      {s.test == TestKind::oedometer ? g.width_y : g.diameter, s.test == TestKind::oedometer ? "geometry.width_y" : "geometry.diameter"},
      {s.test == TestKind::oedometer ? g.width_z : 0.0, "geometry.width_z"}};
  const auto longest = *std::max_element(std::begin(extents), std::end(extents));
  e.axis_points = longest.first / g.spacing;
  e.longest = longest.second;
  e.method = scheme.name();
  e.linear_solver = scheme.linear_solver(point_count(e.points));
  e.memory_bytes = scheme.step_memory(e.points);
  e.steps = program_steps(s);
  const OutputBytes o = output_bytes(e.method);
  const int fi = s.output.field_interval;
  const double vtus = (fi > 0 ? std::floor(e.steps / fi) : 0) + 2;
  const double curves = (e.steps + 1) * kCurveColumns;  // values
  const double checkpoint = e.points * o.checkpoint + curves * sizeof(double);
  // Every VTU, the two checkpoints kept and the one being written, curves.csv and its incomplete copy.
  e.output_bytes = vtus * e.points * (s.output.ascii_fields ? o.vtu_ascii : o.vtu_binary) + 3 * checkpoint +
                   2 * curves * kCsvBytesPerValue;
  return e;
}

MachineResources machine_resources(const std::filesystem::path& out_dir) {
  MachineResources m;
  // MemAvailable (kB): what can be allocated without swapping, page cache included.
  std::ifstream meminfo("/proc/meminfo");
  for (std::string key; meminfo >> key;) {
    double kb = 0;
    meminfo >> kb;
    if (key == "MemAvailable:") m.memory_bytes = kb * 1024;
    meminfo.ignore(1 << 10, '\n');
  }
  if (m.memory_bytes <= 0) {
    const long pages = sysconf(_SC_AVPHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    if (pages > 0 && size > 0) m.memory_bytes = double(pages) * double(size);
  }
  // A container's limit (cgroup v2, then v1), and an address-space limit of the process.
  const std::filesystem::path v2 = "/sys/fs/cgroup";
  if (const auto max = read_number(v2 / "memory.max"))
    m.memory_bytes = std::min(m.memory_bytes, *max - read_number(v2 / "memory.current").value_or(0));
  else if (const auto limit = read_number(v2 / "memory/memory.limit_in_bytes"))
    m.memory_bytes = std::min(m.memory_bytes, *limit - read_number(v2 / "memory/memory.usage_in_bytes").value_or(0));
  rlimit as{};
  if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) m.memory_bytes = std::min(m.memory_bytes, double(as.rlim_cur));
  // The output folder may not exist yet: its nearest existing parent's file system.
  std::filesystem::path at = std::filesystem::absolute(out_dir);
  std::error_code ec;
  while (!std::filesystem::exists(at, ec) && at.has_parent_path() && at != at.parent_path()) at = at.parent_path();
  const auto space = std::filesystem::space(at, ec);
  m.disk_bytes = ec ? 0 : double(space.available);
  return m;
}

void check_resources(const Scenario& s, const ResourceEstimate& need, const MachineResources& have, bool allow_large) {
  const char* dt_key = s.time.dt > 0 ? "time.dt" : "time.strain_increment";
  const double dt_value = s.time.dt > 0 ? s.time.dt : s.time.strain_increment;
  for (const LoadingPhase& p : s.loading.phases) {
    const double move = nominal_time_step(s, p) * p.plate_velocity, h0 = s.geometry.height;
    if (h0 - move == h0 || !(move > 0))
      throw std::invalid_argument(fmt::format("{} = {:g} moves the plate by {:g} m a step ({}), which does not change its "
                                              "position ({:g} m) in floating point: the run would never advance",
                                              dt_key, dt_value, move, p.label, h0));
  }
  if (need.steps > double(s.time.max_steps))
    throw std::invalid_argument(fmt::format("{} = {:g} needs about {:.3g} steps for the program (stress targets as the "
                                            "element test reaches them), more than time.max_steps = {}",
                                            dt_key, dt_value, need.steps, s.time.max_steps));
  // cloud::morton_order, which sorts every cloud, counts cells of the spacing in 21 bits per axis.
  constexpr double kMaxAxisCells = double(1 << 21);
  if (need.axis_points >= kMaxAxisCells)
    throw std::invalid_argument(fmt::format("{} over geometry.spacing = {:g} m gives {:.3g} points along the sample, more "
                                            "than the {:g} a cloud may have ({:.3g} points in all)",
                                            need.longest, s.geometry.spacing, need.axis_points, kMaxAxisCells, need.points));
  if (allow_large) return;
  const std::string method = need.linear_solver.empty() ? need.method : need.method + " with " + need.linear_solver;
  if (need.memory_bytes > have.memory_bytes)
    throw std::invalid_argument(fmt::format("the run needs about {} of memory ({:.4g} points, {}) and this machine has {} "
                                            "available; --allow-large runs it anyway",
                                            gib(need.memory_bytes), need.points, method, gib(have.memory_bytes)));
  if (need.output_bytes > have.disk_bytes)
    throw std::invalid_argument(fmt::format("the run writes about {} ({:.4g} points, about {:.3g} steps, a VTU every {} "
                                            "steps) and the output folder's file system has {} free; --allow-large runs "
                                            "it anyway",
                                            gib(need.output_bytes), need.points, need.steps, s.output.field_interval,
                                            gib(have.disk_bytes)));
}

}  // namespace mfsoil::scenario
