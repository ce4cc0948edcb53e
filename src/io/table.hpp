// A table of named columns of numbers: the curves of a test (one row per step) as written to CSV and
// drawn in figures. The element tests and the point-cloud runs both produce one.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace mfsoil::io {

class Table {
 public:
  explicit Table(std::vector<std::string> names);
  void add_row(const std::vector<double>& values);  // one value per column
  std::size_t rows() const { return columns_.empty() ? 0 : columns_[0].size(); }
  const std::vector<std::string>& names() const { return names_; }
  bool has(const std::string& name) const;
  const std::vector<double>& column(const std::string& name) const;  // throws std::out_of_range naming it

 private:
  std::vector<std::string> names_;
  std::vector<std::vector<double>> columns_;
};

// CSV with a header line, full precision (17 significant digits), written atomically. A non-finite
// value is refused (std::runtime_error naming the column and row): results never carry NaN silently.
void write_csv(const Table& table, const std::filesystem::path& path);

// Reads such a file back (e.g. a run's curves.csv), also with a UTF-8 byte-order mark and CRLF line
// ends. Throws std::invalid_argument naming the file and the line of an unreadable or missing file (or
// one that is not a regular file), a row of the wrong length or a field that is not a finite number.
Table read_csv(const std::filesystem::path& path);

}  // namespace mfsoil::io
