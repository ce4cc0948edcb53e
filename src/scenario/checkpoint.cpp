#include "scenario/checkpoint.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace mfsoil::scenario {

namespace {

constexpr char kMagic[8] = {'M', 'F', 'S', 'O', 'I', 'L', 'C', 'K'};
// 2: the CRC-32 trailer. Version 1 files (without it) are refused: nothing could tell them intact.
// 3: the run state's point-management counts and carried-over surface reference.
// 4: the cloud's stress points (a staggered balance's state at the edges).
constexpr std::uint32_t kVersion = 4;
constexpr std::uint32_t kEndMark = 0x21444e45;  // "END!"
// Byte-order probe: a reader on a machine of the other order sees a different value and refuses.
constexpr std::uint32_t kOrder = 0x01020304;
constexpr std::size_t kTrailer = sizeof(std::uint32_t);  // the CRC-32

// Tables of "slicing by 8": t[0] is the byte-wise table, t[k][b] the CRC of byte b followed by k zero
// bytes, so that eight bytes are folded in at a time (about six times the speed of the byte-wise loop).
using CrcTables = std::array<std::array<std::uint32_t, 256>, 8>;
constexpr CrcTables crc_tables() {
  CrcTables t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][i] = c;
  }
  for (std::size_t k = 1; k < 8; ++k)
    for (std::size_t i = 0; i < 256; ++i) t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xffu];
  return t;
}
constexpr CrcTables kCrc = crc_tables();

class Writer {
 public:
  explicit Writer(std::ostream& out) : out_(out) {}
  template <class T>
  void raw(const T* data, std::size_t n) {
    const std::string_view bytes(reinterpret_cast<const char*>(data), n * sizeof(T));
    crc_ = crc32(bytes, crc_);
    out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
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
  // The checksum of everything written so far, itself not part of it.
  void trailer() {
    const std::uint32_t crc = crc_;
    out_.write(reinterpret_cast<const char*>(&crc), sizeof crc);
  }

 private:
  std::ostream& out_;
  std::uint32_t crc_ = 0;
};

// Reads the body of a checkpoint whose checksum has been verified. Every length is checked against the
// bytes left before the trailer, in units of what it counts, so nothing larger than the file is
// allocated whatever a length field says.
class Reader {
 public:
  Reader(std::istream& in, std::string name, std::uint64_t body) : in_(in), name_(std::move(name)), left_(body) {}
  template <class T>
  void raw(T* data, std::size_t n) {
    if (n > left_ / sizeof(T)) fail("it ends early");
    in_.read(reinterpret_cast<char*>(data), static_cast<std::streamsize>(n * sizeof(T)));
    if (!in_) fail("it ends early");
    left_ -= n * sizeof(T);
  }
  template <class T>
  T value() {
    T v;
    raw(&v, 1);
    return v;
  }
  // A length of items of at least `bytes_each` bytes in the file, and at most `limit`.
  std::uint64_t count(std::uint64_t bytes_each, std::uint64_t limit = std::numeric_limits<std::uint64_t>::max()) {
    const auto n = value<std::uint64_t>();
    if (n > limit || n > left_ / bytes_each) fail(fmt::format("a length field says {}, more than the file holds", n));
    return n;
  }
  std::string text() {
    std::string s(count(1), '\0');
    raw(s.data(), s.size());
    return s;
  }
  template <class T>
  void array(std::vector<T>& v, std::size_t expected) {
    if (value<std::uint64_t>() != expected) fail("a field has the wrong length");
    if (expected > left_ / sizeof(T)) fail("it ends early");
    v.resize(expected);
    raw(v.data(), expected);
  }
  std::uint64_t left() const { return left_; }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::invalid_argument(fmt::format("checkpoint {}: not a complete mfsoil checkpoint ({})", name_, why));
  }

 private:
  std::istream& in_;
  std::string name_;
  std::uint64_t left_;
};

// The bytes of one point in the file (position to secondary_normal), the least a point count costs.
constexpr std::uint64_t kPointBytes = 6 * sizeof(Vector3) + sizeof(Tensor) + 3 * sizeof(double) +
                                      sizeof(cloud::BoundaryTag) + sizeof(std::uint8_t);
// Bits of every surface cloud::surface names.
constexpr std::uint8_t kSurfaceBits = cloud::surface::plates | cloud::surface::walls | cloud::surface::membrane;

}  // namespace

