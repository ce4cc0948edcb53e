#include "io/vtk_writer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "io/atomic_file.hpp"

namespace mfsoil::io {
namespace {

constexpr const char* kByteOrder = std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";

void check_name(const std::string& name) {
  const bool valid = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
  if (!valid) throw std::invalid_argument(fmt::format("VTU array name '{}' is not [A-Za-z0-9_]+", name));
}

template <class T>
constexpr const char* vtk_type() {
  if constexpr (std::is_same_v<T, double>) return "Float64";
  else if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
  else if constexpr (std::is_same_v<T, std::int32_t>) return "Int32";
  else return "UInt8";
}

void check_finite(std::span<const double> values, int components, const std::string& name) {
  for (std::size_t k = 0; k < values.size(); ++k)
    if (!std::isfinite(values[k]))
      throw std::runtime_error(fmt::format("refusing to write non-finite value {} of field '{}' at point {} (component {})",
                                           values[k], name, k / static_cast<std::size_t>(components),
                                           k % static_cast<std::size_t>(components)));
}

// Streams base64 text to `out` in small blocks: no copy of the array, so large clouds cost no extra
// fresh memory (first-touch page faults are what writing costs most on this machine, see benchmarks).
class Base64Stream {
 public:
  explicit Base64Stream(std::ostream& out) : out_(out) {}
  void put(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < bytes; ++k) {
      pending_[count_++] = p[k];
      if (count_ == 3) encode(3);
    }
  }
  void finish() {  // pads the last one or two bytes with '='
    if (count_ > 0) encode(count_);
    out_.write(text_.data(), static_cast<std::streamsize>(used_));
    used_ = 0;
  }

 private:
  void encode(std::size_t n) {
    static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const unsigned v = unsigned{pending_[0]} << 16 | (n > 1 ? unsigned{pending_[1]} << 8 : 0u) | (n > 2 ? pending_[2] : 0u);
    text_[used_++] = kAlphabet[(v >> 18) & 63u];
    text_[used_++] = kAlphabet[(v >> 12) & 63u];
    text_[used_++] = n > 1 ? kAlphabet[(v >> 6) & 63u] : '=';
    text_[used_++] = n > 2 ? kAlphabet[v & 63u] : '=';
    count_ = 0;
    if (used_ == text_.size()) {
      out_.write(text_.data(), static_cast<std::streamsize>(used_));
      used_ = 0;
    }
  }
  std::ostream& out_;
  std::array<unsigned char, 3> pending_{};
  std::size_t count_ = 0;
  std::array<char, 16384> text_{};
  std::size_t used_ = 0;
};

// (UInt64 byte count, raw bytes) as one base64 stream: what VTK reads for format="binary" uncompressed.
void write_base64(std::ostream& out, const void* data, std::size_t bytes) {
  const std::uint64_t header = bytes;
  Base64Stream b64(out);
  b64.put(&header, sizeof header);
  b64.put(data, bytes);
  b64.finish();
}

template <class T>
void write_array(std::ostream& out, const char* name_attribute, std::span<const T> values, int components, VtuEncoding encoding) {
  out << fmt::format("<DataArray type=\"{}\"{} NumberOfComponents=\"{}\" format=\"{}\">\n", vtk_type<T>(), name_attribute,
                     components, encoding == VtuEncoding::binary ? "binary" : "ascii");
  if (encoding == VtuEncoding::binary) {
    write_base64(out, values.data(), values.size_bytes());
  } else {
    std::string line;
    for (std::size_t k = 0; k < values.size(); ++k) {
      if constexpr (std::is_same_v<T, std::uint8_t>) fmt::format_to(std::back_inserter(line), "{}", unsigned{values[k]});
      else fmt::format_to(std::back_inserter(line), "{}", values[k]);
      line += (k + 1) % static_cast<std::size_t>(components) == 0 ? '\n' : ' ';
      if (line.size() > 4096) out << line, line.clear();
    }
    out << line;
  }
  out << "\n</DataArray>\n";
}

std::span<const double> flat(const std::vector<Vector3>& v) {
  static_assert(sizeof(Vector3) == 3 * sizeof(double), "Vector3 must be three packed doubles");
  return {v.empty() ? nullptr : v.front().data(), 3 * v.size()};
}

std::span<const double> flat(const std::vector<double>& v) { return {v.data(), v.size()}; }

// VTK wants tensors row-major; Eigen stores them column-major, so copy transposed (exact either way
// for the symmetric stress, but not for a general tensor field).
std::span<const double> row_major(const std::vector<Tensor>& v, std::vector<double>& storage) {
  storage.resize(9 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) storage[9 * i + 3 * static_cast<std::size_t>(r) + static_cast<std::size_t>(c)] = v[i](r, c);
  return storage;
}

// The cloud as arrays, with storage for the fields that need converting.
struct CloudArrays {
  explicit CloudArrays(const cloud::PointCloud& c) {
    c.check_consistent();
    tags.resize(c.size());
    std::transform(c.tag.begin(), c.tag.end(), tags.begin(), [](cloud::BoundaryTag t) { return static_cast<std::uint8_t>(t); });
    tensors.resize(1 + c.tensor_fields.size());
    set.points = flat(c.position);
    set.arrays = {
        {"velocity", 3, flat(c.velocity)},
        {"stress", 9, row_major(c.stress, tensors[0])},
        {"void_ratio", 1, flat(c.void_ratio)},
        {"density", 1, flat(c.density)},
        {"smoothing_length", 1, flat(c.smoothing_length)},
        {"tag", 1, std::span<const std::uint8_t>(tags)},
        {"surfaces", 1, std::span<const std::uint8_t>(c.surfaces)},
        {"normal", 3, flat(c.normal)},
        {"tangent_a", 3, flat(c.tangent_a)},
        {"tangent_b", 3, flat(c.tangent_b)},
        {"secondary_normal", 3, flat(c.secondary_normal)},
    };
    for (const auto& [name, f] : c.scalar_fields) set.arrays.push_back({name, 1, flat(f)});
    for (const auto& [name, f] : c.vector_fields) set.arrays.push_back({name, 3, flat(f)});
    std::size_t k = 1;
    for (const auto& [name, f] : c.tensor_fields) set.arrays.push_back({name, 9, row_major(f, tensors[k++])});
  }
  std::vector<std::uint8_t> tags;
  std::vector<std::vector<double>> tensors;
  PointSet set;
};

}  // namespace

