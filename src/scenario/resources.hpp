// What a run will need, estimated from its scenario before anything is built, and the check of it against
// the machine, so that a run too large for the machine is refused with the numbers at once instead of
// failing (or filling the disk) hours later. The model and its measured coefficients are in
// docs/scenarios.md ("Resources").
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

#include "scenario/scenario.hpp"

namespace mfsoil::scenario {

struct ResourceEstimate {
  double points = 0;        // of the initial cloud
  double axis_points = 0;   // along the sample's longest extent, the cloud's lattice steps on it
  std::string longest;      // its key: "geometry.height", "geometry.width_y", ...
  double steps = 0;         // to the end of the loading program (its element test for stress targets)
  double memory_bytes = 0;  // peak resident memory of the process during a step
  double output_bytes = 0;  // written into the output folder by the whole run
  // What the memory estimate is for: the method and the linear solve its cloud gets ("" for the
  // homogeneous scheme), as the scheme describes it ("preonly + lu (superlu)", "gmres + gamg").
  std::string method, linear_solver;
};

// The linear solve a scheme takes for a cloud of this many points, as LinearSolver::describe gives it
// (the [solver] preset resolved for the cloud: "auto" changes with the size); empty without one.
using SolverForPoints = std::function<std::string(std::size_t points)>;

// From the geometry, the method and the linear solve it gets for its cloud, the outputs and the loading
// program (whose stress targets are converted into strain by the element test of the same path).
ResourceEstimate estimate_resources(const Scenario& s, const SolverForPoints& linear_solver);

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
