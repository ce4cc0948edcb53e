// Point positions read from a file, for a cloud a user brings (geometry.points_file, docs/cloud.md):
//  - CSV: a header naming the columns, among them x, y and z (any order, other columns ignored), then one
//    point per line; blank lines and lines starting with '#' are skipped.
//  - VTU (VTK XML UnstructuredGrid, also PolyData): the Points array of the first piece, Float32 or
//    Float64, in any of VTK's encodings: ascii, inline binary (base64), appended raw or base64, each
//    uncompressed or zlib-compressed (vtkZLibDataCompressor), UInt32 or UInt64 headers. That covers
//    mfsoil's own fields_*.vtu, ParaView's "Save Data" and meshio's output.
// Every error is one line naming the file and, where there is one, the line.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tensor/tensor.hpp"

namespace mfsoil::io {

struct PointFile {
  std::filesystem::path path;
  std::vector<Vector3> points;
  std::vector<long> lines;  // CSV: the line of each point (1-based); empty for VTU
  // "FILE:LINE" for CSV, "FILE" for VTU: where to look for point k (messages name the point too).
  std::string where(std::size_t point) const;
};

// By the extension: .csv or .vtu (any case). Throws std::invalid_argument "FILE[:LINE]: why" for a file
// that cannot be read, another extension, a malformed or unsupported content, or no points.
PointFile read_point_file(const std::filesystem::path& path);

}  // namespace mfsoil::io
