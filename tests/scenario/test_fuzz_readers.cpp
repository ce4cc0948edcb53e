// A seeded random-mutation fuzz of the two readers of untrusted files: the config reader (io::Config and
// the scenario on top of it, with --set overrides) and the checkpoint reader. Every mutated input must
// give a clean error (std::invalid_argument, which ConfigError and MaterialError are) or a valid result:
// never a crash, a hang, another exception or a large allocation. The iteration counts bound the time
// (a few seconds); the seeds are fixed, so a failure repeats.
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "checkpoint_sample.hpp"
#include "io/config.hpp"
#include "scenario/resources.hpp"
#include "scenario/scenario.hpp"
#include "material/material.hpp"
#include "sparc/sparc.hpp"

namespace mfsoil::scenario {
namespace {

// AddressSanitizer keeps freed memory in its quarantine (256 MB by default) instead of reusing it at
// once, so under it the resident memory grows by up to that much more without anything leaking
// (measured: 297 and 192 MB for the two readers' loops).
#ifdef MFSOIL_SANITIZE
constexpr std::size_t kQuarantine = std::size_t(256) << 20;
#else
constexpr std::size_t kQuarantine = 0;
#endif

// The mutants per reader: MFSOIL_FUZZ_ITERATIONS, for a longer search by hand, or the bounded default.
int iterations(int fallback) {
  const char* env = std::getenv("MFSOIL_FUZZ_ITERATIONS");
  return env ? std::atoi(env) : fallback;
}

// Mutations that a damaged or hand-edited file shows: flipped bits, bytes replaced, inserted, deleted
// or repeated, the file cut short, and numbers replaced by extreme ones.
class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng_() % n); }

  std::string mutate(std::string s, bool text) {
    for (std::size_t k = 0, n = 1 + below(4); k < n; ++k) {
      const std::size_t at = below(s.size() + 1);
      switch (below(text ? 8 : 6)) {
        case 0:
          if (at < s.size()) s[at] = static_cast<char>(s[at] ^ (1 << below(8)));
          break;
        case 1:
          if (at < s.size()) s[at] = static_cast<char>(below(256));
          break;
        case 2: s.insert(at, 1 + below(8), static_cast<char>(below(256))); break;
        case 3: s.erase(at, below(16)); break;
        case 4: s.insert(at, s.substr(below(s.size()), below(64))); break;
        case 5: s.resize(below(s.size() + 1)); break;
        case 6: {  // a number, or a piece of TOML syntax
          static const char* kPieces[] = {"1e308", "-1e308", "nan", "inf", "-inf", "0", "-0", "1e-320", "99999999999999999999",
                                          "[", "]", "[[", "]]", "=", "\"", "\n", "{", "}", ".", ",", "#", "'''",
                                          "[[loading.phase]]\neps1 = 0.1\n", "[sparc]\nlinear_solver = \"gmres-amg\"\n"};
          s.insert(at, kPieces[below(std::size(kPieces))]);
          break;
        }
        default: {  // a number in the file replaced by an extreme one
          const std::size_t digit = s.find_first_of("0123456789", at);
          if (digit == std::string::npos) break;
          const std::size_t end = s.find_first_not_of("0123456789.e-+", digit);
          static const char* kNumbers[] = {"1e308", "0", "-1", "1e-300", "4e9", "0.5", "2.5", "1e6", "nan"};
          s.replace(digit, (end == std::string::npos ? s.size() : end) - digit, kNumbers[below(std::size(kNumbers))]);
        }
      }
    }
    return s;
  }

 private:
  std::mt19937_64 rng_;
};

std::string file_text(const std::string& relative) {
  std::ifstream in(std::string(MFSOIL_SOURCE_DIR) + "/" + relative);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t peak_rss() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::size_t>(u.ru_maxrss) * 1024;
}

