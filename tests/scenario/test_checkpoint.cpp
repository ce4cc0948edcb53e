// Checkpoints: read back exactly, every damage found by the checksum, lengths checked before anything
// is allocated, and a restart that falls back on the older checkpoint when the newest is damaged.
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <cstring>

#include "checkpoint_sample.hpp"

namespace mfsoil::scenario {
namespace {

using test::bytes_of;
using test::sample_checkpoint;
using test::with_checksum;
using test::write_bytes;

std::string refusal(const std::filesystem::path& p) {
  try {
    read_checkpoint(p);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(Checkpoint, ReadsBackBitForBit) {
  const auto dir = test::scratch_dir("ckpt-round");
  const Checkpoint c = sample_checkpoint();
  write_checkpoint(dir / "a.bin", c);
  const Checkpoint back = read_checkpoint(dir / "a.bin");
  write_checkpoint(dir / "b.bin", back);
  EXPECT_EQ(bytes_of(dir / "a.bin"), bytes_of(dir / "b.bin"));
  EXPECT_EQ(back.input.overrides, c.input.overrides);
  EXPECT_EQ(back.state.rows, c.state.rows);
  EXPECT_EQ(back.cloud.tensor_fields.at("stretching")[5], Tensor::Identity());
  EXPECT_EQ(back.cloud.stress_points.ends, c.cloud.stress_points.ends);
  EXPECT_EQ(back.cloud.stress_points.void_ratio, c.cloud.stress_points.void_ratio);
  EXPECT_EQ(back.cloud.stress_points.stress[1], c.cloud.stress_points.stress[1]);
  EXPECT_EQ(back.cloud.stress_points.scalar_fields.at("bonding"), c.cloud.stress_points.scalar_fields.at("bonding"));
  EXPECT_EQ(back.cloud.stress_points.tensor_fields.at("intergranular_strain")[1], 1e-4 * Tensor::Identity());
}

// An edge whose end is not a point of the cloud (a forged file that passes the checksum) is refused.
TEST(Checkpoint, AStressPointBeyondTheCloudIsRefused) {
  const auto dir = test::scratch_dir("ckpt-edges");
  Checkpoint c = sample_checkpoint();
  c.cloud.stress_points.ends[1] = {0, static_cast<int>(c.cloud.size())};
  EXPECT_THROW(write_checkpoint(dir / "a.bin", c), std::logic_error);
  c.cloud.stress_points.ends[1] = {0, 5};
  write_checkpoint(dir / "a.bin", c);
  std::string bytes = bytes_of(dir / "a.bin");
  // The second edge's second end: the ends array follows its own and the edge count's lengths.
  const std::string ends(reinterpret_cast<const char*>(c.cloud.stress_points.ends.data()), 4 * sizeof(int));
  const auto at = bytes.rfind(ends);
  ASSERT_NE(at, std::string::npos);
  const int beyond = static_cast<int>(c.cloud.size());
  bytes.replace(at + 3 * sizeof(int), sizeof(int), reinterpret_cast<const char*>(&beyond), sizeof(int));
  write_bytes(dir / "b.bin", with_checksum(bytes));
  EXPECT_NE(refusal(dir / "b.bin").find("edge 1 joins points 0 and"), std::string::npos) << refusal(dir / "b.bin");
}

TEST(Checkpoint, CRC32IsTheStandardOne) {
  EXPECT_EQ(crc32("123456789"), 0xCBF43926u);  // the check value of CRC-32/ISO-HDLC
  EXPECT_EQ(crc32("6789", crc32("12345")), 0xCBF43926u);
  EXPECT_EQ(crc32(""), 0u);
}

// A flipped bit at every 61st byte (the bit cycling through all eight positions) and truncations are refused.
TEST(Checkpoint, EveryBitFlipAndTruncationIsFound) {
  const auto dir = test::scratch_dir("ckpt-flip");
  write_checkpoint(dir / "good.bin", sample_checkpoint());
  const std::string good = bytes_of(dir / "good.bin");
  int flips = 0;
  for (std::size_t at = 0; at < good.size(); at += 61) {
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ (1 << (at % 8)));
    write_bytes(dir / "bad.bin", bad);
    const std::string why = refusal(dir / "bad.bin");
    ASSERT_NE(why, "accepted") << "a flip at byte " << at << " of " << good.size() << " went unnoticed";
    if (at >= 12) {  // past magic and version: the checksum tells
      EXPECT_NE(why.find("damaged (checksum"), std::string::npos) << at << ": " << why;
    }
    ++flips;
  }
  EXPECT_GT(flips, 700);
  for (std::size_t keep : {std::size_t(0), std::size_t(5), std::size_t(100), good.size() / 2, good.size() - 1}) {
    write_bytes(dir / "short.bin", good.substr(0, keep));
    EXPECT_NE(refusal(dir / "short.bin"), "accepted") << keep;
  }
}

// The RSS high-water mark of this process, bytes.
std::size_t peak_rss() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::size_t>(u.ru_maxrss) * 1024;
}

// A length field forged to just under the old limits (1 GiB of text, 2^34 points), with a valid
// checksum: refused before anything is allocated for it.
TEST(Checkpoint, AForgedLengthIsRefusedBeforeAllocating) {
  const auto dir = test::scratch_dir("ckpt-forged");
  write_checkpoint(dir / "good.bin", sample_checkpoint());
  const std::string good = bytes_of(dir / "good.bin");
  const auto forge = [&](std::size_t at, std::uint64_t value) {
    std::string bad = good;
    bad.replace(at, 8, reinterpret_cast<const char*>(&value), 8);
    write_bytes(dir / "forged.bin", with_checksum(bad));
    return refusal(dir / "forged.bin");
  };
  const std::size_t before = peak_rss();
  // Offset 16: the length of the config file name, the first length field after magic, version, order.
  std::string why = forge(16, (1ull << 30) - 1);
  EXPECT_NE(why.find("a length field says 1073741823, more than the file holds"), std::string::npos) << why;
  // The point count: after the config, the overrides, the run state, the rows and the field list.
  const Checkpoint c = sample_checkpoint();
  std::size_t at = 16 + 8 + c.input.config_name.size() + 8 + c.input.config_text.size() + 8;
  for (const auto& [k, v] : c.input.overrides) at += 16 + k.size() + v.size();
  at += 8 + 8 + 4 + 8 + 8 + 8 + 4 * 8;                                    // step .. plate_area_scale
  at += 16 + c.state.rows.size() * c.state.rows[0].size() * sizeof(double);  // rows
  at += 8;
  for (const auto& e : c.state.fields) at += 8 + 8 + e.file.size();
  std::uint64_t points = 0;
  std::memcpy(&points, good.data() + at, 8);
  ASSERT_EQ(points, c.cloud.size()) << "the offset of the point count is off";
  why = forge(at, (1ull << 34) - 1);
  EXPECT_NE(why.find("more than the file holds"), std::string::npos) << why;
  EXPECT_LT(peak_rss() - before, std::size_t(64) << 20) << "the reader allocated for a forged length";
}

TEST(Checkpoint, RestartUsesTheOlderCheckpointWhenTheNewestIsDamaged) {
  const auto dir = test::scratch_dir("ckpt-fallback");
  Checkpoint c = sample_checkpoint();
  write_checkpoint(checkpoint_path(dir, 3), c);
  c.state.step = 5;
  write_checkpoint(checkpoint_path(dir, 5), c);
  EXPECT_EQ(read_latest_checkpoint(dir).path, checkpoint_path(dir, 5));
  EXPECT_TRUE(read_latest_checkpoint(dir).note.empty());

  std::string newest = bytes_of(checkpoint_path(dir, 5));
  write_bytes(checkpoint_path(dir, 5), newest.substr(0, newest.size() - 40));  // a write cut short
  const RestartPoint r = read_latest_checkpoint(dir);
  EXPECT_EQ(r.path, checkpoint_path(dir, 3));
  EXPECT_EQ(r.checkpoint.state.step, 3);
  EXPECT_NE(r.note.find(checkpoint_path(dir, 5).string() + ": damaged"), std::string::npos) << r.note;
  EXPECT_NE(r.note.find("continuing from the older " + checkpoint_path(dir, 3).string()), std::string::npos) << r.note;

  std::filesystem::remove(checkpoint_path(dir, 3));  // the damaged one alone: nothing to continue from
  try {
    read_latest_checkpoint(dir);
    ADD_FAILURE() << "a damaged sole checkpoint was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no intact checkpoint: checkpoint " + checkpoint_path(dir, 5).string()),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace mfsoil::scenario
