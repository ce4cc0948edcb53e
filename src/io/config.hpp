// Configuration files (TOML, read with toml++). Every key a program reads is recorded; after reading,
// check_all_keys_used() reports the first key nobody read, so a misspelt key is an error instead of a
// silently ignored setting. Every error is one line "FILE:LINE: key 'a.b' ...: why".
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace toml {
inline namespace v3 {
class node;
class table;
}  // namespace v3
}  // namespace toml

namespace mfsoil::io {

class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// The largest config file read: a scenario of a thousand phases is about 30 kB.
inline constexpr std::uintmax_t kMaxConfigBytes = 1u << 20;

// The text of a config file: a regular file of at most kMaxConfigBytes. Anything else (a device such as
// /dev/zero, a FIFO, a folder) is refused before it is opened, since reading it could block or never
// end. Throws ConfigError "FILE: why".
std::string read_config_file(const std::filesystem::path& file);

// A view of one table of a configuration file.
class Config {
 public:
  // Reads (read_config_file) and parses the file; a syntax error becomes a ConfigError with its line and
  // column.
  static Config load(const std::filesystem::path& file);
  static Config parse(std::string_view text, std::string source_name);  // for tests

  bool contains(std::string_view key) const;
  // Typed reads. Without a fallback the key is required. A value of the wrong type is an error.
  double number(std::string_view key) const;
  double number(std::string_view key, double fallback) const;
  std::string string(std::string_view key) const;
  std::string string(std::string_view key, std::string fallback) const;
  bool boolean(std::string_view key, bool fallback) const;
  // A number with a range check: `ok` says whether it is acceptable, `why` what is expected.
  double number(std::string_view key, double fallback, const std::function<bool(double)>& ok, std::string_view why) const;
  double required_number(std::string_view key, const std::function<bool(double)>& ok, std::string_view why) const;
  // A number, or a string, or an array of numbers and strings, as text items (for loading programs).
  std::vector<std::string> items(std::string_view key) const;
  std::optional<Config> table(std::string_view key) const;
  std::vector<Config> tables(std::string_view key) const;  // an array of tables, [[key]]
  std::vector<std::string> keys() const;                    // the keys of this table

  [[noreturn]] void fail(std::string_view key, std::string_view why) const;  // "FILE:LINE: key 'p.k' = v: why"
  std::string where(std::string_view key) const;                             // "FILE:LINE"
  std::string path(std::string_view key) const;                              // "test[2].sigma_c"

  // Throws a ConfigError for the first key (in file order) that no read above has touched.
  void check_all_keys_used() const;

  // A command-line override `--set a.b.c=value` of the root table: value is read as a TOML value
  // (1e-3, true, [400, 100], "text") and, if it is not one, as a bare string (so --set test=triaxial
  // works). Missing tables on the way are created. Errors about the key then name "--set a.b.c=value"
  // instead of FILE:LINE, and an override no reader asks for is reported by check_all_keys_used like a
  // misspelt key. Throws ConfigError if a table on the way is a value.
  void set(std::string_view dotted_key, std::string_view value);
  // Marks a whole subtree as read without reading it (the table of a scheme that is not run), so that
  // check_all_keys_used does not report it. Its keys are then not checked.
  void skip(std::string_view key) const;

 private:
  struct Shared;
  Config(std::shared_ptr<Shared> shared, const toml::table* table, std::string prefix);
  const toml::node* get(std::string_view key) const;  // nullptr if absent; marks it read
  std::shared_ptr<Shared> shared_;
  const toml::table* table_;
  std::string prefix_;
};

}  // namespace mfsoil::io
