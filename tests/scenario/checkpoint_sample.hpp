// A small checkpoint as a run writes one (a jittered 5 x 5 x 5 oedometer cloud with a named field of
// each kind, curve rows and field outputs), for the tests of the checkpoint reader.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "io/config.hpp"
#include "scenario/checkpoint.hpp"
#include "scenario/scenario.hpp"

namespace mfsoil::scenario::test {

inline const char* kSampleConfig = R"(test = "oedometer"
[geometry]
spacing = 0.025
jitter = 0.1
[initial]
e0 = 0.8
sigma0 = 50
[loading]
program = [100]
)";

inline Checkpoint sample_checkpoint() {
  Checkpoint c;
  c.input = {"test.toml", kSampleConfig, {{"time.strain_increment", "1e-4"}, {"method", "homogeneous"}}};
  c.cloud = make_initial_cloud(read_scenario(io::Config::parse(kSampleConfig, "test.toml")));
  c.cloud.add_scalar_field("pressure")[7] = 1.5;
  c.cloud.add_vector_field("previous_velocity")[3] = Vector3(1, 2, 3);
  c.cloud.add_tensor_field("stretching")[5] = Tensor::Identity();
  // Two stress points with a state variable of each kind (a staggered balance's).
  cloud::StressPointFields& e = c.cloud.stress_points;
  e.ends = {{0, 1}, {0, 5}};
  e.stress = {-50.0 * Tensor::Identity(), -60.0 * Tensor::Identity()};
  e.void_ratio = {0.8, 0.81};
  e.scalar_fields["bonding"] = {0.5, 0.25};
  e.tensor_fields["intergranular_strain"] = {Tensor::Zero(), 1e-4 * Tensor::Identity()};
  c.state.step = 3;
  c.state.time = 0.3;
  c.state.top = 0.0999;
  for (int k = 0; k <= 3; ++k) c.state.rows.push_back({double(k), 1, 0.1 * k, 1e-3 * k, 50.0 + k});
  c.state.fields = {{0.0, "fields_000000.vtu"}, {0.3, "fields_000001.vtu"}};
  return c;
}

inline std::string bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_bytes(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

// The bytes with the checksum trailer recomputed: a forged file that passes the checksum, so that the
// checks behind it are reached.
inline std::string with_checksum(std::string bytes) {
  const std::uint32_t crc = crc32(std::string_view(bytes).substr(0, bytes.size() - 4));
  bytes.replace(bytes.size() - 4, 4, reinterpret_cast<const char*>(&crc), 4);
  return bytes;
}

inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("mfsoil-scenario-" + name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace mfsoil::scenario::test
