#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <numeric>
#include <random>
#include <stdexcept>

#include "cloud/point_cloud.hpp"

namespace mfsoil::cloud {
namespace {

// A cloud whose every field holds a value that identifies its point, so a permutation can be traced.
PointCloud labelled_cloud(std::size_t n) {
  PointCloud c;
  c.resize(n);
  auto& pressure = c.add_scalar_field("pressure");
  auto& previous = c.add_vector_field("previous_velocity");
  auto& rate = c.add_tensor_field("stretching");
  for (std::size_t i = 0; i < n; ++i) {
    const double v = static_cast<double>(i);
    c.position[i] = Vector3(v, 0, 0);
    c.velocity[i] = Vector3(0, v, 0);
    c.stress[i] = v * Tensor::Identity();
    c.void_ratio[i] = v + 0.1;
    c.density[i] = v + 0.2;
    c.smoothing_length[i] = v + 0.3;
    c.tag[i] = static_cast<BoundaryTag>(i % kTagCount);
    c.surfaces[i] = static_cast<std::uint8_t>(i);
    c.normal[i] = Vector3(0, 0, v);
    c.tangent_a[i] = Vector3(v, v, 0);
    c.tangent_b[i] = Vector3(0, v, v);
    c.secondary_normal[i] = Vector3(v, 0, v);
    pressure[i] = v + 0.4;
    previous[i] = Vector3(v, v, v);
    rate[i] = v * Tensor::Ones();
  }
  return c;
}

void expect_point_is(const PointCloud& c, std::size_t i, std::size_t old) {
  const double v = static_cast<double>(old);
  EXPECT_EQ(c.position[i], Vector3(v, 0, 0));
  EXPECT_EQ(c.velocity[i], Vector3(0, v, 0));
  EXPECT_EQ(c.stress[i], Tensor(v * Tensor::Identity()));
  EXPECT_EQ(c.void_ratio[i], v + 0.1);
  EXPECT_EQ(c.density[i], v + 0.2);
  EXPECT_EQ(c.smoothing_length[i], v + 0.3);
  EXPECT_EQ(c.tag[i], static_cast<BoundaryTag>(old % kTagCount));
  EXPECT_EQ(c.surfaces[i], static_cast<std::uint8_t>(old));
  EXPECT_EQ(c.normal[i], Vector3(0, 0, v));
  EXPECT_EQ(c.tangent_a[i], Vector3(v, v, 0));
  EXPECT_EQ(c.tangent_b[i], Vector3(0, v, v));
  EXPECT_EQ(c.secondary_normal[i], Vector3(v, 0, v));
  EXPECT_EQ(c.scalar_fields.at("pressure")[i], v + 0.4);
  EXPECT_EQ(c.vector_fields.at("previous_velocity")[i], Vector3(v, v, v));
  EXPECT_EQ(c.tensor_fields.at("stretching")[i], Tensor(v * Tensor::Ones()));
}

TEST(PointCloud, ResizeGivesZeroInteriorPointsInEveryField) {
  PointCloud c;
  c.add_scalar_field("pressure");
  c.resize(7);
  EXPECT_EQ(c.size(), 7u);
  EXPECT_NO_THROW(c.check_consistent());
  EXPECT_EQ(c.scalar_fields.at("pressure").size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(c.tag[i], BoundaryTag::interior);
    EXPECT_EQ(c.surfaces[i], 0);
    EXPECT_EQ(c.stress[i], Tensor(Tensor::Zero()));
    EXPECT_EQ(c.normal[i], Vector3(Vector3::Zero()));
  }
}

TEST(PointCloud, PermuteMovesEveryFieldOfAPointTogether) {
  PointCloud c = labelled_cloud(10);
  std::vector<std::size_t> order(10);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(3));
  c.permute(order);
  for (std::size_t i = 0; i < 10; ++i) expect_point_is(c, i, order[i]);
}

// Each edge's state is labelled by its ends' original numbers (100 a + b), so that renumbering is traced.
void add_labelled_edges(PointCloud& c, const std::vector<std::array<int, 2>>& ends) {
  StressPointFields& e = c.stress_points;
  e.ends = ends;
  for (const auto& [a, b] : ends) {
    e.stress.push_back((100.0 * a + b) * Tensor::Identity());
    e.void_ratio.push_back(100.0 * a + b);
    e.scalar_fields["bonding"].push_back(100.0 * a + b);
  }
}

TEST(PointCloud, RenumberingThePointsCarriesTheStressPointsAlongAndDropsThoseOfPointsRemoved) {
  PointCloud c = labelled_cloud(6);
  add_labelled_edges(c, {{0, 1}, {0, 4}, {1, 2}, {2, 5}, {3, 4}});
  c.permute({5, 4, 3, 2, 1, 0});  // new i = old 5 - i: every edge's ends swap and the order is reversed
  c.check_consistent();
  const std::vector<std::array<int, 2>> reversed{{0, 3}, {1, 2}, {1, 5}, {3, 4}, {4, 5}};
  EXPECT_EQ(c.stress_points.ends, reversed);
  EXPECT_EQ(c.stress_points.void_ratio, (std::vector<double>{205, 304, 4, 102, 1}));
  EXPECT_EQ(c.stress_points.scalar_fields.at("bonding")[2], 4.0);
  EXPECT_EQ(c.stress_points.stress[0], 205.0 * Tensor::Identity());
  c.select({4, 0, 3, 2});  // keeps old 1, 5, 2, 3 (in the first numbering): edges (1, 2) and (2, 5)
  c.check_consistent();
  EXPECT_EQ(c.stress_points.ends, (std::vector<std::array<int, 2>>{{0, 2}, {1, 2}}));
  EXPECT_EQ(c.stress_points.void_ratio, (std::vector<double>{102, 205}));
  c.resize(2);  // drops point 2, and with it both edges
  c.check_consistent();
  EXPECT_EQ(c.stress_points.size(), 0u);
}

TEST(PointCloud, PermuteRejectsWhatIsNotAPermutation) {
  PointCloud c = labelled_cloud(3);
  EXPECT_THROW(c.permute({0, 1}), std::invalid_argument);
  EXPECT_THROW(c.permute({0, 1, 1}), std::invalid_argument);
  EXPECT_THROW(c.permute({0, 1, 3}), std::invalid_argument);
  expect_point_is(c, 2, 2);  // left untouched by the refused permutations
}

TEST(PointCloud, ExtraFieldNamesMustBeNewAndPlain) {
  PointCloud c;
  c.resize(4);
  EXPECT_THROW(c.add_scalar_field("stress"), std::invalid_argument);
  EXPECT_THROW(c.add_scalar_field("bad name"), std::invalid_argument);
  EXPECT_THROW(c.add_vector_field(""), std::invalid_argument);
  auto& p = c.add_scalar_field("pressure");
  EXPECT_EQ(p.size(), 4u);
  p[2] = 5.0;
  EXPECT_EQ(c.add_scalar_field("pressure")[2], 5.0);  // the existing field, not a new one
  EXPECT_THROW(c.add_tensor_field("pressure"), std::invalid_argument);
}

TEST(PointCloud, ConsistencyCheckNamesTheShortField) {
  PointCloud c;
  c.resize(4);
  c.density.pop_back();
  try {
    c.check_consistent();
    FAIL() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("density"), std::string::npos) << e.what();
  }
}