void write_vtu(const std::filesystem::path& path, const PointSet& set, VtuEncoding encoding, std::optional<double> time) {
  if (set.points.size() % 3 != 0) throw std::invalid_argument(fmt::format("{} point coordinates are not a multiple of 3", set.points.size()));
  const std::size_t n = set.points.size() / 3;
  check_finite(set.points, 3, "position");
  for (const PointArray& a : set.arrays) {
    check_name(a.name);
    const std::size_t length = std::visit([](auto s) { return s.size(); }, a.values);
    if (a.components < 1 || length != n * static_cast<std::size_t>(a.components))
      throw std::invalid_argument(fmt::format("VTU array '{}' has {} values for {} points of {} components", a.name, length, n, a.components));
    if (const auto* d = std::get_if<std::span<const double>>(&a.values)) check_finite(*d, a.components, a.name);
  }
  if (time && !std::isfinite(*time)) throw std::runtime_error(fmt::format("refusing to write non-finite time {}", *time));

  AtomicFile file(path);
  std::ostream& out = file.stream();
  out << fmt::format("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"{}\" header_type=\"UInt64\">\n"
                     "<UnstructuredGrid>\n", kByteOrder);
  if (time) {
    out << "<FieldData>\n";
    write_array(out, " Name=\"TimeValue\"", std::span<const double>(&*time, 1), 1, encoding);
    out << "</FieldData>\n";
  }
  out << fmt::format("<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n<PointData>\n", n, n);
  for (const PointArray& a : set.arrays) {
    const std::string name = fmt::format(" Name=\"{}\"", a.name);
    std::visit([&](auto s) { write_array(out, name.c_str(), s, a.components, encoding); }, a.values);
  }
  out << "</PointData>\n<Points>\n";
  write_array(out, " Name=\"position\"", set.points, 3, encoding);
  out << "</Points>\n<Cells>\n";
  // One VTK_VERTEX (type 1) cell per point, so that every filter treats the points as data.
  std::vector<std::int64_t> connectivity(n), offsets(n);
  for (std::size_t i = 0; i < n; ++i) connectivity[i] = static_cast<std::int64_t>(i), offsets[i] = static_cast<std::int64_t>(i + 1);
  const std::vector<std::uint8_t> types(n, 1);
  write_array(out, " Name=\"connectivity\"", std::span<const std::int64_t>(connectivity), 1, encoding);
  write_array(out, " Name=\"offsets\"", std::span<const std::int64_t>(offsets), 1, encoding);
  write_array(out, " Name=\"types\"", std::span<const std::uint8_t>(types), 1, encoding);
  out << "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  file.commit();
}

void write_vtu(const std::filesystem::path& path, const cloud::PointCloud& cloud, VtuEncoding encoding, std::optional<double> time) {
  const CloudArrays arrays(cloud);
  write_vtu(path, arrays.set, encoding, time);
}

void write_pvd(const std::filesystem::path& path, const std::vector<PvdEntry>& entries) {
  AtomicFile file(path);
  std::ostream& out = file.stream();
  out << fmt::format("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"{}\">\n<Collection>\n", kByteOrder);
  for (const PvdEntry& e : entries) {
    // {} is the shortest text that reads back to the same double: times round-trip exactly.
    out << fmt::format("<DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n", e.time, e.file);
  }
  out << "</Collection>\n</VTKFile>\n";
  file.commit();
}

PvdSeries::PvdSeries(std::filesystem::path pvd_path, std::vector<PvdEntry> existing, VtuEncoding encoding)
    : pvd_path_(std::move(pvd_path)), entries_(std::move(existing)), encoding_(encoding) {}

std::filesystem::path PvdSeries::next_file(double time) {
  if (!std::isfinite(time)) throw std::invalid_argument(fmt::format("time {} of a VTU series is not finite", time));
  if (!entries_.empty() && !(time > entries_.back().time))
    throw std::invalid_argument(fmt::format("time {} of a VTU series does not follow the last time {}", time, entries_.back().time));
  return pvd_path_.parent_path() / fmt::format("{}_{:06d}.vtu", pvd_path_.stem().string(), entries_.size());
}

void PvdSeries::commit_entry(double time, const std::filesystem::path& vtu) {
  entries_.push_back({time, vtu.filename().string()});
  try {
    write_pvd(pvd_path_, entries_);
  } catch (...) {
    entries_.pop_back();
    throw;
  }
}

std::filesystem::path PvdSeries::write(double time, const PointSet& set) {
  const std::filesystem::path vtu = next_file(time);
  write_vtu(vtu, set, encoding_, time);
  commit_entry(time, vtu);
  return vtu;
}

std::filesystem::path PvdSeries::write(double time, const cloud::PointCloud& cloud) {
  const std::filesystem::path vtu = next_file(time);
  write_vtu(vtu, cloud, encoding_, time);
  commit_entry(time, vtu);
  return vtu;
}

}  // namespace mfsoil::io
