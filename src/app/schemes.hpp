// The scheme factory: the one place where `mfsoil run` learns which time-step schemes exist.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include "io/config.hpp"
#include "material/material.hpp"
#include "scenario/scheme.hpp"
#include "solve/linear_solver.hpp"

namespace mfsoil::app {

// What every scheme is told besides its own table.
struct SchemeOptions {
  bool jaumann = true;  // Jaumann-Zaremba spin terms in the stress rate (config key `jaumann`)
  // The scenario's [solver] table (nullptr: the defaults), for the schemes with linear solves.
  const io::Config* solver_table = nullptr;
};

// method: "homogeneous", "sparc" or "fpm". material: must outlive the scheme. method_table: the
// scenario's [sparc] / [fpm] table, or nullptr; the scheme reads its numerical parameters from it
// (with Config's checks, so a bad value is a one-line error naming key and line) and every key it
// does not read is reported as unknown by the caller's check_all_keys_used. Throws
// std::invalid_argument ("method 'fpm' is not available yet") for a method not built in.
std::unique_ptr<scenario::Scheme> make_scheme(std::string_view method, const Material& material,
                                              const SchemeOptions& options, const io::Config* method_table);

// The linear solver the scheme takes for a cloud of this many points ("preonly + lu (mumps)",
// "fgmres + gamg"), for the progress line; empty for a scheme without linear solves.
std::string linear_solver_of(const scenario::Scheme& scheme, std::size_t points);

}  // namespace mfsoil::app