// One config text through everything that reads a scenario before a run: parse, overrides, the scenario
// and its checks, the resource estimate (which runs the element test of the program).
void read_config(const std::string& text, Mutator& m, int& accepted) {
  io::Config cfg = io::Config::parse(text, "fuzz.toml");
  if (m.below(4) == 0) cfg.set("geometry.spacing", m.mutate("0.02", true));
  const Scenario s = read_scenario(cfg);
  cfg.check_all_keys_used();
  // The estimate's scheme: SPARC with the default [solver] (the estimate, not the scheme, is fuzzed here).
  static const auto material = make_material("hostun");
  static const sparc::Sparc scheme(*material);
  check_resources(s, estimate_resources(s, scheme), {1e15, 1e15}, true);
  ++accepted;
}

TEST(Fuzz, ConfigReaderGivesACleanErrorOrAScenario) {
  const std::string seeds[] = {file_text("examples/oedometer.toml"), file_text("examples/triaxial.toml"),
                               file_text("examples/element-tests.toml"), test::kSampleConfig};
  Mutator m(20261216);
  int accepted = 0, refused = 0;
  const std::size_t before = peak_rss();
  const int n = iterations(6000);
  for (int k = 0; k < n; ++k) {
    const std::string text = m.mutate(seeds[k % std::size(seeds)], true);
    try {
      read_config(text, m, accepted);
    } catch (const std::invalid_argument& e) {
      ++refused;
      const std::string why = e.what();
      ASSERT_EQ(why.find('\n'), std::string::npos) << "mutant " << k << " not one line: " << why << "\n--- input ---\n" << text;
    } catch (const std::exception& e) {
      FAIL() << "mutant " << k << " gave " << typeid(e).name() << ": " << e.what() << "\n--- input ---\n" << text;
    }
  }
  std::printf("config mutants: %d accepted, %d refused\n", accepted, refused);
  // The mutations also make valid scenarios, whose reading is checked too.
  EXPECT_GT(accepted, n / 30);
  EXPECT_GT(refused, n / 3);
  EXPECT_LT(peak_rss() - before, (std::size_t(256) << 20) + kQuarantine);
}

TEST(Fuzz, CheckpointReaderGivesACleanErrorOrACheckpoint) {
  const auto dir = test::scratch_dir("fuzz-checkpoint");
  write_checkpoint(dir / "good.bin", test::sample_checkpoint());
  const std::string good = test::bytes_of(dir / "good.bin");
  Mutator m(16122026);
  int accepted = 0, refused = 0;
  const std::size_t before = peak_rss();
  const int n = iterations(1000);
  for (int k = 0; k < n; ++k) {
    std::string bytes = m.mutate(good, false);
    // A length-sized field set to a random 64-bit value: the forged lengths of a hand-made file.
    if (m.below(2) == 0 && bytes.size() > 16) {
      const std::uint64_t v = m.below(4) == 0 ? (1ull << m.below(64)) - m.below(3) : m.below(1ull << 40);
      std::memcpy(bytes.data() + 8 + m.below(bytes.size() - 16), &v, sizeof v);
    }
    // Half of the mutants pass the checksum, so that what lies behind it is fuzzed as well.
    if (k % 2 == 0 && bytes.size() >= 4) bytes = test::with_checksum(bytes);
    test::write_bytes(dir / "mutant.bin", bytes);
    try {
      const Checkpoint c = read_checkpoint(dir / "mutant.bin");
      c.cloud.check_consistent();
      ++accepted;
    } catch (const std::invalid_argument& e) {
      ++refused;
      ASSERT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      FAIL() << "mutant " << k << " gave " << typeid(e).name() << ": " << e.what();
    }
  }
  std::printf("checkpoint mutants: %d accepted, %d refused\n", accepted, refused);
  EXPECT_GT(refused, n * 8 / 10);
  EXPECT_LT(peak_rss() - before, (std::size_t(64) << 20) + kQuarantine);
}

}  // namespace
}  // namespace mfsoil::scenario
