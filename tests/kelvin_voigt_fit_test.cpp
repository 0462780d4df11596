// A round trip with the Kelvin-Voigt law: a run-down synthesized with known Kc, Cc, mu plus probe
// noise, fitted from starts off the truth; each must come back inside its 95 % interval.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fit_test_support.h"
#include "rubid/fit/fit.h"
#include "rubid/rank/confusion.h"  // RankInputsOfFits
#include "rubid/rank/rank.h"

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

// Independent truth for the ranking's nested test: a piecewise run-down (C_c = 0 by
// construction) fitted with piecewise and with Kelvin-Voigt. Kelvin-Voigt fits as well plus
// noise, its AIC about 2 worse ("inconclusive" on the AIC scale); the likelihood ratio stays
// under 3.84 and the verdict names piecewise, the law that made the data.
TEST(KelvinVoigtFit, PiecewiseRecordIsNamedPiecewiseByTheNestedTest) {
  Model truth;
  truth.law = ContactLaw::kPiecewiseLinear;
  truth.beta = 0.4;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1900, 1650);
  FitConfig config = test::TestConfig({"Kc", "Cc", "mu"}, {"pp_x", "pp_y", "phase_1x_x", "phase_1x_y"});
  config.laws = {ContactLaw::kPiecewiseLinear, ContactLaw::kKelvinVoigt};
  config.parameters["e"].value = truth.e;
  config.parameters["beta"].value = truth.beta;
  config.parameters["Kc"].value = 1.5 * truth.Kc;
  config.parameters["mu"].value = 0.5 * truth.mu;
  config.parameters["Cc"].value = 300.0;  // the fit must find that none is needed
  config.starts = 2;
  std::vector<LawFit> fits(2);
  std::string why;
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(FitLaw(config, config.laws[i], {sweep}, {}, nullptr, &fits[i], &why)) << why;
    ASSERT_TRUE(fits[i].ok) << fits[i].message;
    EXPECT_LT(fits[i].rms, 1.5) << LawName(config.laws[i]) << ": noise-level misfit at the optimum";
  }
  EXPECT_EQ(fits[0].n_parameters + 1, fits[1].n_parameters);
  Ranking r;
  ASSERT_TRUE(RankLaws(RankInputsOfFits(fits), {}, &r, &why)) << why;
  ASSERT_TRUE(r.nested.has_value()) << r.verdict;
  EXPECT_LT(r.nested->likelihood_ratio, r.nested->limit) << r.verdict;
  EXPECT_EQ(r.best, "piecewise") << r.verdict;
  EXPECT_EQ(r.verdict.rfind("piecewise explains the data best: kelvin-voigt's C_c does not improve the fit", 0), 0u)
      << r.verdict;
  // The wider law reached the narrower one's fit (rms within 1 %, C_c at its lower bound of
  // 1 N s/m: the truth is 0), so Kelvin-Voigt ranks first by rms and AIC alone would read
  // "inconclusive": the test is not passed by a Kelvin-Voigt fit that stopped short.
  EXPECT_LT(fits[1].rms, 1.01 * fits[0].rms) << r.verdict;
  EXPECT_LT(test::Find(fits[1], "Cc").value, 10.0);
  EXPECT_LT(std::abs(r.entries[1].aic - r.entries[0].aic), 2.0) << r.verdict;
  std::printf("nested test on piecewise data: %s (Cc %.3g N s/m)\n", r.verdict.c_str(), test::Find(fits[1], "Cc").value);
}

}  // namespace
}  // namespace rubid
