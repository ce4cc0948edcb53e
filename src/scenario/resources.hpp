// What a run will need, estimated from its scenario before anything is built, and the check of it against
// the machine, so that a run too large for the machine is refused with the numbers at once instead of
// failing (or filling the disk) hours later. The model and its measured coefficients are in
// docs/scenarios.md ("Resources").
#pragma once

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "scenario/scenario.hpp"
#include "scenario/scheme.hpp"

namespace mfsoil::scenario {

struct ResourceEstimate {
  double points = 0;        // of the initial cloud
  double axis_points = 0;   // along the sample's longest extent, the cloud's lattice steps on it
  std::string longest;      // its key: "geometry.height", "geometry.width_y", ...
  double steps = 0;         // to the end of the loading program (its element test for stress targets)
  double memory_bytes = 0;  // peak resident memory of the process during a step
  double output_bytes = 0;  // written into the output folder by the whole run
  // What the memory estimate is for: the scheme and the linear solve its cloud gets ("" for a scheme
  // without one), as the scheme describes it ("preonly + lu (superlu)", "gmres + gamg").
  std::string method, linear_solver;
};

// Bytes per point of one VTU (binary, ascii) and of one checkpoint: a scheme's named fields make them
// differ. Each scheme states its own in its registration (scenario/scheme_registry.hpp), measured on the
// runs of docs/scenarios.md ("Resources").
struct OutputBytes {
  double vtu_binary = 0, vtu_ascii = 0, checkpoint = 0;
};

// The measured peak memory of a step: kBaseBytes + bytes_per_point N (N / kMeasuredPoints)^(growth - 1),
// growth > 1 where it grows faster than the cloud (the fill-in of a sparse LU).
struct StepMemory {
  static constexpr double kBaseBytes = 40e6;  // the program, its libraries and the first buffers
  static constexpr double kMeasuredPoints = 1045;
  double bytes_per_point = 0, growth = 1;
  double operator()(double points) const;
};

// How a step's linear systems are solved, as far as its memory goes, from LinearSolver::describe: a
// factorisation of the system ("preonly + lu"), a Krylov method around the factorisation of the
// preconditioner's matrix ("gmres + lu"), or an iterative preconditioner (multigrid, ILU).
enum class SolveKind { none, direct, krylov_lu, iterative };

// A cloud size estimated in double as a count: the estimate's clouds may exceed size_t (they are
// refused for their ordering); beyond 1e18 points every solve is described as the largest's.
inline std::size_t point_count(double points) { return static_cast<std::size_t>(std::clamp(points, 0.0, 1e18)); }
SolveKind solve_kind(std::string_view linear_solver);

// A scheme's measured step memory for each kind of solve its cloud can get (the kind from the scheme's
// description of the solve; a scheme without linear solves counts as iterative).
struct StepMemoryBySolve {
  StepMemory direct, krylov_lu, iterative;
  double operator()(double points, std::string_view linear_solver) const;
};

// From the geometry, the scheme (its linear solve for the cloud, its memory, the output bytes of its
// registration, or the largest registered for a scheme that states none), the outputs and the loading
// program (whose stress targets are converted into strain by the element test of the same path).
ResourceEstimate estimate_resources(const Scenario& s, const Scheme& scheme);

struct MachineResources {
  double memory_bytes = 0;  // available to this process: MemAvailable, within any cgroup and rlimit
  double disk_bytes = 0;    // free on the file system of the output folder (or its nearest existing parent)
};
MachineResources machine_resources(const std::filesystem::path& out_dir);

// Throws std::invalid_argument (exit code 2) with the numbers when
//  * a time step cannot advance the test: it does not change the plate's position in floating point,
//    or the program would need more than time.max_steps steps;
//  * the cloud would have more points along an axis than the cloud's ordering allows (2^21);
//  * and, unless allow_large, the estimated memory or output exceeds what the machine has.
void check_resources(const Scenario& s, const ResourceEstimate& need, const MachineResources& have, bool allow_large);

}  // namespace mfsoil::scenario
