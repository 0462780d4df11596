// The confusion criterion (rubid/rank/confusion.h) on fits whose AIC and likelihood ratio are
// worked out by hand from n rms^2 + 2k.
#include "rubid/rank/confusion.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rubid {
namespace {

RankInput Fit(const std::string& law, double rms, int k, int n = 100) {
  RankInput f;
  f.law = law;
  f.n_residuals = n;
  f.n_parameters = k;
  f.rms = rms;
  f.cost = 0.5 * n * rms * rms;
  return f;
}

// piecewise: 100 + 10 = 110; rebound: 144 + 10 = 154 (lead 44); Kelvin-Voigt: 98.01 + 12 =
// 110.01 (lead 0.01, but it nests piecewise: LR = (100 - 98.01) / 1 = 1.99 < 3.84).
TEST(Confusion, NestingLawIsJudgedByTheLikelihoodRatio) {
  LawConfusion c;
  std::string why;
  ASSERT_TRUE(JudgeConfusion({Fit("piecewise", 1.0, 5), Fit("rebound", 1.2, 5), Fit("kelvin-voigt", 0.99, 6)},
                             "piecewise", ConfusionOptions{}, &c, &why)) << why;
  EXPECT_EQ(c.first, "kelvin-voigt");  // ranked by weighted rms
  EXPECT_NEAR(c.delta_aic, 110.01 - 110.0, 1e-9);
  EXPECT_NEAR(c.nested_lr, 100.0 - 98.01, 1e-9);
  EXPECT_TRUE(c.told_apart);
  // C_c improves the fit beyond the test: 94.09, LR 5.91.
  ASSERT_TRUE(JudgeConfusion({Fit("piecewise", 1.0, 5), Fit("rebound", 1.2, 5), Fit("kelvin-voigt", 0.97, 6)},
                             "piecewise", ConfusionOptions{}, &c, &why));
  EXPECT_NEAR(c.nested_lr, 100.0 - 94.09, 1e-9);
  EXPECT_FALSE(c.told_apart);
}

// A rebound record that Kelvin-Voigt in its stiff limit fits about as well: judged by the
// likelihood ratio with two degrees of freedom (5.99), not by the AIC lead (here 4 - 5 < 10).
TEST(Confusion, StiffKelvinVoigtIsJudgedByTheLikelihoodRatioOnReboundRecords) {
  LawConfusion c;
  std::string why;
  // n rms^2: rebound 100, Kelvin-Voigt 95 (LR 5 < 5.99), piecewise 400.
  ASSERT_TRUE(JudgeConfusion({Fit("rebound", 1.0, 4), Fit("kelvin-voigt", std::sqrt(0.95), 6), Fit("piecewise", 2.0, 5)},
                             "rebound", ConfusionOptions{}, &c, &why)) << why;
  EXPECT_NEAR(c.nested_lr, 5.0, 1e-9);
  EXPECT_TRUE(c.told_apart);
  ASSERT_TRUE(JudgeConfusion({Fit("rebound", 1.0, 4), Fit("kelvin-voigt", std::sqrt(0.93), 6), Fit("piecewise", 2.0, 5)},
                             "rebound", ConfusionOptions{}, &c, &why)) << why;
  EXPECT_FALSE(c.told_apart);  // LR 7: the finite stiffness is needed
}

// Without nesting the AIC lead decides: rebound 144 + 10 against Hunt-Crossley at rms 1.17
// (136.89 + 10): a lead of 7.11, not told apart; at rms 1.25 (156.25 + 10) the lead is 12.25.
TEST(Confusion, AicLeadOverTenAgainstEveryOtherLaw) {
  LawConfusion c;
  std::string why;
  ASSERT_TRUE(JudgeConfusion({Fit("rebound", 1.2, 5), Fit("hunt-crossley", 1.17, 5), Fit("piecewise", 2.0, 5)},
                             "rebound", ConfusionOptions{}, &c, &why));
  EXPECT_EQ(c.first, "hunt-crossley");
  EXPECT_NEAR(c.delta_aic, -7.11, 1e-9);
  EXPECT_TRUE(std::isnan(c.nested_lr));
  EXPECT_FALSE(c.told_apart);
  ASSERT_TRUE(JudgeConfusion({Fit("rebound", 1.2, 5), Fit("hunt-crossley", 1.25, 5)}, "rebound",
                             ConfusionOptions{}, &c, &why));
  EXPECT_EQ(c.first, "rebound");
  EXPECT_NEAR(c.delta_aic, 12.25, 1e-9);
  EXPECT_TRUE(c.told_apart);
  // Kelvin-Voigt is not nested by piecewise: against it the AIC lead counts.
  EXPECT_TRUE(LawNests("kelvin-voigt", "piecewise"));
  EXPECT_FALSE(LawNests("piecewise", "kelvin-voigt"));
}

TEST(Confusion, GeneratingLawWithoutAFitIsAnError) {
  LawConfusion c;
  std::string why;
  EXPECT_FALSE(JudgeConfusion({Fit("rebound", 1.2, 5)}, "piecewise", ConfusionOptions{}, &c, &why));
  EXPECT_NE(why.find("piecewise"), std::string::npos) << why;
}

}  // namespace
}  // namespace rubid
