// An Abaqus/Standard UMAT from a shared library as a Material (docs/materials.md, "UMAT").
//
// Each evaluation is one UMAT call from the state at the start of an increment: STRESS is that stress
// (not rotated: the Jaumann terms W T - T W are added by whoever integrates, as for the built-in laws),
// DSTRAN the strain increment D dt with engineering shears, DROT the rotation increment of W dt
// (Hughes-Winget, as Abaqus), DFGRD0/1 the deformation gradient before and after the increment (exp(L dt) F), STRAN the strain
// so far rotated by DROT, DTIME the increment's length, TIME, JSTEP(1) and KINC from the analysis time,
// NOEL the point + 1, NPT = LAYER = KSPT = 1, JSTEP = (phase, 1 static, 1 NLGEOM, 0), NDI = NSHR = 3,
// Voigt order 11 22 33 12 13 23, tension positive. PNEWDT starts at 1e36 (as Abaqus/Standard sets "a
// large value"); a value below 1 refuses the increment. SSE, SPD, SCD, TEMP, DTEMP, PREDEF, DPRED,
// COORDS and CELENT are 0 (a material point has no element); RPL, DDSDDT, DRPLDE, DRPLDT are not read.
//
// State variables: STATEV(void_ratio_statev) is the point's void ratio (written into that slot before
// every call; the void ratio after the increment is mfsoil's mass balance), the other slots are the
// fields statev_<i>; stran (symmetric tensor) and dfgrd (tensor) carry STRAN and DFGRD0 between calls.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "material/material.hpp"
#include "material/umat_runner.hpp"

namespace mfsoil {

struct UmatSettings {
  std::string library;          // path of the shared library exporting umat_
  std::string umat_name = "UMAT";  // CMNAME
  std::vector<double> props;    // PROPS
  std::vector<double> statev;   // STATEV at the start; NSTATV is its length
  int void_ratio_statev = 0;    // 1-based STATEV slot of the void ratio; 0: the UMAT keeps none
  std::string isolation = "process";  // "process": a worker process; "none": in mfsoil's process
};

class Umat final : public Material {
 public:
  // Starts the runner (loads the library); MaterialError with key "library" when it cannot.
  explicit Umat(UmatSettings settings);
  ~Umat() override;
  std::string name() const override { return "umat"; }
  Parameters parameters() const override;
  std::vector<StateVariable> state_variables() const override;
  void initial_state(const Tensor& T, double e, std::span<double> q) const override;
  bool incremental() const override { return true; }
  void advance_state(const Tensor& T, const Tensor& D, const Tensor& W, double e, const PointState& q,
                     std::span<double> next) const override;
  void increment(const Increment& in, IncrementResult& out) const override;
  // The base checks, then one call with a zero strain increment (DTIME = 1) at the state: a UMAT that
  // rejects its PROPS or STATEV, stops, crashes or returns NaN there says so before any output exists.
  std::optional<MaterialError> inadmissible(const Tensor& T, double e, std::span<const double> q) const override;

  // "umat 'libx.so' (NAME)", the start of every message, and with where it was called.
  std::string label() const;
  std::string at(int point, const AnalysisTime& t) const;

 protected:
  // The secant over q.dt of one increment under D q.dt; its DDSDDE. A PNEWDT below 1 is a MaterialError
  // (the run loop repeats the step shorter).
  Tensor rate(const Tensor& T, const Tensor& D, double e, const PointState& q) const override;
  Jacobian6 tangent(const Tensor& T, const Tensor& D, double e, const PointState& q, Tensor* H) const override;

 private:
  std::size_t own_statev() const;  // NSTATV without the void ratio's slot
  IncrementResult call(const Tensor& T, double e, std::span<const double> q, const Tensor& strain, const Tensor& spin,
                       double dt, int point, const AnalysisTime& t) const;
  UmatSettings s_;
  std::unique_ptr<umat::Runner> runner_;
};

}  // namespace mfsoil
