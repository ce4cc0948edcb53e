// ParaView output of point fields: one VTU file (VTK XML UnstructuredGrid of VTK_VERTEX cells) per
// output time and a PVD collection that lists (time, file), so ParaView opens the run as a time series.
// Files are written atomically (io/atomic_file.hpp); a non-finite value is refused, never written.
// docs/cloud.md describes the format.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "cloud/point_cloud.hpp"

namespace mfsoil::io {

// binary: each array base64-encoded inline with a UInt64 byte-count header, in the machine's byte
// order: raw doubles, read back bit for bit, 10.7 characters per double whatever its value, and about
// 2.5x faster to write. ascii: decimal text, the shortest that reads back to the same double (up to 24
// characters; a fresh cloud full of zeros and ones is smaller in ASCII), for reading by eye.
enum class VtuEncoding { binary, ascii };

// One point-data array: `components` entries per point, point after point. VTK's conventions: 3 for
// a vector, 9 for a tensor in row-major order (xx, xy, xz, yx, ...). Name: [A-Za-z0-9_]+.
struct PointArray {
  std::string name;
  int components = 1;
  std::variant<std::span<const double>, std::span<const std::int32_t>, std::span<const std::uint8_t>> values;
};

struct PointSet {
  std::span<const double> points;  // x, y, z of each point, m
  std::vector<PointArray> arrays;
};

// Writes `set` to `path`. time, if given, is stored as the VTK field "TimeValue" so that a single file
// also knows its time. Throws std::runtime_error naming the array and the point if a value is not
// finite, and std::invalid_argument on a bad name or an array whose length does not match the points;
// nothing is left at path (nor a .partial) in either case.
void write_vtu(const std::filesystem::path& path, const PointSet& set, VtuEncoding encoding = VtuEncoding::binary,
               std::optional<double> time = std::nullopt);

// Every field of the cloud, under the names of cloud::kBuiltinFieldNames and the extra fields' names:
// vectors as 3, tensors as 9 (row-major), tag and surfaces as UInt8 (values of cloud::BoundaryTag and
// the bits of cloud::surface).
void write_vtu(const std::filesystem::path& path, const cloud::PointCloud& cloud,
               VtuEncoding encoding = VtuEncoding::binary, std::optional<double> time = std::nullopt);

struct PvdEntry {
  double time;       // s
  std::string file;  // VTU file name, relative to the PVD file's folder
};

// Writes the collection file listing `entries` (atomically, so a reader never sees half a list).
void write_pvd(const std::filesystem::path& path, const std::vector<PvdEntry>& entries);

// A time series: <folder>/<stem>.pvd with <folder>/<stem>_<step, 6 digits>.vtu beside it. Each write()
// writes the step's VTU and then rewrites the PVD, so after a crash the PVD lists exactly the complete
// steps. Times must be finite and strictly increasing (std::invalid_argument otherwise).
class PvdSeries {
 public:
  // pvd_path: the collection file, e.g. out/fields.pvd. existing: entries of an earlier run to continue.
  explicit PvdSeries(std::filesystem::path pvd_path, std::vector<PvdEntry> existing = {},
                     VtuEncoding encoding = VtuEncoding::binary);
  std::filesystem::path write(double time, const PointSet& set);  // returns the VTU path
  std::filesystem::path write(double time, const cloud::PointCloud& cloud);
  const std::vector<PvdEntry>& entries() const { return entries_; }
  const std::filesystem::path& path() const { return pvd_path_; }

 private:
  std::filesystem::path next_file(double time);
  void commit_entry(double time, const std::filesystem::path& vtu);

  std::filesystem::path pvd_path_;
  std::vector<PvdEntry> entries_;
  VtuEncoding encoding_;
};

}  // namespace mfsoil::io
