#include <fmt/format.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "cloud/blue_noise.hpp"
#include "cloud/generators.hpp"
#include "cloud/imported_cloud.hpp"
#include "io/point_file.hpp"
#include "io/vtk_writer.hpp"

namespace mfsoil::io {
namespace {

namespace fs = std::filesystem;

fs::path fresh_folder() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::path(testing::TempDir()) / (std::string("point_file_") + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Shortest round-trip decimals: read back bit for bit.
void write_csv_points(const fs::path& path, const std::vector<Vector3>& points, const std::string& header = "x,y,z") {
  std::string text = header + "\n";
  for (const Vector3& x : points) text += fmt::format("{},{},{}\n", x[0], x[1], x[2]);
  write_text(path, text);
}

cloud::PointCloud triaxial_cloud(double jitter = 0.0) {
  cloud::CylinderSpec s;
  s.spacing = 0.0167;  // the 273-point cloud
  s.jitter = jitter;
  return cloud::make_cylinder(s);
}

std::string error_of(const fs::path& path) {
  try {
    read_point_file(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(PointFile, CsvReadsBackBitForBitWithColumnsInAnyOrder) {
  const fs::path dir = fresh_folder();
  const cloud::PointCloud c = triaxial_cloud(0.3);
  write_csv_points(dir / "a.csv", c.position);
  EXPECT_EQ(read_point_file(dir / "a.csv").points, c.position);
  std::string text = "# exported by hand\nid, Z ,x,y\n\n";
  for (std::size_t i = 0; i < c.size(); ++i)
    text += fmt::format("{},{},{},{}\n", i, c.position[i][2], c.position[i][0], c.position[i][1]);
  write_text(dir / "b.CSV", text);
  const PointFile f = read_point_file(dir / "b.CSV");
  EXPECT_EQ(f.points, c.position);
  EXPECT_EQ(f.lines.front(), 4);
  EXPECT_EQ(f.where(1), (dir / "b.CSV").string() + ":5");
}

// mfsoil's own fields_*.vtu (binary: inline base64 with UInt64 headers; ascii: shortest decimals).
TEST(PointFile, ReadsMfsoilsOwnVtuInBothEncodings) {
  const fs::path dir = fresh_folder();
  const cloud::PointCloud c = triaxial_cloud(0.2);
  write_vtu(dir / "binary.vtu", c, VtuEncoding::binary, 0.5);
  write_vtu(dir / "ascii.vtu", c, VtuEncoding::ascii);
  EXPECT_EQ(read_point_file(dir / "binary.vtu").points, c.position);
  EXPECT_EQ(read_point_file(dir / "ascii.vtu").points, c.position);
}

// Files of a real writer (meshio, tests/io/write_vtu.py): zlib-compressed with UInt32 and UInt64
// headers, uncompressed, ascii. Debian's python explicitly (python3-meshio).
TEST(PointFile, ReadsMeshioVtuCompressedAndNot) {
  const fs::path dir = fresh_folder();
  const cloud::PointCloud c = cloud::make_blue_noise(cloud::SampleShape::cylinder(0.1, 0.1), {0.02, 3, 2.5});
  write_csv_points(dir / "points.csv", c.position);
  const std::string command = fmt::format("/usr/bin/python3 '{}/tests/io/write_vtu.py' '{}' '{}' 2>&1", MFSOIL_SOURCE_DIR,
                                          (dir / "points.csv").string(), dir.string());
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  for (const char* name : {"meshio-zlib.vtu", "meshio-zlib64.vtu", "meshio-raw.vtu"})
    EXPECT_EQ(read_point_file(dir / name).points, c.position) << name;
  const PointFile ascii = read_point_file(dir / "meshio-ascii.vtu");
  ASSERT_EQ(ascii.points.size(), c.size());
  for (std::size_t i = 0; i < c.size(); ++i)  // meshio writes ascii with 11 or more digits
    EXPECT_LT((ascii.points[i] - c.position[i]).norm(), 1e-11) << i;
}

std::string base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    unsigned v = 0;
    for (std::size_t k = 0; k < 3; ++k) v = v << 8 | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63u] : '=';
  }
  return out;
}

std::string raw(const void* data, std::size_t n) { return {static_cast<const char*>(data), n}; }

// One array as VTK writes it: [byte count][data] uncompressed, [blocks, block size, last block size,
// compressed sizes][zlib blocks] compressed (one block here), UInt64 header words.
std::pair<std::string, std::string> vtk_block(const std::string& data, bool zlib) {
  if (!zlib) {
    const std::uint64_t n = data.size();
    return {raw(&n, 8), data};
  }
  uLongf packed = compressBound(data.size());
  std::string out(packed, '\0');
  compress2(reinterpret_cast<Bytef*>(out.data()), &packed, reinterpret_cast<const Bytef*>(data.data()), data.size(), 6);
  out.resize(packed);
  const std::uint64_t header[4] = {1, data.size(), data.size(), packed};
  return {raw(header, sizeof header), out};
}

// ParaView's default "Save Data" layout: arrays appended after the XML, raw bytes (or base64), zlib or
// not; another array before the Points so that the offset matters.
std::string appended_vtu(const std::vector<Vector3>& points, bool zlib, bool base64_encoding) {
  std::vector<double> e(points.size(), 0.7);
  const auto [eh, ed] = vtk_block(raw(e.data(), 8 * e.size()), zlib);
  const auto [ph, pd] = vtk_block(raw(points.data(), 24 * points.size()), zlib);
  const auto encode = [&](const std::string& header, const std::string& data) {
    if (!base64_encoding) return header + data;
    return zlib ? base64(header) + base64(data) : base64(header + data);
  };
  const std::string first = encode(eh, ed), second = encode(ph, pd);
  return fmt::format(
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\"{}>\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"0\">\n"
      "      <PointData>\n        <DataArray type=\"Float64\" Name=\"e\" format=\"appended\" RangeMin=\"0.7\" offset=\"0\"/>\n"
      "      </PointData>\n      <Points>\n        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" "
      "format=\"appended\" offset=\"{}\"/>\n      </Points>\n    </Piece>\n  </UnstructuredGrid>\n"
      "  <AppendedData encoding=\"{}\">\n   _{}{}\n  </AppendedData>\n</VTKFile>\n",
      zlib ? " compressor=\"vtkZLibDataCompressor\"" : "", points.size(), first.size(), base64_encoding ? "base64" : "raw", first,
      second);
}

TEST(PointFile, ReadsAppendedRawAndBase64DataCompressedOrNot) {
  const fs::path dir = fresh_folder();
  const cloud::PointCloud c = triaxial_cloud(0.35);
  for (const bool zlib : {false, true})
    for (const bool b64 : {false, true}) {
      const fs::path path = dir / fmt::format("appended-{}-{}.vtu", zlib, b64);
      write_text(path, appended_vtu(c.position, zlib, b64));
      EXPECT_EQ(read_point_file(path).points, c.position) << path;
    }
}

TEST(PointFile, BadFilesGiveOneLineNamingTheFileAndLine) {
  const fs::path dir = fresh_folder();
  const auto expect_error = [&](const std::string& name, const std::string& text, const std::string& part) {
    write_text(dir / name, text);
    const std::string e = error_of(dir / name);
    EXPECT_NE(e.find(part), std::string::npos) << name << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    EXPECT_EQ(e.rfind((dir / name).string(), 0), 0u) << e;
  };
  expect_error("no-header.csv", "0.1,0.2,0.3\n", ":1: the header '0.1,0.2,0.3' must name the columns x, y and z");
  expect_error("bad-number.csv", "x,y,z\n0,0,0\n0.1,zero,0\n", ":3: y = 'zero' is not a finite number");
  expect_error("columns.csv", "x,y,z\n0,0,0\n0.1,0\n", ":3: 2 columns, the header has 3");
  expect_error("empty.csv", "x,y,z\n", "no points after the header");
  expect_error("nan.csv", "x,y,z\nnan,0,0\n", ":2: x = 'nan' is not a finite number");
  expect_error("points.txt", "x,y,z\n", "the extension must be .csv or .vtu");
  expect_error("not-vtk.vtu", "<?xml version=\"1.0\"?>\n<Mesh/>\n", "no <VTKFile> element");
  const std::string head = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" header_type=\"UInt64\">\n<UnstructuredGrid>\n";
  expect_error("short.vtu",
               head + "<Piece NumberOfPoints=\"2\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n"
                      "0 0 0 1 1\n</DataArray></Points></Piece></UnstructuredGrid></VTKFile>\n",
               ":6: the Points array holds 5 values; 2 points need 6");
  expect_error("word.vtu",
               head + "<Piece NumberOfPoints=\"1\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n"
                      "0 zero 0\n</DataArray></Points></Piece></UnstructuredGrid></VTKFile>\n",
               ":7: 'zero' in the Points array is not a number");
  expect_error("int.vtu",
               head + "<Piece NumberOfPoints=\"1\">\n<Points>\n<DataArray type=\"Int32\" NumberOfComponents=\"3\" format=\"ascii\">\n"
                      "0 0 0\n</DataArray></Points></Piece></UnstructuredGrid></VTKFile>\n",
               ":6: the Points array is of type 'Int32'; Float32 or Float64 expected");
  expect_error("lz4.vtu", "<VTKFile type=\"UnstructuredGrid\" compressor=\"vtkLZ4DataCompressor\">\n",
               ":1: compressor 'vtkLZ4DataCompressor' is not supported");
  // Base64 cut short: the header promises 48 bytes.
  const std::uint64_t n = 48;
  expect_error("cut.vtu",
               head + "<Piece NumberOfPoints=\"2\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"binary\">\n" +
                   base64(raw(&n, 8) + std::string(20, 'a')) + "\n</DataArray></Points></Piece></UnstructuredGrid></VTKFile>\n",
               ":6: the base64 data is shorter than its header says");
  EXPECT_NE(error_of(dir / "missing.csv").find("missing.csv: cannot be read"), std::string::npos);
}

// A file written from a generated cloud is tagged as the generator tagged it: the lattice (regular and
// jittered 0.35) and blue noise, cylinder and cuboid, through CSV and VTU.
TEST(PointFile, CloudWrittenFromAGeneratedOneReproducesItsTags) {
  const fs::path dir = fresh_folder();
  cloud::CuboidSpec box;
  box.spacing = 0.02;
  box.width_z = 0.06;
  box.jitter = 0.35;
  const std::vector<std::pair<cloud::SampleShape, cloud::PointCloud>> cases{
      {cloud::SampleShape::cylinder(0.1, 0.1), triaxial_cloud()},
      {cloud::SampleShape::cylinder(0.1, 0.1), triaxial_cloud(0.35)},
      {cloud::SampleShape::cuboid(0.1, 0.1, 0.06), cloud::make_cuboid(box)},
      {cloud::SampleShape::cylinder(0.1, 0.1), cloud::make_blue_noise(cloud::SampleShape::cylinder(0.1, 0.1), {0.0125, 2, 2.5})},
      {cloud::SampleShape::cuboid(0.1, 0.1, 0.06), cloud::make_blue_noise(cloud::SampleShape::cuboid(0.1, 0.1, 0.06), {0.015, 2, 2.5})}};
  int k = 0;
  for (const auto& [shape, generated] : cases) {
    const fs::path csv = dir / fmt::format("{}.csv", k), vtu = dir / fmt::format("{}.vtu", k);
    ++k;
    write_csv_points(csv, generated.position);
    write_vtu(vtu, generated);
    for (const fs::path& file : {csv, vtu}) {
      const cloud::ImportedCloud imported = cloud::import_cloud(read_point_file(file).points, shape);
      const cloud::PointCloud& c = imported.cloud;
      ASSERT_EQ(c.size(), generated.size());
      EXPECT_EQ(c.tag, generated.tag) << file;
      EXPECT_EQ(c.surfaces, generated.surfaces) << file;
      for (std::size_t i = 0; i < c.size(); ++i) {
        EXPECT_LT((c.position[i] - generated.position[i]).norm(), 1e-16) << file << " " << i;
        EXPECT_LT((c.normal[i] - generated.normal[i]).norm(), 1e-14) << file << " " << i;
        EXPECT_LT((c.secondary_normal[i] - generated.secondary_normal[i]).norm(), 1e-14) << file << " " << i;
        EXPECT_LT((c.tangent_a[i] - generated.tangent_a[i]).norm(), 1e-14) << file << " " << i;
      }
    }
  }
}

}  // namespace
}  // namespace mfsoil::io
