// The scheme factory: the one place where `mfsoil run` learns which time-step schemes exist.
#pragma once

#include <memory>
#include <string_view>

#include "io/config.hpp"
#include "material/material.hpp"
#include "scenario/scheme.hpp"

namespace mfsoil::app {

// What every scheme is told besides its own table.
struct SchemeOptions {
  bool jaumann = true;  // Jaumann-Zaremba spin terms in the stress rate (config key `jaumann`)
};

// method: "homogeneous", "sparc" or "fpm". material: must outlive the scheme. method_table: the
// scenario's [sparc] / [fpm] table, or nullptr; the scheme reads its numerical parameters from it
// (with Config's checks, so a bad value is a one-line error naming key and line) and every key it
// does not read is reported as unknown by the caller's check_all_keys_used. Throws
// std::invalid_argument ("method 'fpm' is not available yet") for a method not built in.
std::unique_ptr<scenario::Scheme> make_scheme(std::string_view method, const Material& material,
                                              const SchemeOptions& options, const io::Config* method_table);

}  // namespace mfsoil::app
