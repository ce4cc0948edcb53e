#include "scenario/checkpoint.hpp"

#include <fmt/format.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace mfsoil::scenario {

namespace {

constexpr char kMagic[8] = {'M', 'F', 'S', 'O', 'I', 'L', 'C', 'K'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kEndMark = 0x21444e45;  // "END!"
// Byte-order probe: a reader on a machine of the other order sees a different value and refuses.
constexpr std::uint32_t kOrder = 0x01020304;

class Writer {
 public:
  explicit Writer(std::ostream& out) : out_(out) {}
  template <class T>
  void raw(const T* data, std::size_t n) {
    out_.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(T)));
  }
  template <class T>
  void value(T v) { raw(&v, 1); }
  void text(const std::string& s) {
    value<std::uint64_t>(s.size());
    raw(s.data(), s.size());
  }
  template <class T>
  void array(const std::vector<T>& v) {
    value<std::uint64_t>(v.size());
    raw(v.data(), v.size());
  }

 private:
  std::ostream& out_;
};

class Reader {
 public:
  Reader(std::istream& in, std::string name) : in_(in), name_(std::move(name)) {}
  template <class T>
  void raw(T* data, std::size_t n) {
    in_.read(reinterpret_cast<char*>(data), static_cast<std::streamsize>(n * sizeof(T)));
    if (!in_) fail("it ends early");
  }
  template <class T>
  T value() {
    T v;
    raw(&v, 1);
    return v;
  }
  std::uint64_t count(std::uint64_t limit = 1ull << 34) {
    const auto n = value<std::uint64_t>();
    if (n > limit) fail("a length is out of range");
    return n;
  }
  std::string text() {
    std::string s(count(1ull << 30), '\0');
    raw(s.data(), s.size());
    return s;
  }
  template <class T>
  void array(std::vector<T>& v, std::size_t expected) {
    if (count() != expected) fail("a field has the wrong length");
    v.resize(expected);
    raw(v.data(), expected);
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::invalid_argument(fmt::format("checkpoint {}: not a complete mfsoil checkpoint ({})", name_, why));
  }

 private:
  std::istream& in_;
  std::string name_;
};

}  // namespace

void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c) {
  io::ensure_parent_directory(path);
  c.cloud.check_consistent();
  io::AtomicFile file(path);
  Writer w(file.stream());
  w.raw(kMagic, 8);
  w.value(kVersion);
  w.value(kOrder);
  w.text(c.input.config_name);
  w.text(c.input.config_text);
  w.value<std::uint64_t>(c.input.overrides.size());
  for (const auto& [k, v] : c.input.overrides) {
    w.text(k);
    w.text(v);
  }
  const RunState& s = c.state;
  w.value<std::int64_t>(s.step);
  w.value(s.time);
  w.value<std::int32_t>(s.phase);
  w.value(s.top);
  w.value(s.direction);
  w.value(s.phase_from);
  w.value<std::uint64_t>(s.rows.size());
  w.value<std::uint64_t>(s.rows.empty() ? 0 : s.rows[0].size());
  for (const auto& row : s.rows) w.raw(row.data(), row.size());
  w.value<std::uint64_t>(s.fields.size());
  for (const io::PvdEntry& e : s.fields) {
    w.value(e.time);
    w.text(e.file);
  }
  const cloud::PointCloud& p = c.cloud;
  w.value<std::uint64_t>(p.size());
  w.array(p.position);
  w.array(p.velocity);
  w.array(p.stress);
  w.array(p.void_ratio);
  w.array(p.density);
  w.array(p.smoothing_length);
  w.array(p.tag);
  w.array(p.surfaces);
  w.array(p.normal);
  w.array(p.tangent_a);
  w.array(p.tangent_b);
  w.array(p.secondary_normal);
  const auto named = [&](const auto& fields) {
    w.value<std::uint64_t>(fields.size());
    for (const auto& [name, values] : fields) {
      w.text(name);
      w.array(values);
    }
  };
  named(p.scalar_fields);
  named(p.vector_fields);
  named(p.tensor_fields);
  w.value(kEndMark);
  file.commit();
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("checkpoint {}: cannot be read", path.string()));
  Reader r(in, path.string());
  char magic[8];
  r.raw(magic, 8);
  if (std::memcmp(magic, kMagic, 8) != 0) r.fail("wrong magic");
  if (r.value<std::uint32_t>() != kVersion) r.fail("another format version");
  if (r.value<std::uint32_t>() != kOrder) r.fail("written on a machine of another byte order");
  Checkpoint c;
  c.input.config_name = r.text();
  c.input.config_text = r.text();
  for (std::uint64_t k = 0, n = r.count(1 << 20); k < n; ++k) {
    std::string key = r.text();
    std::string value = r.text();
    c.input.overrides.emplace_back(std::move(key), std::move(value));
  }
  RunState& s = c.state;
  s.step = r.value<std::int64_t>();
  s.time = r.value<double>();
  s.phase = r.value<std::int32_t>();
  s.top = r.value<double>();
  s.direction = r.value<double>();
  s.phase_from = r.value<double>();
  const auto rows = r.count(), cols = r.count(1000);
  s.rows.assign(rows, std::vector<double>(cols));
  for (auto& row : s.rows) r.raw(row.data(), cols);
  for (std::uint64_t k = 0, n = r.count(); k < n; ++k) {
    io::PvdEntry e;
    e.time = r.value<double>();
    e.file = r.text();
    s.fields.push_back(std::move(e));
  }
  cloud::PointCloud& p = c.cloud;
  const std::size_t n = r.count();
  p.resize(n);
  r.array(p.position, n);
  r.array(p.velocity, n);
  r.array(p.stress, n);
  r.array(p.void_ratio, n);
  r.array(p.density, n);
  r.array(p.smoothing_length, n);
  r.array(p.tag, n);
  r.array(p.surfaces, n);
  r.array(p.normal, n);
  r.array(p.tangent_a, n);
  r.array(p.tangent_b, n);
  r.array(p.secondary_normal, n);
  for (std::uint64_t k = 0, m = r.count(1000); k < m; ++k) {
    const std::string name = r.text();
    r.array(p.add_scalar_field(name), n);
  }
  for (std::uint64_t k = 0, m = r.count(1000); k < m; ++k) {
    const std::string name = r.text();
    r.array(p.add_vector_field(name), n);
  }
  for (std::uint64_t k = 0, m = r.count(1000); k < m; ++k) {
    const std::string name = r.text();
    r.array(p.add_tensor_field(name), n);
  }
  if (r.value<std::uint32_t>() != kEndMark) r.fail("no end mark");
  return c;
}

std::filesystem::path checkpoint_path(const std::filesystem::path& run_dir, long step) {
  return run_dir / "checkpoints" / fmt::format("checkpoint_{:09d}.bin", step);
}

std::filesystem::path latest_checkpoint(const std::filesystem::path& run_dir) {
  const auto dir = run_dir / "checkpoints";
  std::filesystem::path best;
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec)) {
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("checkpoint_", 0) == 0 && e.path().extension() == ".bin" && (best.empty() || n > best.filename().string()))
        best = e.path();
    }
  }
  if (best.empty())
    throw std::invalid_argument(fmt::format("--restart {}: no checkpoint in {}", run_dir.string(), dir.string()));
  return best;
}

}  // namespace mfsoil::scenario
