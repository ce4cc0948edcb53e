// The operators of the current configuration (scenario::OperatorBuilder::current): kept while no point
// has moved (the initial state's serve the first step, the state before a failed step its retry), built
// anew, and then the same as a fresh build, once one has.
#include <gtest/gtest.h>

#include "cloud/generators.hpp"
#include "scenario/apparatus.hpp"

namespace {

using namespace mfsoil;

cloud::PointCloud cylinder() {
  cloud::CylinderSpec spec;
  spec.height = spec.diameter = 0.1;
  spec.spacing = 0.0167;
  spec.smoothing_ratio = 2.2;
  return cloud::make_cylinder(spec);
}

bool same(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
}

// The stencils' neighbours and coefficients alike, to the bit.
void expect_same_stencils(const scenario::Discretisation& a, const scenario::Discretisation& b) {
  ASSERT_EQ(a.stencils.size(), b.stencils.size());
  for (std::size_t i = 0; i < a.stencils.size(); ++i) {
    EXPECT_EQ(a.stencils[i].neighbours, b.stencils[i].neighbours) << "point " << i;
    EXPECT_TRUE(same(a.stencils[i].coefficients, b.stencils[i].coefficients)) << "point " << i;
    EXPECT_TRUE(same(a.second_derivatives[i].coefficients, b.second_derivatives[i].coefficients)) << "point " << i;
  }
  EXPECT_EQ(a.neighbours.indices, b.neighbours.indices);
}

TEST(OperatorBuilder, TheOperatorsOfAnUnmovedCloudAreKeptAndAMovedOnesBuiltAnew) {
  const scenario::WmlsSettings settings;
  scenario::OperatorBuilder builder(settings);
  cloud::PointCloud c = cylinder();
  const cloud::PointCloud at_start = c;
  const scenario::Discretisation first = builder.current(c);  // a copy: current's is valid until the next call
  cloud::PointCloud fresh_cloud = at_start;
  expect_same_stencils(first, scenario::OperatorBuilder(settings).build(fresh_cloud));

  // Unmoved (the smoothing lengths written by a build taken back as well): the same operators.
  c.smoothing_length.assign(c.size(), 0.0);
  expect_same_stencils(builder.current(c), first);
  EXPECT_EQ(c.smoothing_length, fresh_cloud.smoothing_length);

  // One interior point moved by a thousandth of the spacing: every stencil as a fresh build of the
  // moved cloud gives it, and that point's no longer the first's.
  std::size_t moved = 0;
  while (c.surfaces[moved] != 0) ++moved;
  c.position[moved] += Vector3(1.67e-5, 0, 0);
  const scenario::Discretisation& rebuilt = builder.current(c);
  fresh_cloud = c;
  expect_same_stencils(rebuilt, scenario::OperatorBuilder(settings).build(fresh_cloud));
  EXPECT_FALSE(same(rebuilt.stencils[moved].coefficients, first.stencils[moved].coefficients));
}

}  // namespace
