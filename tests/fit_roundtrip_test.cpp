// Round trips: data simulated with known parameters plus Gaussian probe noise, fitted from other
// start values. Each identifiable parameter must come back inside its 95 % interval, and the
// intervals must be narrow enough to be useful.
#include <gtest/gtest.h>

#include <cmath>

#include "fit_test_support.h"
#include "rubid/fit/fit.h"

namespace rubid {
namespace {

using test::Find;

void ExpectRecovered(const LawFit& fit, const std::string& name, double truth) {
  const ParameterEstimate& p = Find(fit, name);
  ASSERT_TRUE(p.free) << name;
  EXPECT_TRUE(p.identifiable) << name << ": " << p.reason;
  EXPECT_LE(p.ci_lower, truth) << name << " = " << p.value << " +- " << p.std_error;
  EXPECT_GE(p.ci_upper, truth) << name << " = " << p.value << " +- " << p.std_error;
}

// Half-width of the 95 % interval relative to the value (absolute for beta, mu: in their unit).
double RelativeHalfWidth(const LawFit& fit, const std::string& name) {
  const ParameterEstimate& p = Find(fit, name);
  return 0.5 * (p.ci_upper - p.ci_lower) / std::abs(p.value);
}
double HalfWidth(const LawFit& fit, const std::string& name) {
  const ParameterEstimate& p = Find(fit, name);
  return 0.5 * (p.ci_upper - p.ci_lower);
}

// A run-down from 1900 to 1550 rpm at 0.1 mm: from the low branch up through the critical speed,
// rubbing from about 1750 rpm down. pk-pk in x and y and the 1X phases; 1 um probe noise on
// every sample (sigma from it, floors 0.5 um and 1 deg).
TEST(FitRoundTrip, PiecewiseRunDownRecoversEBetaKcMu) {
  Model truth;
  truth.beta = 0.4;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1900, 1550);
  const FitConfig config = test::RunDownConfig();
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  ASSERT_EQ(fit.starts.size(), 2u);
  EXPECT_EQ(fit.n_parameters, 4);
  EXPECT_EQ(fit.n_residuals, static_cast<int>(sweep.bins.size()) * 4);
  EXPECT_LT(fit.rms, 1.5) << "noise-level misfit at the optimum";
  ExpectRecovered(fit, "e", truth.e);
  ExpectRecovered(fit, "beta", truth.beta);
  ExpectRecovered(fit, "Kc", truth.Kc);
  ExpectRecovered(fit, "mu", truth.mu);
  // Useful intervals (95 % half-widths measured: e 0.07 %, beta 0.44 deg, Kc 22 %, mu 0.008):
  // e to 0.5 %, beta to 1 deg, Kc to 35 %, mu to +-0.015.
  EXPECT_LT(RelativeHalfWidth(fit, "e"), 0.005);
  EXPECT_LT(HalfWidth(fit, "beta"), 1.0 * kPi / 180);
  EXPECT_LT(RelativeHalfWidth(fit, "Kc"), 0.35);
  EXPECT_LT(HalfWidth(fit, "mu"), 0.015);
  ASSERT_EQ(fit.correlation.size(), 4u);
  EXPECT_NEAR(fit.correlation[0][0], 1.0, 1e-12);
  ASSERT_EQ(fit.singular_values.size(), 4u);
  EXPECT_GT(fit.singular_values.back(), 0.0);
  ASSERT_EQ(fit.sweeps.size(), 1u);
  EXPECT_EQ(fit.sweeps[0].fitted.size(), sweep.bins.size());
  EXPECT_GT(fit.timing.jacobian_evaluations, 0);
}

// Two clearances fitted together (the paper's 0.1 mm and 0.5 mm): one e, beta, db, Kc, mu for
// both sweeps, each simulated at its own clearance.
TEST(FitRoundTrip, TwoClearancesShareTheParameters) {
  Model truth;
  truth.beta = -0.3;
  truth.db = 15e-6;
  test::SynthSpec near;
  near.name = "d0.1mm-down";
  near.rpm0 = 1900;
  near.rpm1 = 1550;
  test::SynthSpec far = near;
  far.name = "d0.5mm-down";
  far.rpm0 = 1800;
  far.rpm1 = 1450;
  far.seed = 2;
  Model truth_far = truth;
  truth_far.d = 0.5e-3;
  const FitSweep a = test::Synthesize(truth, near);
  const FitSweep b = test::Synthesize(truth_far, far);
  ASSERT_DOUBLE_EQ(b.clearance_m, 0.5e-3);
  FitConfig config = test::TestConfig({"e", "beta", "db", "Kc", "mu"},
                                      {"pp_x", "pp_y", "phase_1x_x", "phase_1x_y"});
  config.parameters["e"].value = 33e-6;
  config.parameters["beta"].value = -0.2;
  config.parameters["db"].value = 10e-6;
  config.parameters["Kc"].value = 4e7;
  // The bin where the 0.5 mm rub ends (about 1520 rpm) changes its pk-pk y by tens of sigma for
  // a small change of Kc: a trivial loss can get caught on it.
  config.loss = LossKind::kCauchy;
  config.parameters["mu"].value = 0.15;
  config.starts = 1;
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {a, b}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_EQ(fit.n_parameters, 5) << "one set of parameters for both sweeps";
  EXPECT_EQ(fit.n_residuals, static_cast<int>(a.bins.size() + b.bins.size()) * 4);
  ASSERT_EQ(fit.sweeps.size(), 2u);
  EXPECT_LT(fit.sweeps[0].rms, 1.5);
  EXPECT_LT(fit.sweeps[1].rms, 1.5);
  for (const std::string& name : {"e", "beta", "db", "Kc", "mu"}) {
    ExpectRecovered(fit, name, *FindParameter(truth, name));
  }
}

}  // namespace
}  // namespace rubid
