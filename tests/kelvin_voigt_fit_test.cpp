// A round trip with the Kelvin-Voigt law: a run-down synthesized with known Kc, Cc, mu plus probe
// noise, fitted from starts off the truth; each must come back inside its 95 % interval.
#include <gtest/gtest.h>

#include <cmath>

#include "fit_test_support.h"
#include "rubid/fit/fit.h"

namespace rubid {
namespace {

using test::Find;

TEST(KelvinVoigtFit, RunDownRecoversKcCcMu) {
  Model truth;
  truth.law = ContactLaw::kKelvinVoigt;
  truth.beta = 0.4;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1900, 1550);
  FitConfig config = test::TestConfig({"Kc", "Cc", "mu"}, {"pp_x", "pp_y", "phase_1x_x", "phase_1x_y"});
  config.laws = {ContactLaw::kKelvinVoigt};
  config.parameters["e"].value = truth.e;
  config.parameters["beta"].value = truth.beta;
  config.parameters["Kc"].value = 3.5e7;  // a factor 2 low
  config.parameters["Cc"].value = 700.0;  // half the truth
  config.parameters["mu"].value = 0.2;    // doubled
  config.starts = 1;
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kKelvinVoigt, {sweep}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_EQ(fit.n_parameters, 3);
  EXPECT_LT(fit.rms, 1.5) << "noise-level misfit at the optimum";
  for (const char* name : {"Kc", "Cc", "mu"}) {
    const ParameterEstimate& p = Find(fit, name);
    ASSERT_TRUE(p.free) << name;
    const double t = *FindParameter(truth, name);
    EXPECT_LE(p.ci_lower, t) << name << " = " << p.value << " +- " << p.std_error;
    EXPECT_GE(p.ci_upper, t) << name << " = " << p.value << " +- " << p.std_error;
  }
  // Useful intervals (95 % half-widths measured: Kc 24 %, Cc 15 %, mu 0.006).
  auto half = [&](const char* name) {
    const ParameterEstimate& p = Find(fit, name);
    return 0.5 * (p.ci_upper - p.ci_lower);
  };
  EXPECT_LT(half("Kc") / truth.Kc, 0.4);
  EXPECT_LT(half("Cc") / truth.Cc, 0.3);
  EXPECT_LT(half("mu"), 0.015);
}

}  // namespace
}  // namespace rubid
