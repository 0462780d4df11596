// The static load as fit parameters: fixed (at 0) by default, freed here. A run-down of a rotor
// whose journal a load W presses onto its bearing dead band, fitted from a start off the truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fit_test_support.h"
#include "rubid/fit/fit.h"

namespace rubid {
namespace {

using test::Find;

TEST(StaticLoadFit, DefaultsAreFixedAndOff) {
  const FitConfig c = DefaultFitConfig();
  for (const char* name : {"W", "W_angle"}) {
    ASSERT_TRUE(c.parameters.count(name)) << name;
    EXPECT_EQ(*c.parameters.at(name).value, 0.0) << name;
    EXPECT_EQ(std::count(c.free.begin(), c.free.end(), name), 0) << name;
  }
}

TEST(StaticLoadFit, RunDownRecoversLoadAndDirection) {
  Model truth;
  truth.db = 30e-6;
  truth.W = 12.3;
  truth.W_angle = -kPi / 2 + 0.2;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1900, 1550);
  FitConfig config = test::TestConfig({"W", "W_angle"}, {"pp_x", "pp_y", "mean_x", "mean_y"});
  config.parameters["db"].value = truth.db;
  config.parameters["W"].value = 6.0;
  config.parameters["W_angle"].value = -kPi / 2;
  config.starts = 1;
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_EQ(fit.n_parameters, 2);
  EXPECT_LT(fit.rms, 1.5) << "noise-level misfit at the optimum";
  for (const char* name : {"W", "W_angle"}) {
    const ParameterEstimate& p = Find(fit, name);
    const double t = *FindParameter(truth, name);
    EXPECT_LE(p.ci_lower, t) << name << " = " << p.value << " +- " << p.std_error;
    EXPECT_GE(p.ci_upper, t) << name << " = " << p.value << " +- " << p.std_error;
  }
  EXPECT_EQ(Find(fit, "W").unit, "N");
}

}  // namespace
}  // namespace rubid
