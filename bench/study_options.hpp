// The command line of the developer programs beside the benchmarks (step_spectrum, staggered_study):
// CONFIG, then options each with its value, --set KEY=VALUE among them as for `mfsoil run`; and the
// scenario's config they read. A malformed line is the program's usage error (exit 2).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "io/config.hpp"

namespace mfsoil::bench {

using KeyValues = std::vector<std::pair<std::string, std::string>>;

struct StudyOptions {
  std::string config;  // the scenario file, as given
  std::string text;    // its contents
  KeyValues sets;      // the program's own overrides first, then the command line's --set
  KeyValues options;   // the program's other options with their values, in order
};

// Prints why and the usage line, exits 2.
[[noreturn]] inline void usage_error(const std::string& program, const std::string& usage, const std::string& why) {
  std::fprintf(stderr, "%s: %s\nusage: %s\n", program.c_str(), why.c_str(), usage.c_str());
  std::exit(2);
}

inline StudyOptions read_study_options(int argc, char** argv, const std::string& program, const std::string& usage,
                                       KeyValues sets = {}) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) usage_error(program, usage, "no CONFIG");
  StudyOptions o{args[0], {}, std::move(sets), {}};
  for (std::size_t k = 1; k < args.size(); k += 2) {
    if (k + 1 >= args.size()) usage_error(program, usage, args[k] + " without its value");
    const std::string& value = args[k + 1];
    if (args[k] == "--set") {
      const auto eq = value.find('=');
      if (eq == std::string::npos) usage_error(program, usage, "--set " + value + ": not KEY=VALUE");
      o.sets.emplace_back(value.substr(0, eq), value.substr(eq + 1));
    } else {
      o.options.emplace_back(args[k], value);
    }
  }
  std::ifstream in(o.config);
  if (!in) usage_error(program, usage, "cannot read " + o.config);
  std::stringstream text;
  text << in.rdbuf();
  o.text = text.str();
  return o;
}

// The scenario's config with the overrides applied (io::ConfigError on a bad key or value).
inline io::Config study_config(const StudyOptions& o) {
  io::Config cfg = io::Config::parse(o.text, o.config);
  for (const auto& [key, value] : o.sets) cfg.set(key, value);
  return cfg;
}

// A number >= 0 given as an option's value.
inline double study_number(const std::string& program, const std::string& usage, const std::string& text,
                           const std::string& what) {
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(x >= 0)) usage_error(program, usage, what + " '" + text + "' is not a number >= 0");
  return x;
}

}  // namespace mfsoil::bench
