// The check of a cloud's state that the run loop makes after every step of the scheme and after every
// move: each value finite (positions, velocities, stresses, void ratios, densities and the scheme's named
// fields) and each point's stress and void ratio a state the material admits (Material::inadmissible:
// a void ratio in (0, ...), no tension in a sand). The first point that fails stops the step, whichever
// scheme made it, so no impossible state is ever recorded as a result.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "cloud/point_cloud.hpp"
#include "material/material.hpp"
#include "wmls/stencil.hpp"

namespace mfsoil::scenario {

struct StateDefect {
  wmls::PointIndex point;
  bool finite;       // the values are finite, but not a state the material admits
  std::string what;  // "stress is not finite", or the state and why the material does not admit it
};

// The first point (in index order) whose state fails the check, or nullopt.
std::optional<StateDefect> first_defect(const cloud::PointCloud& cloud, const Material& material);

// Throws StepFailure at the first defect, naming the point; `when` places it ("after the move"):
// "stress is not finite after the move", "impossible state after the move: principal stresses ...".
void check_state(const cloud::PointCloud& cloud, const Material& material, std::string_view when);

}  // namespace mfsoil::scenario
