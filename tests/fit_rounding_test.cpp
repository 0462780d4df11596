// Stable under rounding: perturbations far below what a rig can measure — 1e-12 relative on
// the clearance, on the keyphasor marks, on the measured features — move no estimate by more
// than a tenth of its standard error. A fit whose outcome depends on the last bit
// of its input cannot be trusted to the interval it reports.
#include <gtest/gtest.h>

#include <cmath>

#include "fit_test_support.h"
#include "rubid/fit/fit.h"

namespace rubid {
namespace {

LawFit FitOnce(const FitSweep& sweep) {
  FitConfig config = test::RunDownConfig();
  config.uncertainty.profile.clear();
  LawFit fit;
  std::string why;
  EXPECT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &fit, &why)) << why;
  EXPECT_TRUE(fit.ok) << fit.message;
  return fit;
}

void ExpectWithinTenthOfStdError(const LawFit& a, const LawFit& b, const std::string& what) {
  ASSERT_EQ(a.parameters.size(), b.parameters.size());
  for (size_t i = 0; i < a.parameters.size(); ++i) {
    const ParameterEstimate& p = a.parameters[i];
    if (!p.free) continue;
    ASSERT_GT(p.std_error, 0) << p.name;
    EXPECT_LE(std::fabs(p.value - b.parameters[i].value), 0.1 * p.std_error)
        << what << ": " << p.name << " " << p.value << " vs " << b.parameters[i].value
        << " (standard error " << p.std_error << ")";
  }
}

class FitRounding : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Model truth;
    truth.beta = 0.4;
    sweep_ = new FitSweep(test::SynthesizeBetween(truth, 1900, 1550));
    base_ = new LawFit(FitOnce(*sweep_));
  }
  static void TearDownTestSuite() {
    delete sweep_;
    delete base_;
  }
  static FitSweep* sweep_;
  static LawFit* base_;
};
FitSweep* FitRounding::sweep_ = nullptr;
LawFit* FitRounding::base_ = nullptr;

TEST_F(FitRounding, ClearanceOneInATrillion) {
  FitSweep s = *sweep_;
  s.clearance_m *= 1.0 + 1e-12;
  ExpectWithinTenthOfStdError(*base_, FitOnce(s), "d x (1 + 1e-12)");
}

TEST_F(FitRounding, MarksOneInATrillion) {
  FitSweep s = *sweep_;
  for (double& t : s.rev_start_s) t = t * (1.0 + 1e-12) + 1e-13;
  ExpectWithinTenthOfStdError(*base_, FitOnce(s), "marks x (1 + 1e-12)");
}

TEST_F(FitRounding, MeasuredFeaturesOneInATrillion) {
  FitSweep s = *sweep_;
  for (Features& f : s.measured) {
    f.pp_x *= 1.0 + 1e-12;
    f.pp_y *= 1.0 - 1e-12;
    f.phase_1x_x += 1e-10;
  }
  ExpectWithinTenthOfStdError(*base_, FitOnce(s), "features x (1 +- 1e-12)");
}

}  // namespace
}  // namespace rubid