std::uint32_t crc32(std::string_view data, std::uint32_t crc) {
  crc = ~crc;
  const auto* p = reinterpret_cast<const unsigned char*>(data.data());
  std::size_t n = data.size();
  for (; n >= 8; n -= 8, p += 8) {
    // Byte by byte, so that the result does not depend on the machine's byte order.
    const std::uint32_t lo = crc ^ (std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
                                    std::uint32_t(p[3]) << 24);
    crc = kCrc[7][lo & 0xffu] ^ kCrc[6][(lo >> 8) & 0xffu] ^ kCrc[5][(lo >> 16) & 0xffu] ^ kCrc[4][lo >> 24] ^
          kCrc[3][p[4]] ^ kCrc[2][p[5]] ^ kCrc[1][p[6]] ^ kCrc[0][p[7]];
  }
  for (; n > 0; --n, ++p) crc = kCrc[0][(crc ^ *p) & 0xffu] ^ (crc >> 8);
  return ~crc;
}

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
  w.value<std::int64_t>(s.points_added);
  w.value<std::int64_t>(s.points_merged);
  w.value(s.surface_volume0);
  w.value(s.plate_area_scale);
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
  const cloud::StressPointFields& e = p.stress_points;
  w.value<std::uint64_t>(e.size());
  w.array(e.ends);
  w.array(e.stress);
  w.array(e.void_ratio);
  named(e.scalar_fields);
  named(e.tensor_fields);
  w.value(kEndMark);
  w.trailer();
  file.commit();
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  const std::string name = path.string();
  const auto refuse = [&](const std::string& why) {
    throw std::invalid_argument(fmt::format("checkpoint {}: {}", name, why));
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) refuse("not a regular file");
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  if (ec || !in) refuse("cannot be read");
  if (size < sizeof kMagic + kTrailer) refuse(fmt::format("damaged (only {} bytes)", size));

  // First the checksum over the whole body, in blocks: nothing of a damaged file is used.
  std::uint32_t crc = 0;
  std::string block(static_cast<std::size_t>(std::min<std::uint64_t>(size, 1 << 20)), '\0');
  for (std::uint64_t left = size - kTrailer; left > 0;) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(left, block.size()));
    if (!in.read(block.data(), static_cast<std::streamsize>(n))) refuse("cannot be read to its end");
    crc = crc32(std::string_view(block.data(), n), crc);
    left -= n;
  }
  std::uint32_t stored = 0;
  if (!in.read(reinterpret_cast<char*>(&stored), sizeof stored)) refuse("cannot be read to its end");
  in.seekg(0);
  Reader r(in, name, size - kTrailer);
  char magic[8];
  r.raw(magic, 8);
  if (std::memcmp(magic, kMagic, 8) != 0) refuse("not an mfsoil checkpoint (wrong magic)");
  if (const auto v = r.value<std::uint32_t>(); v != kVersion)
    refuse(fmt::format("format version {}; this mfsoil reads version {} (with a checksum) only", v, kVersion));
  if (crc != stored)
    refuse(fmt::format("damaged (checksum {:08x}, the file says {:08x}: changed or truncated since it was written)", crc,
                       stored));
  if (r.value<std::uint32_t>() != kOrder) r.fail("written on a machine of another byte order");
  Checkpoint c;
  c.input.config_name = r.text();
  c.input.config_text = r.text();
  for (std::uint64_t k = 0, n = r.count(2 * sizeof(std::uint64_t)); k < n; ++k) {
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
  s.points_added = r.value<std::int64_t>();
  s.points_merged = r.value<std::int64_t>();
  s.surface_volume0 = r.value<double>();
  s.plate_area_scale = r.value<double>();
  if (s.step < 0 || s.phase < 0 || !std::isfinite(s.time) || !(s.top > 0) || std::abs(s.direction) != 1.0 ||
      s.points_added < 0 || s.points_merged < 0 || !(s.surface_volume0 >= 0) || !(s.plate_area_scale >= 0) ||
      !std::isfinite(s.surface_volume0) || !std::isfinite(s.plate_area_scale))
    r.fail("a run state no run can have");
  const auto rows = r.value<std::uint64_t>(), cols = r.value<std::uint64_t>();
  if (cols > 1000 || (rows > 0 && cols == 0) || (cols > 0 && rows > r.left() / (cols * sizeof(double))))
    r.fail(fmt::format("{} curve rows of {} values, more than the file holds", rows, cols));
  s.rows.assign(rows, std::vector<double>(cols));
  for (auto& row : s.rows) r.raw(row.data(), cols);
  for (std::uint64_t k = 0, n = r.count(sizeof(double) + sizeof(std::uint64_t)); k < n; ++k) {
    io::PvdEntry e;
    e.time = r.value<double>();
    e.file = r.text();
    s.fields.push_back(std::move(e));
  }
  cloud::PointCloud& p = c.cloud;
  const std::size_t n = r.count(kPointBytes);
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
  for (std::size_t i = 0; i < n; ++i)
    if (static_cast<int>(p.tag[i]) >= cloud::kTagCount || (p.surfaces[i] & ~kSurfaceBits))
      r.fail(fmt::format("point {} has an unknown boundary tag", i));
  // Named fields: a name that is not a field name (PointCloud::add_*_field refuses it) is refused.
  // Of `items` values each (the points', the stress points').
  const auto named = [&](auto add, std::uint64_t bytes_each, std::size_t items) {
    for (std::uint64_t k = 0, m = r.count(sizeof(std::uint64_t) + bytes_each * items, 1000); k < m; ++k) {
      const std::string field = r.text();
      decltype(&add(field)) values = nullptr;
      try {
        values = &add(field);
      } catch (const std::invalid_argument& e) {
        r.fail(e.what());
      }
      r.array(*values, items);
    }
  };
  named([&](const std::string& f) -> auto& { return p.add_scalar_field(f); }, sizeof(double), n);
  named([&](const std::string& f) -> auto& { return p.add_vector_field(f); }, sizeof(Vector3), n);
  named([&](const std::string& f) -> auto& { return p.add_tensor_field(f); }, sizeof(Tensor), n);
  cloud::StressPointFields& e = p.stress_points;
  const std::size_t edges = r.count(sizeof(e.ends[0]) + sizeof(Tensor) + sizeof(double));
  r.array(e.ends, edges);
  r.array(e.stress, edges);
  r.array(e.void_ratio, edges);
  named([&](const std::string& f) -> auto& { return e.scalar_fields[f]; }, sizeof(double), edges);
  named([&](const std::string& f) -> auto& { return e.tensor_fields[f]; }, sizeof(Tensor), edges);
  try {
    p.check_consistent();
  } catch (const std::logic_error& err) {
    r.fail(err.what());
  }
  if (r.value<std::uint32_t>() != kEndMark) r.fail("no end mark");
  if (r.left() != 0) r.fail("bytes after the end mark");
  return c;
}

