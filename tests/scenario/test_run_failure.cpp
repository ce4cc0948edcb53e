// A run that an error stops within a step (not the step's numerical failure, which is tried again with
// half the step: an error of the step's work, as PETSc's) names that step and the strain it started
// from.
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "../sample_profile.hpp"

namespace mfsoil {
namespace {

// A scheme whose given step moves the cloud and then throws a std::runtime_error, as a solve whose PETSc
// call fails midway would (the run goes back to the state before the step, as after a failure).
class ErrorInStep : public scenario::Scheme {
 public:
  ErrorInStep(std::unique_ptr<scenario::Scheme> inner, int failing_step) : inner_(std::move(inner)), failing_(failing_step) {}
  std::string_view name() const override { return inner_->name(); }
  double step_memory(double points) const override { return inner_->step_memory(points); }
  scenario::StepReport step(cloud::PointCloud& c, const scenario::Discretisation& ops, const scenario::BoundaryConditions& bc,
                            double dt) override {
    if (++calls_ == failing_) {
      for (Vector3& x : c.position) x *= 1.5;
      throw std::runtime_error("a PETSc call failed as the test asks");
    }
    return inner_->step(c, ops, bc, dt);
  }

 private:
  std::unique_ptr<scenario::Scheme> inner_;
  int failing_;
  int calls_ = 0;
};

// The 100-point triaxial sample, steps of 5e-4, the 5th failing: the run stops at step 5 from eps1 =
// 0.002 (4 x 5e-4), after 4 accepted steps. Before, the error went past the step to the run's handler of
// output errors, which named the last accepted step ("step 4: ...").
TEST(RunFailure, AnErrorWithinAStepNamesThatStepAndTheStrainItStartedFrom) {
  const scenario::RunResult r = test_support::run_example_in_process(
      "sparc", "triaxial.toml", {{"geometry.spacing", "0.025"}, {"time.strain_increment", "5e-4"}},
      [](const scenario::Simulation&) {},
      [](std::unique_ptr<scenario::Scheme> inner) { return std::make_unique<ErrorInStep>(std::move(inner), 5); });
  ASSERT_EQ(r.status, scenario::RunStatus::failed) << r.message;
  EXPECT_EQ(r.message.rfind("step 5 (from eps1 = 0.002): a PETSc call failed as the test asks;", 0), 0u) << r.message;
  EXPECT_NE(r.message.find("curves up to step 4 in"), std::string::npos) << r.message;
  EXPECT_EQ(r.steps, 4);
}

}  // namespace
}  // namespace mfsoil
