#include "io/table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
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

}  // namespace mfsoil::io