std::filesystem::path checkpoint_path(const std::filesystem::path& run_dir, long step) {
  return run_dir / "checkpoints" / fmt::format("checkpoint_{:09d}.bin", step);
}

namespace {
// The checkpoint files of a run folder, newest (highest step) first.
std::vector<std::filesystem::path> checkpoints_newest_first(const std::filesystem::path& run_dir) {
  const auto dir = run_dir / "checkpoints";
  std::vector<std::filesystem::path> found;
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec)) {
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("checkpoint_", 0) == 0 && e.path().extension() == ".bin") found.push_back(e.path());
    }
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.filename() > b.filename(); });
  if (found.empty())
    throw std::invalid_argument(fmt::format("--restart {}: no checkpoint in {}", run_dir.string(), dir.string()));
  return found;
}
}  // namespace

std::filesystem::path latest_checkpoint(const std::filesystem::path& run_dir) {
  return checkpoints_newest_first(run_dir).front();
}

RestartPoint read_latest_checkpoint(const std::filesystem::path& run_dir) {
  std::string damaged;  // why each newer checkpoint could not be used
  for (const auto& path : checkpoints_newest_first(run_dir)) {
    try {
      RestartPoint r{read_checkpoint(path), path, ""};
      if (!damaged.empty()) r.note = fmt::format("{}; continuing from the older {}", damaged, path.string());
      return r;
    } catch (const std::invalid_argument& e) {
      damaged += (damaged.empty() ? "" : "; ") + std::string(e.what());
    }
  }
  throw std::invalid_argument(fmt::format("--restart {}: no intact checkpoint: {}", run_dir.string(), damaged));
}

}  // namespace mfsoil::scenario
