#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "cloud/generators.hpp"
#include "io/vtk_writer.hpp"

namespace mfsoil::io {
namespace {

namespace fs = std::filesystem;

// What tests/io/read_vtu.py found in one step of a series (meshio for the VTU, XML for the PVD).
struct ReadStep {
  double time = 0;
  std::string file, time_value;
  std::size_t points = 0, vertex_cells = 0;
  std::vector<double> xyz;
  std::map<std::string, std::pair<int, std::vector<double>>> fields;  // name -> (components, values)
};

fs::path script() {
  return fs::path(MFSOIL_SOURCE_DIR) / "tests/io/read_vtu.py";
}

fs::path fresh_folder() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string("mfsoil_") + info->test_suite_name() + "_" + info->name();
  std::replace(name.begin(), name.end(), '/', '_');  // parameterised tests are named Suite/Test/param
  const fs::path dir = fs::path(testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<double> numbers(std::istringstream& in) {
  std::vector<double> v;
  std::string word;
  while (in >> word) v.push_back(std::stod(word));
  return v;
}

// Debian's python explicitly: the python3 first on PATH is a pyenv build without python3-meshio.
std::vector<ReadStep> read_back(const fs::path& pvd) {
  const std::string command = "/usr/bin/python3 '" + script().string() + "' '" + pvd.string() + "' 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run " + command);
  std::string output;
  char buffer[65536];
  while (std::size_t got = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, got);
  const int status = pclose(pipe);
  if (status != 0) throw std::runtime_error("read_vtu.py failed:\n" + output);
  std::vector<ReadStep> steps;
  std::istringstream lines(output);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream in(line);
    std::string kind, word;
    in >> kind;
    if (kind == "step") {
      ReadStep s;
      std::string time;
      in >> word >> word >> time >> word >> s.file >> word >> s.points >> word >> s.vertex_cells >> word >> s.time_value;
      s.time = std::stod(time);
      steps.push_back(s);
    } else if (kind == "points") {
      steps.back().xyz = numbers(in);
    } else if (kind == "field") {
      std::string name;
      int components = 0;
      in >> name >> components;
      steps.back().fields[name] = {components, numbers(in)};
    } else {
      throw std::runtime_error("unexpected reader output: " + line);
    }
  }
  return steps;
}

// A small cuboid whose every field holds values that differ per point, component and step.
cloud::PointCloud sample_cloud(int step) {
  cloud::CuboidSpec spec;
  spec.height = spec.width_y = spec.width_z = 0.02;
  spec.spacing = 0.01;
  spec.jitter = 0.2;
  cloud::PointCloud c = cloud::make_cuboid(spec);
  auto& pressure = c.add_scalar_field("pressure");
  auto& gradient = c.add_tensor_field("velocity_gradient");
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double s = step + 0.001 * static_cast<double>(i);
    c.velocity[i] = Vector3(-0.1 * s, 1.0 / 3.0, s);
    c.stress[i] = Tensor(Vector3(-100 - s, -40, -40).asDiagonal());
    c.stress[i](0, 1) = c.stress[i](1, 0) = 1.0 / 7.0 + s;
    c.void_ratio[i] = 0.67 + s;
    c.density[i] = 1.6 - 1e-3 * s;
    pressure[i] = -s;
    // Not symmetric, to check the row-major order of tensors.
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) gradient[i](r, col) = 10 * r + col + s;
  }
  return c;
}

void expect_vectors(const std::vector<Vector3>& v, const std::vector<double>& read, const std::string& name) {
  ASSERT_EQ(read.size(), 3 * v.size()) << name;
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(read[3 * i + k], v[i](k)) << name << " point " << i;
}

void expect_tensors(const std::vector<Tensor>& v, const std::vector<double>& read, const std::string& name) {
  ASSERT_EQ(read.size(), 9 * v.size()) << name;
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(read[9 * i + 3 * r + c], v[i](r, c)) << name << " point " << i;
}

