// The material law's state variables at the points of a cloud. Each variable but the void ratio is a
// named field of the cloud (a scalar field, or a tensor field for a symmetric tensor or a tensor), so
// that the VTUs and the checkpoints carry them and a restart continues them; the void ratio is the
// cloud's own void_ratio, updated by the schemes' mass balance. The law knows nothing of clouds: a
// scheme gathers the flat state of every point when its step begins (MaterialStates), evaluates the law
// with it, and writes the state at the end of the step back (MaterialStates::advance).
#pragma once

#include <span>
#include <vector>

#include "cloud/point_cloud.hpp"
#include "material/material.hpp"
#include "scenario/checkpoint.hpp"

namespace mfsoil::scenario {

// Adds the fields of the law's state variables with their initial values (Material::initial_state at
// each point's stress and void ratio). Throws std::invalid_argument when a variable's name is taken.
void add_state_fields(const Material& m, cloud::PointCloud& c);

class MaterialStates {
 public:
  // Gathers the state of every point from the cloud's fields (std::logic_error when one is missing), and
  // the nonlocal void ratio's offset where the cloud has the field e_nl.
  MaterialStates(const Material& m, const cloud::PointCloud& c);
  // Of the cloud's stress points (cloud::StressPointFields, their own fields), the nonlocal offset of an
  // edge the mean of its ends' in of_points.
  MaterialStates(const Material& m, const cloud::StressPointFields& s, const MaterialStates& of_points);
  // What the law sees of point i (or stress point i, named by its first end) in a step of length dt.
  PointState at(std::size_t i, double dt) const;
  // The void ratio the law is handed at point i when the point's own is e: e itself, or with a
  // regularisation length e + (e_nl - e) at the step's start, the offset frozen over the step
  // (scenario/nonlocal_void_ratio.hpp). Every call of the law in a scheme takes its e from here, so that
  // FPM's predicted e^{n+1} and SPARC's e^n get the same correction.
  double law_void_ratio(std::size_t i, double e) const { return offset_.empty() ? e : e + offset_[i]; }
  // The state at the end of the step: Material::advance_state of every point from the state gathered,
  // under D and (with jaumann) W of its velocity gradient, written into the cloud's fields. Every point
  // is computed before any field is written: a law that fails leaves the cloud as it was. On several
  // ranks each computes its share (own_share) and sends it to all; the law's failure on one is thrown on
  // every rank (told_to_every_rank). velocity_gradient: of every point. Collective.
  void advance(cloud::PointCloud& c, std::span<const Tensor> velocity_gradient, double dt, bool jaumann) const;
  // The same at the stress points, velocity_gradient of every edge.
  void advance(cloud::StressPointFields& s, std::span<const Tensor> velocity_gradient, double dt, bool jaumann) const;

 private:
  template <class Fields>
  void advance_fields(Fields& c, std::span<const Tensor> velocity_gradient, double dt, bool jaumann) const;

  const Material& material_;
  std::vector<StateVariable> variables_;  // the law's own, without the void ratio
  std::size_t size_ = 0;                  // per point (or stress point)
  std::vector<double> values_;            // size_ per point, point after point
  std::vector<double> offset_;            // e_nl - e per point at the gathering; empty: the local law
  std::vector<int> named_;                // the point a stress point's messages name (its first end)
};

// Where a step of the run is in the analysis (a UMAT's TIME, JSTEP(1), KINC): the phase and step about
// to be taken and the time since the phase began.
AnalysisTime analysis_time(const RunState& s);

}  // namespace mfsoil::scenario