// Orthonormality to round-off: each of the few operations adds an error of order 1e-16.
TEST(PointCloud, TangentPairIsOrthonormalAndRightHanded) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  std::vector<Vector3> normals = {Vector3::UnitX(), -Vector3::UnitX(), Vector3::UnitY(), -Vector3::UnitZ()};
  for (int i = 0; i < 100; ++i) normals.push_back(Vector3(g(rng), g(rng), g(rng)).normalized());
  for (const Vector3& n : normals) {
    const auto [a, b] = tangent_pair(n);
    EXPECT_NEAR(a.norm(), 1.0, 1e-14);
    EXPECT_NEAR(b.norm(), 1.0, 1e-14);
    EXPECT_NEAR(a.dot(n), 0.0, 1e-14);
    EXPECT_NEAR(b.dot(n), 0.0, 1e-14);
    EXPECT_NEAR(a.dot(b), 0.0, 1e-14);
    EXPECT_LT((a.cross(b) - n).norm(), 1e-14);
  }
}

TEST(PointCloud, TangentPairOnTheMembraneIsAxialAndCircumferential) {
  // Radial normals all round the axis: a must stay e1 (no sign flips), b the circumferential direction.
  for (int k = 0; k < 64; ++k) {
    const double t = 2 * 3.141592653589793 * k / 64;
    const Vector3 n(0, std::cos(t), std::sin(t));
    const auto [a, b] = tangent_pair(n);
    EXPECT_EQ(a, Vector3(Vector3::UnitX()));
    EXPECT_LT((b - Vector3(0, std::sin(t), -std::cos(t))).norm(), 1e-15);
  }
}

// Reference Morton key by interleaving bit by bit (x in bit 0, y in bit 1, z in bit 2).
std::uint64_t reference_key(int x, int y, int z) {
  std::uint64_t key = 0;
  for (int bit = 0; bit < 21; ++bit) {
    key |= static_cast<std::uint64_t>((x >> bit) & 1) << (3 * bit);
    key |= static_cast<std::uint64_t>((y >> bit) & 1) << (3 * bit + 1);
    key |= static_cast<std::uint64_t>((z >> bit) & 1) << (3 * bit + 2);
  }
  return key;
}

TEST(PointCloud, MortonOrderSortsByInterleavedCellBits) {
  // Cell centres of a 9 x 5 x 6 grid (not powers of two, so high bits matter), shuffled, and the origin
  // so that the grid starts at 0 (cells are counted from the lowest corner of the cloud).
  std::vector<Vector3> p = {Vector3::Zero()};
  std::vector<std::uint64_t> key;
  for (int x = 0; x < 9; ++x)
    for (int y = 0; y < 5; ++y)
      for (int z = 0; z < 6; ++z) p.push_back(Vector3(x + 0.5, y + 0.5, z + 0.5) * 0.01);
  std::shuffle(p.begin(), p.end(), std::mt19937(7));
  for (const Vector3& q : p) key.push_back(reference_key(int(q(0) / 0.01), int(q(1) / 0.01), int(q(2) / 0.01)));
  const std::vector<std::size_t> order = morton_order(p, 0.01);
  ASSERT_EQ(order.size(), p.size());
  for (std::size_t i = 1; i < order.size(); ++i) EXPECT_LE(key[order[i - 1]], key[order[i]]) << i;
}

TEST(PointCloud, SortForLocalityKeepsEachPointsStateWithIt) {
  PointCloud c = labelled_cloud(50);
  for (std::size_t i = 0; i < 50; ++i) c.position[i] = Vector3(double((i * 37) % 50), double(i % 7), 0.0);
  const PointCloud before = c;
  sort_for_locality(c, 1.0);
  for (std::size_t i = 0; i < 50; ++i) {
    const auto old = static_cast<std::size_t>(c.void_ratio[i] - 0.1 + 0.5);
    EXPECT_EQ(c.position[i], before.position[old]);
    EXPECT_EQ(c.stress[i], before.stress[old]);
  }
  EXPECT_THROW(sort_for_locality(c, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace mfsoil::cloud