void expect_scalars(const std::vector<double>& v, const std::vector<double>& read, const std::string& name) {
  ASSERT_EQ(read.size(), v.size()) << name;
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(read[i], v[i]) << name << " point " << i;
}

class VtkSeries : public testing::TestWithParam<VtuEncoding> {};

// Both encodings reproduce every value bit for bit: binary is raw doubles, ASCII the shortest text
// that reads back to the same double; so the comparisons are exact (EXPECT_EQ).
TEST_P(VtkSeries, MeshioReadsBackEveryFieldAndTimeOfTheSeries) {
  const fs::path dir = fresh_folder();
  const std::vector<double> times = {0.0, 0.1, 0.1 + 0.2};  // 0.30000000000000004: needs all 17 digits
  PvdSeries series(dir / "fields.pvd", {}, GetParam());
  for (std::size_t k = 0; k < times.size(); ++k) series.write(times[k], sample_cloud(static_cast<int>(k)));

  const std::vector<ReadStep> steps = read_back(dir / "fields.pvd");
  ASSERT_EQ(steps.size(), times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    const ReadStep& s = steps[k];
    const cloud::PointCloud c = sample_cloud(static_cast<int>(k));
    EXPECT_EQ(s.time, times[k]);
    EXPECT_EQ(std::stod(s.time_value), times[k]);
    EXPECT_EQ(s.file, "fields_00000" + std::to_string(k) + ".vtu");
    EXPECT_EQ(s.points, 27u);
    EXPECT_EQ(s.vertex_cells, 27u);
    expect_vectors(c.position, s.xyz, "position");
    EXPECT_EQ(s.fields.size(), cloud::kBuiltinFieldNames.size() - 1 + 2);  // position is the points
    expect_vectors(c.velocity, s.fields.at("velocity").second, "velocity");
    expect_tensors(c.stress, s.fields.at("stress").second, "stress");
    EXPECT_EQ(s.fields.at("stress").first, 9);
    expect_scalars(c.void_ratio, s.fields.at("void_ratio").second, "void_ratio");
    expect_scalars(c.density, s.fields.at("density").second, "density");
    expect_scalars(c.smoothing_length, s.fields.at("smoothing_length").second, "smoothing_length");
    expect_vectors(c.normal, s.fields.at("normal").second, "normal");
    expect_vectors(c.tangent_a, s.fields.at("tangent_a").second, "tangent_a");
    expect_vectors(c.tangent_b, s.fields.at("tangent_b").second, "tangent_b");
    expect_vectors(c.secondary_normal, s.fields.at("secondary_normal").second, "secondary_normal");
    expect_scalars(c.scalar_fields.at("pressure"), s.fields.at("pressure").second, "pressure");
    expect_tensors(c.tensor_fields.at("velocity_gradient"), s.fields.at("velocity_gradient").second, "velocity_gradient");
    const std::vector<double>& tag = s.fields.at("tag").second;
    const std::vector<double>& surfaces = s.fields.at("surfaces").second;
    ASSERT_EQ(tag.size(), c.size());
    for (std::size_t i = 0; i < c.size(); ++i) {
      EXPECT_EQ(tag[i], static_cast<int>(c.tag[i])) << i;
      EXPECT_EQ(surfaces[i], c.surfaces[i]) << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Encodings, VtkSeries, testing::Values(VtuEncoding::binary, VtuEncoding::ascii),
                         [](const auto& p) { return p.param == VtuEncoding::binary ? "binary" : "ascii"; });

// 1, 2 and 3 points give every base64 padding case (8 header bytes + 1, 2 or 3 bytes of UInt8).
TEST(VtkWriter, MeshioReadsPlainArraysOfEveryTypeAndLength) {
  const fs::path dir = fresh_folder();
  for (std::size_t n = 1; n <= 3; ++n) {
    std::vector<double> xyz, scalar;
    std::vector<std::int32_t> ints;
    std::vector<std::uint8_t> bytes;
    for (std::size_t i = 0; i < n; ++i) {
      xyz.insert(xyz.end(), {0.1 * i, -1.0 / 3.0, 1e-300});
      scalar.push_back(std::numeric_limits<double>::max() / (i + 1));
      ints.push_back(-2'000'000'000 + static_cast<int>(i));
      bytes.push_back(static_cast<std::uint8_t>(250 + i));
    }
    const PointSet set{xyz, {{"s", 1, std::span<const double>(scalar)}, {"i", 1, std::span<const std::int32_t>(ints)},
                             {"b", 1, std::span<const std::uint8_t>(bytes)}}};
    const fs::path vtu = dir / ("plain" + std::to_string(n) + ".vtu");
    write_vtu(vtu, set);
    write_pvd(dir / "plain.pvd", {{1.5, vtu.filename().string()}});
    const std::vector<ReadStep> steps = read_back(dir / "plain.pvd");
    ASSERT_EQ(steps.size(), 1u);
    EXPECT_EQ(steps[0].time, 1.5);
    EXPECT_EQ(steps[0].time_value, "none");
    EXPECT_EQ(steps[0].xyz, xyz);
    EXPECT_EQ(steps[0].fields.at("s").second, scalar);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(steps[0].fields.at("i").second[i], ints[i]);
      EXPECT_EQ(steps[0].fields.at("b").second[i], bytes[i]);
    }
  }
}

TEST(VtkWriter, RefusesNonFiniteValuesNamingFieldAndPointAndLeavesNoFile) {
  const fs::path dir = fresh_folder();
  cloud::PointCloud c = sample_cloud(0);
  c.stress[5](2, 1) = std::numeric_limits<double>::quiet_NaN();
  try {
    write_vtu(dir / "bad.vtu", c);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'stress'"), std::string::npos) << what;
    EXPECT_NE(what.find("point 5"), std::string::npos) << what;
  }
  c = sample_cloud(0);
  c.position[26](0) = std::numeric_limits<double>::infinity();
  try {
    write_vtu(dir / "bad.vtu", c);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'position' at point 26"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir));  // neither bad.vtu nor bad.vtu.partial
}

TEST(VtkWriter, SeriesRefusesATimeThatDoesNotIncreaseAndKeepsItsList) {
  const fs::path dir = fresh_folder();
  PvdSeries series(dir / "run.pvd");
  series.write(1.0, sample_cloud(0));
  EXPECT_THROW(series.write(1.0, sample_cloud(1)), std::invalid_argument);
  EXPECT_THROW(series.write(std::nan(""), sample_cloud(1)), std::invalid_argument);
  cloud::PointCloud bad = sample_cloud(1);
  bad.density[3] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(series.write(2.0, bad), std::runtime_error);
  ASSERT_EQ(series.entries().size(), 1u);
  series.write(2.0, sample_cloud(1));
  const std::vector<ReadStep> steps = read_back(dir / "run.pvd");
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[1].time, 2.0);
  EXPECT_EQ(steps[1].file, "run_000001.vtu");
  EXPECT_FALSE(fs::exists(dir / "run_000002.vtu"));
}

TEST(VtkWriter, RejectsArraysThatDoNotMatchThePoints) {
  const fs::path dir = fresh_folder();
  const std::vector<double> xyz = {0, 0, 0, 1, 1, 1}, two = {1, 2}, three = {1, 2, 3};
  EXPECT_THROW(write_vtu(dir / "a.vtu", PointSet{xyz, {{"v", 3, std::span<const double>(three)}}}), std::invalid_argument);
  EXPECT_THROW(write_vtu(dir / "a.vtu", PointSet{xyz, {{"bad name", 1, std::span<const double>(two)}}}), std::invalid_argument);
  EXPECT_THROW(write_vtu(dir / "a.vtu", PointSet{std::span<const double>(xyz).first(5), {}}), std::invalid_argument);
  EXPECT_NO_THROW(write_vtu(dir / "a.vtu", PointSet{xyz, {{"s", 1, std::span<const double>(two)}}}));
}

}  // namespace
}  // namespace mfsoil::io
