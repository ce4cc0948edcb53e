// Calling a UMAT of a shared library: in mfsoil's own process (fast; a UMAT that stops or crashes ends
// mfsoil) or in a worker process over a socket (a UMAT that calls Fortran STOP, exit() or crashes
// ends only the worker, and mfsoil reports it). docs/materials.md, "UMAT", says why and what it costs.
#pragma once

#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace mfsoil::umat {

// The arguments of one call that change from call to call, in Abaqus' layout (Voigt order 11 22 33 12
// 13 23, engineering shear strains, Fortran column-major 3 x 3 and 6 x 6 arrays). PROPS, CMNAME, NDI,
// NSHR, NTENS, NSTATV and NPROPS are fixed for a runner; STATEV travels beside the frame.
struct Frame {
  double stress[6];
  double ddsdde[36];
  double sse, spd, scd, rpl;
  double ddsddt[6], drplde[6];
  double drpldt;
  double stran[6], dstran[6];
  double time[2];
  double dtime, temp, dtemp, predef[1], dpred[1];
  double coords[3];
  double drot[9];
  double pnewdt, celent;
  double dfgrd0[9], dfgrd1[9];
  int noel, npt, layer, kspt;
  int jstep[4];
  int kinc;
};

// What is fixed for a runner: the library and the law's constants.
struct Library {
  std::string path;
  std::string cmname;          // CMNAME, blank-padded to 80 characters when passed
  std::vector<double> props;   // PROPS
  int nstatv = 0;              // NSTATV
};

// A UMAT call that could not be made or did not come back: the message says why (the library could
// not be loaded, the worker process ended, with its exit status or signal and the last line it printed).
class RunnerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Runner {
 public:
  virtual ~Runner() = default;
  // One call: frame and statev (nstatv values) in, updated in place.
  virtual void call(Frame& frame, std::span<double> statev) = 0;
};

// Loads the library (dlopen, the symbol umat_) and returns the runner; throws RunnerError naming the
// library when it is missing, not a shared object or lacks umat_. isolation: "process" or "none".
std::unique_ptr<Runner> make_runner(const Library& library, const std::string& isolation);

}  // namespace mfsoil::umat
