#include "io/table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace mfsoil::io {

Table::Table(std::vector<std::string> names) : names_(std::move(names)), columns_(names_.size()) {}

void Table::add_row(const std::vector<double>& values) {
  if (values.size() != names_.size())
    throw std::logic_error(fmt::format("table row has {} values for {} columns", values.size(), names_.size()));
  for (std::size_t i = 0; i < values.size(); ++i) columns_[i].push_back(values[i]);
}

bool Table::has(const std::string& name) const { return std::find(names_.begin(), names_.end(), name) != names_.end(); }

const std::vector<double>& Table::column(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  if (it == names_.end()) throw std::out_of_range(fmt::format("table has no column '{}'", name));
  return columns_[static_cast<std::size_t>(it - names_.begin())];
}

void write_csv(const Table& table, const std::filesystem::path& path) {
  for (const auto& name : table.names()) {
    const auto& col = table.column(name);
    for (std::size_t r = 0; r < col.size(); ++r)
      if (!std::isfinite(col[r]))
        throw std::runtime_error(
            fmt::format("refusing to write {} = {} (row {}) to '{}'", name, col[r], r + 1, path.string()));
  }
  AtomicFile file(path);
  auto& out = file.stream();
  for (std::size_t c = 0; c < table.names().size(); ++c) out << (c ? "," : "") << table.names()[c];
  out << '\n';
  std::vector<const std::vector<double>*> columns;
  for (const auto& name : table.names()) columns.push_back(&table.column(name));
  std::string line;
  for (std::size_t r = 0; r < table.rows(); ++r) {
    line.clear();
    for (std::size_t c = 0; c < columns.size(); ++c) line += fmt::format("{}{:.17g}", c ? "," : "", (*columns[c])[r]);
    out << line << '\n';
  }
  file.commit();
}

Table read_csv(const std::filesystem::path& path) {
  // Not a device or a FIFO, which could block or never end.
  std::error_code status;
  if (std::filesystem::exists(path, status) && !std::filesystem::is_regular_file(path, status))
    throw std::invalid_argument(fmt::format("'{}': not a regular file", path.string()));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("cannot read '{}'", path.string()));
  auto fields = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) out.push_back(f);
    return out;
  };
  // A line without the carriage return of a CRLF line end (files edited or exported on Windows).
  const auto next_line = [&](std::string& line) {
    if (!std::getline(in, line)) return false;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  std::string line;
  if (!next_line(line) || line.empty()) throw std::invalid_argument(fmt::format("'{}': no header line", path.string()));
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // the UTF-8 byte-order mark of some spreadsheets
  Table table(fields(line));
  std::vector<double> values;
  for (int number = 2; next_line(line); ++number) {
    if (line.empty()) continue;
    const auto row = fields(line);
    if (row.size() != table.names().size()) {
      throw std::invalid_argument(fmt::format("'{}' line {}: {} values for {} columns", path.string(), number,
                                              row.size(), table.names().size()));
    }
    values.clear();
    for (std::size_t c = 0; c < row.size(); ++c) {
      double v = 0.0;
      const char* end = row[c].data() + row[c].size();
      const auto [ptr, ec] = std::from_chars(row[c].data(), end, v);
      if (ec != std::errc() || ptr != end || !std::isfinite(v)) {  // curves never hold NaN (write_csv)
        throw std::invalid_argument(fmt::format("'{}' line {}, column '{}': '{}' is not a finite number", path.string(),
                                                number, table.names()[c], row[c]));
      }
      values.push_back(v);
    }
    table.add_row(values);
  }
  return table;
}

}  // namespace mfsoil::io
