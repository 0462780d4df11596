// Parameters the features cannot determine are flagged by name with the reason instead of being
// given a standard error: beta from pk-pk (the orbit's time shift), nu from pk-pk (the paper).
#include <gtest/gtest.h>

#include "fit_test_support.h"
#include "rubid/fit/fit.h"

namespace rubid {
namespace {

using test::Find;

// A record at one constant speed: shifting the unbalance angle only shifts the motion in time,
// so pk-pk cannot see beta; the 1X phase can.
FitSweep ConstantSpeed(const Model& truth, double rpm, int revs) {
  test::SynthSpec spec;
  spec.rpm0 = rpm;
  spec.rpm1 = rpm + 1e-9;  // a ramp of (almost) nothing: Synthesize needs two speeds
  spec.rate_rpm_per_s = 1e-9 / (revs * 60.0 / rpm);
  spec.bin_rpm = 20;
  return test::Synthesize(truth, spec);
}

TEST(FitIdentifiability, BetaAtConstantSpeedIsNotDeterminedByPkPk) {
  Model truth;
  truth.beta = 0.5;
  const FitSweep sweep = ConstantSpeed(truth, 1900, 60);
  ASSERT_EQ(sweep.bins.size(), 1u);
  FitConfig config = test::TestConfig({"e", "beta"});  // pp_x, pp_y only
  config.starts = 1;
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  const ParameterEstimate& e = Find(fit, "e");
  const ParameterEstimate& beta = Find(fit, "beta");
  EXPECT_TRUE(e.identifiable) << e.reason;
  EXPECT_FALSE(beta.identifiable);
  EXPECT_LT(beta.std_error, 0.0) << "no number for a parameter the data cannot pin down";
  EXPECT_NE(beta.reason.find("add phase_1x_x / phase_1x_y"), std::string::npos) << beta.reason;

  config = test::TestConfig({"e", "beta"}, {"pp_x", "pp_y", "phase_1x_x", "phase_1x_y"});
  config.starts = 1;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &fit, &why)) << why;
  const ParameterEstimate& beta2 = Find(fit, "beta");
  EXPECT_TRUE(beta2.identifiable) << beta2.reason;
  EXPECT_NEAR(beta2.value, 0.5, 3 * beta2.std_error);
}

// No impact in the record (0.5 mm, e = 10 um): the restitution has no effect at all.
TEST(FitIdentifiability, RestitutionWithoutImpactsIsFlaggedWithTheReason) {
  Model truth;
  truth.law = ContactLaw::kRebound;
  truth.e = 10e-6;
  truth.d = 0.5e-3;
  test::SynthSpec spec;
  spec.rpm0 = 1800;
  spec.rpm1 = 1500;
  const FitSweep sweep = test::Synthesize(truth, spec);
  FitConfig config = test::TestConfig({"e", "nu"});
  config.laws = {ContactLaw::kRebound};
  config.starts = 1;
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kRebound, {sweep}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_TRUE(Find(fit, "e").identifiable);
  const ParameterEstimate& nu = Find(fit, "nu");
  EXPECT_FALSE(nu.identifiable);
  EXPECT_LT(nu.std_error, 0.0);
  EXPECT_NE(nu.reason.find("null space"), std::string::npos) << nu.reason;
  EXPECT_NE(nu.reason.find("pk-pk alone cannot pin down the restitution"), std::string::npos) << nu.reason;
  ASSERT_EQ(fit.singular_values.size(), 2u);
  EXPECT_LT(fit.singular_values[1], 1e-5 * fit.singular_values[0]);
}

// Where impacts shape the response (0.1 mm, nu = 0.3) pk-pk does determine nu here: the flag is
// about these data, not about the law.
TEST(FitIdentifiability, RestitutionIsRecoveredWhenImpactsShapePkPk) {
  Model truth;
  truth.law = ContactLaw::kRebound;
  truth.nu = 0.3;
  test::SynthSpec spec;
  spec.rpm0 = 1900;
  spec.rpm1 = 1550;
  const FitSweep sweep = test::Synthesize(truth, spec);
  FitConfig config = test::TestConfig({"e", "nu"});
  config.laws = {ContactLaw::kRebound};
  config.parameters["nu"].value = 0.5;
  config.starts = 1;
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kRebound, {sweep}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  const ParameterEstimate& nu = Find(fit, "nu");
  ASSERT_TRUE(nu.identifiable) << nu.reason;
  EXPECT_LE(nu.ci_lower, 0.3);
  EXPECT_GE(nu.ci_upper, 0.3);
  EXPECT_LT(nu.ci_upper - nu.ci_lower, 0.1);
}

}  // namespace
}  // namespace rubid
