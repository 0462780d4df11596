// Model selection: the information criteria, the ranking order and its tie-breaks, Akaike
// weights, the verdict, and the ranking written into result.json.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rubid/rank/rank.h"
#include "rubid/rank/result_file.h"
#include "rubid/util/atomic_write.h"
#include "nested_fixture.h"

namespace rubid {
namespace {

// A fit whose weighted residuals all have magnitude rms: cost = 0.5 n rms^2.
RankInput Fit(const std::string& law, double rms, int n, int k) {
  return {law, 0.5 * n * rms * rms, n, k, rms, std::nullopt, true};
}

std::string Slurp(const std::string& path) {
  std::string s, err;
  EXPECT_TRUE(ReadWholeFile(path, &s, &err)) << err;
  return s;
}

TEST(Rank, InformationCriteriaArithmetic) {
  // Sum of squares 100, k = 3, n = 50.
  EXPECT_DOUBLE_EQ(Aic(100.0, 3), 106.0);
  EXPECT_DOUBLE_EQ(Aicc(100.0, 3, 50), 106.0 + 24.0 / 46.0);
  EXPECT_DOUBLE_EQ(Bic(100.0, 3, 50), 100.0 + 3.0 * std::log(50.0));
  // AICc has no finite value when n <= k + 1.
  EXPECT_TRUE(std::isinf(Aicc(1.0, 3, 4)));
  EXPECT_TRUE(std::isfinite(Aicc(1.0, 3, 5)));
  EXPECT_DOUBLE_EQ(Aic(0.0, 0), 0.0);
}

TEST(Rank, CriteriaUseSumOfSquaresNotRobustCost) {
  // A Cauchy loss makes the cost smaller than 0.5 sum r^2; the criteria follow the residuals.
  RankInput robust = Fit("piecewise", 2.0, 100, 3);
  robust.cost = 0.5 * 100 * 9.0 * std::log(1.0 + 4.0 / 9.0);  // 0.5 sum rho(r^2), rho = b^2 log(1 + s/b^2), b = 3
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({robust}, {}, &r, &why)) << why;
  EXPECT_DOUBLE_EQ(r.entries[0].aic, 100 * 4.0 + 6.0);
}

TEST(Rank, EntriesCarryCriteriaFromResiduals) {
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({Fit("piecewise", 1.0, 200, 5)}, {}, &r, &why)) << why;
  ASSERT_EQ(r.entries.size(), 1u);
  const RankEntry& e = r.entries[0];
  EXPECT_DOUBLE_EQ(e.aic, 200.0 + 10.0);            // sum r^2 = 2 cost = n rms^2
  EXPECT_DOUBLE_EQ(e.bic, 200.0 + 5.0 * std::log(200.0));
  EXPECT_DOUBLE_EQ(e.aicc, 210.0 + 2.0 * 5 * 6 / (200.0 - 5 - 1));
  EXPECT_DOUBLE_EQ(e.akaike_weight, 1.0);
  EXPECT_EQ(e.rank, 1);
  EXPECT_EQ(r.best, "piecewise");
}

TEST(Rank, OrdersByRmsWithCriteriaBeside) {
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({Fit("rebound", 3.4, 300, 4), Fit("piecewise", 1.02, 300, 5),
                        Fit("hunt-crossley", 2.0, 300, 5)},
                       {}, &r, &why)) << why;
  ASSERT_EQ(r.entries.size(), 3u);
  EXPECT_EQ(r.entries[0].law, "piecewise");
  EXPECT_EQ(r.entries[1].law, "hunt-crossley");
  EXPECT_EQ(r.entries[2].law, "rebound");
  for (int i = 0; i < 3; ++i) EXPECT_EQ(r.entries[i].rank, i + 1);
  EXPECT_EQ(r.best, "piecewise");
  EXPECT_DOUBLE_EQ(r.entries[0].delta_aic, 0.0);
  EXPECT_GT(r.entries[2].delta_aic, r.entries[1].delta_aic);
}

TEST(Rank, CriterionCanBeHeldOutOrBic) {
  std::vector<RankInput> fits = {Fit("piecewise", 1.0, 100, 6), Fit("rebound", 1.1, 100, 2)};
  fits[0].heldout_rms = 3.0;  // piecewise overfits the fitted sweeps
  fits[1].heldout_rms = 1.5;
  RankOptions o;
  o.criterion = RankCriterion::kHeldoutRms;
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws(fits, o, &r, &why)) << why;
  EXPECT_EQ(r.best, "rebound");
  EXPECT_NE(r.verdict.find("held-out rms 1.50 vs piecewise 3.00"), std::string::npos) << r.verdict;

  // BIC = 100 + 6 ln 100 = 127.6 against 121 + 2 ln 100 = 130.2: piecewise still wins.
  o.criterion = RankCriterion::kBic;
  ASSERT_TRUE(RankLaws(fits, o, &r, &why)) << why;
  EXPECT_EQ(r.best, "piecewise");

  // Ranking by held-out rms needs it for every law.
  fits[1].heldout_rms.reset();
  o.criterion = RankCriterion::kHeldoutRms;
  EXPECT_FALSE(RankLaws(fits, o, &r, &why));
  EXPECT_NE(why.find("rebound"), std::string::npos) << why;
  EXPECT_NE(why.find("heldout_rms"), std::string::npos) << why;
}

TEST(Rank, TiesBreakOnAicThenParametersThenInputOrder) {
  Ranking r;
  std::string why;
  // Same rms and n; more parameters means a larger AIC: the simpler law is first.
  ASSERT_TRUE(RankLaws({Fit("piecewise", 1.5, 100, 5), Fit("rebound", 1.5, 100, 3)}, {}, &r, &why));
  EXPECT_EQ(r.best, "rebound");
  EXPECT_NE(r.verdict.find("fit equally well"), std::string::npos) << r.verdict;
  EXPECT_NE(r.verdict.find("on AIC"), std::string::npos) << r.verdict;
  // Identical in everything: input order decides, and ranks stay distinct.
  ASSERT_TRUE(RankLaws({Fit("rebound", 1.5, 100, 3), Fit("piecewise", 1.5, 100, 3)}, {}, &r, &why));
  EXPECT_EQ(r.entries[0].law, "rebound");
  EXPECT_EQ(r.entries[0].rank, 1);
  EXPECT_EQ(r.entries[1].rank, 2);
  EXPECT_NEAR(r.entries[0].akaike_weight, 0.5, 1e-12);
  EXPECT_NE(r.verdict.find("by input order"), std::string::npos) << r.verdict;
}

TEST(Rank, AkaikeWeightsSumToOneAndFollowDeltaAic) {
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({Fit("a", 1.00, 50, 3), Fit("b", 1.02, 50, 3), Fit("c", 1.05, 50, 2),
                        Fit("d", 1.5, 50, 1)},
                       {}, &r, &why)) << why;
  double sum = 0.0;
  for (const auto& e : r.entries) {
    sum += e.akaike_weight;
    EXPECT_GE(e.delta_aic, 0.0);
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  // w_i / w_j = exp(-(AIC_i - AIC_j) / 2).
  const RankEntry& x = r.entries[0];
  const RankEntry& y = r.entries[1];
  EXPECT_NEAR(x.akaike_weight / y.akaike_weight, std::exp(-(x.aic - y.aic) / 2), 1e-9);
}

TEST(Rank, WeightsSurviveHugeDifferences) {
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({Fit("piecewise", 1.0, 10000, 5), Fit("rebound", 30.0, 10000, 4)}, {}, &r, &why));
  EXPECT_DOUBLE_EQ(r.entries[0].akaike_weight, 1.0);
  EXPECT_GE(r.entries[1].akaike_weight, 0.0);
  EXPECT_TRUE(std::isfinite(r.entries[1].akaike_weight));
}

TEST(Rank, VerdictSaysWhichLawAndHowStrongly) {
  Ranking r;
  std::string why;
  const RankInput pw = Fit("piecewise", 1.02, 300, 5), rb = Fit("rebound", 3.4, 300, 4);
  ASSERT_TRUE(RankLaws({rb, pw}, {}, &r, &why)) << why;
  const double d_aic = (2 * rb.cost + 8) - (2 * pw.cost + 10);
  const std::string expected = "piecewise explains the data best: rms 1.02 vs rebound 3.40; AIC difference " +
                               FormatSignificant(d_aic) + " — decisive";
  EXPECT_EQ(r.verdict, expected);
  EXPECT_EQ(Verdict(r), expected);
}

TEST(Rank, VerdictSaysWhenAicDisagreesAndWhenUnconverged) {
  Ranking r;
  std::string why;
  // rms 1.00 with 12 parameters against 1.01 with 2: AIC prefers the simpler law.
  RankInput big = Fit("hunt-crossley", 1.00, 100, 12), small = Fit("piecewise", 1.01, 100, 2);
  big.converged = false;
  ASSERT_TRUE(RankLaws({small, big}, {}, &r, &why)) << why;
  EXPECT_EQ(r.best, "hunt-crossley");
  EXPECT_NE(r.verdict.find("but AIC prefers piecewise by"), std::string::npos) << r.verdict;
  EXPECT_NE(r.verdict.find("did not converge"), std::string::npos) << r.verdict;
}

// A fit with sum r^2 = ss exactly (rms = sqrt(ss / n)).
RankInput FitSs(const std::string& law, double ss, int n, int k) { return Fit(law, std::sqrt(ss / n), n, k); }

// Kelvin-Voigt (k = 6) nests piecewise (k = 5). Sum r^2 100 against 99.2: LR 0.8 (rms below 1,
// so the scale is 1), AIC 110 against 111.2: kelvin-voigt ranks first by rms, and AIC alone
// would say "inconclusive" (1.2). The likelihood ratio names piecewise.
TEST(Rank, NestedPairBelowTheLimitNamesTheNarrowerLaw) {
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({FitSs("piecewise", 100.0, 110, 5), FitSs("kelvin-voigt", 99.2, 110, 6)}, {}, &r, &why)) << why;
  EXPECT_EQ(r.entries[0].law, "kelvin-voigt");  // the order by rms is kept
  EXPECT_EQ(r.best, "piecewise");               // the answer is the narrower law
  ASSERT_TRUE(r.nested.has_value());
  EXPECT_EQ(r.nested->narrower, "piecewise");
  EXPECT_EQ(r.nested->wider, "kelvin-voigt");
  EXPECT_EQ(r.nested->parameter, "Cc");
  EXPECT_NEAR(r.nested->likelihood_ratio, 0.8, 1e-9);
  EXPECT_FALSE(r.nested->wider_needed);
  EXPECT_EQ(r.verdict,
            "piecewise explains the data best: kelvin-voigt's C_c does not improve the fit (likelihood "
            "ratio 0.800 < 3.84 for one extra parameter; rms 0.953 vs 0.950, AIC difference 1.20); "
            "kelvin-voigt ranks first by rms, piecewise is named for parsimony");
  EXPECT_EQ(r.verdict.find("inconclusive"), std::string::npos) << r.verdict;
  // The same when piecewise fits as well (the wider fit stopped short of C_c = 0): LR < 0.
  ASSERT_TRUE(RankLaws({FitSs("kelvin-voigt", 100.5, 110, 6), FitSs("piecewise", 100.0, 110, 5)}, {}, &r, &why));
  EXPECT_EQ(r.entries[0].law, "piecewise");
  EXPECT_EQ(r.best, "piecewise");
  ASSERT_TRUE(r.nested.has_value());
  EXPECT_NEAR(r.nested->likelihood_ratio, -0.5, 1e-9);
  EXPECT_EQ(r.verdict.rfind("piecewise explains the data best: kelvin-voigt's C_c does not improve the fit", 0), 0u)
      << r.verdict;
  EXPECT_EQ(r.verdict.find("ranks first by"), std::string::npos) << r.verdict;
}

// Kelvin-Voigt in its stiff limit is the rebound law (an impact with restitution): with two
// free parameters more (K_c, C_c against nu; mu) the limit is chi^2(2)'s 5.99 at the 95 % of
// 3.84, so an LR of 5 keeps rebound, 7 names Kelvin-Voigt.
TEST(Rank, StiffKelvinVoigtNestsRebound) {
  EXPECT_TRUE(LawNests("kelvin-voigt", "rebound"));
  EXPECT_FALSE(LawNests("rebound", "kelvin-voigt"));
  EXPECT_FALSE(LawNests("hunt-crossley", "rebound"));  // its restitution depends on the impact speed
  EXPECT_NEAR(NestedLrLimit(3.84, 2), 5.99, 0.01);
  EXPECT_EQ(NestedLrLimit(3.84, 1), 3.84);
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({FitSs("rebound", 100.0, 110, 4), FitSs("kelvin-voigt", 95.0, 110, 6)}, {}, &r, &why)) << why;
  EXPECT_EQ(r.entries[0].law, "kelvin-voigt");
  EXPECT_EQ(r.best, "rebound");
  ASSERT_TRUE(r.nested.has_value());
  EXPECT_EQ(r.nested->degrees, 2);
  EXPECT_EQ(r.nested->parameter, "Kc");
  EXPECT_FALSE(r.nested->wider_needed);
  EXPECT_NE(r.verdict.find("kelvin-voigt's finite K_c does not improve the fit (likelihood ratio 5.00 < 5.99 "
                           "for two extra parameters"), std::string::npos) << r.verdict;
  ASSERT_TRUE(RankLaws({FitSs("rebound", 100.0, 110, 4), FitSs("kelvin-voigt", 93.0, 110, 6)}, {}, &r, &why)) << why;
  EXPECT_EQ(r.best, "kelvin-voigt");
  EXPECT_TRUE(r.nested->wider_needed);
}

// LR 6 > 3.84: C_c is needed. Above rms 1 the ratio is scaled by the wider fit's rms^2:
// 300 (rms_pw^2 - rms_kv^2) / rms_kv^2 with rms 1.1 and 1.08.
TEST(Rank, NestedPairAboveTheLimitNamesTheWiderLaw) {
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({FitSs("piecewise", 100.0, 110, 5), FitSs("kelvin-voigt", 94.0, 110, 6)}, {}, &r, &why)) << why;
  EXPECT_EQ(r.best, "kelvin-voigt");
  ASSERT_TRUE(r.nested.has_value());
  EXPECT_NEAR(r.nested->likelihood_ratio, 6.0, 1e-9);
  EXPECT_TRUE(r.nested->wider_needed);
  EXPECT_EQ(r.verdict,
            "kelvin-voigt explains the data best: its C_c improves the fit over piecewise (likelihood "
            "ratio 6.00 > 3.84 for one extra parameter; rms 0.924 vs 0.953, AIC difference 4.00)");
  ASSERT_TRUE(RankLaws({Fit("piecewise", 1.1, 300, 5), Fit("kelvin-voigt", 1.08, 300, 6)}, {}, &r, &why));
  ASSERT_TRUE(r.nested.has_value());
  EXPECT_NEAR(r.nested->likelihood_ratio, 300 * (1.21 - 1.08 * 1.08) / (1.08 * 1.08), 1e-9);  // 11.2
  EXPECT_EQ(r.best, "kelvin-voigt");
  // With 1.095 instead: 300 (1.21 - 1.199) / 1.199 = 2.74, below the limit.
  ASSERT_TRUE(RankLaws({Fit("piecewise", 1.1, 300, 5), Fit("kelvin-voigt", 1.095, 300, 6)}, {}, &r, &why));
  EXPECT_EQ(r.best, "piecewise");
  // The limit is an option.
  RankOptions o;
  o.nested_lr_limit = 2.0;
  ASSERT_TRUE(RankLaws({Fit("piecewise", 1.1, 300, 5), Fit("kelvin-voigt", 1.095, 300, 6)}, o, &r, &why));
  EXPECT_EQ(r.best, "kelvin-voigt");
  o.nested_lr_limit = 0.0;
  EXPECT_FALSE(RankLaws({Fit("piecewise", 1.1, 300, 5)}, o, &r, &why));
  EXPECT_NE(why.find("nested_lr_limit"), std::string::npos) << why;
}

// A third law outside the pair: the answer's AIC evidence against it follows.
TEST(Rank, NestedPairVerdictComparesWithTheNextLaw) {
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({FitSs("rebound", 150.0, 110, 4), FitSs("piecewise", 100.0, 110, 5),
                        FitSs("kelvin-voigt", 99.2, 110, 6)}, {}, &r, &why)) << why;
  EXPECT_EQ(r.best, "piecewise");
  // AIC 158 against 110.
  EXPECT_NE(r.verdict.find("; against rebound (rms 1.17): AIC difference 48.0 — decisive"), std::string::npos)
      << r.verdict;
}

// Not nested: the AIC verdict as before, and the first law is the answer. Nested but not the first
// two, or with the extra parameter fixed (same k): no test either.
TEST(Rank, NonNestedPairKeepsTheAicVerdict) {
  Ranking r;
  std::string why;
  ASSERT_TRUE(RankLaws({FitSs("piecewise", 100.0, 110, 5), FitSs("hunt-crossley", 99.2, 110, 6)}, {}, &r, &why));
  EXPECT_FALSE(r.nested.has_value());
  EXPECT_EQ(r.best, "hunt-crossley");
  EXPECT_EQ(r.verdict, "hunt-crossley explains the data best: rms 0.950 vs piecewise 0.953; but AIC prefers "
                       "piecewise by 1.20 — inconclusive");
  ASSERT_TRUE(RankLaws({FitSs("piecewise", 100.0, 110, 5), FitSs("rebound", 101.0, 110, 4),
                        FitSs("kelvin-voigt", 102.0, 110, 6)}, {}, &r, &why));
  EXPECT_FALSE(r.nested.has_value());
  EXPECT_EQ(r.verdict.rfind("piecewise explains the data best: rms 0.953 vs rebound 0.958; but AIC prefers rebound", 0), 0u)
      << r.verdict;
  ASSERT_TRUE(RankLaws({FitSs("piecewise", 100.0, 110, 5), FitSs("kelvin-voigt", 99.2, 110, 5)}, {}, &r, &why));
  EXPECT_FALSE(r.nested.has_value());
  EXPECT_EQ(r.best, "kelvin-voigt");
  // No law within the noise: the honest verdict as it is, no test.
  ASSERT_TRUE(RankLaws({Fit("piecewise", 57.5, 68, 4), Fit("kelvin-voigt", 57.4, 68, 5)}, {}, &r, &why));
  EXPECT_FALSE(r.nested.has_value());
  EXPECT_EQ(r.best, "kelvin-voigt");
  EXPECT_EQ(r.verdict.rfind("no law explains the data to within the noise: the best, kelvin-voigt", 0), 0u) << r.verdict;
}

TEST(Rank, VerdictForOneLawAndWithHeldOut) {
  Ranking r;
  std::string why;
  RankInput pw = Fit("piecewise", 1.2, 100, 5);
  pw.heldout_rms = 1.7;
  ASSERT_TRUE(RankLaws({pw}, {}, &r, &why));
  EXPECT_EQ(r.verdict, "only piecewise was fitted: rms 1.20, held-out rms 1.70 (nothing to compare with)");
  RankInput rb = Fit("rebound", 2.5, 100, 4);
  rb.heldout_rms = 4.0;
  ASSERT_TRUE(RankLaws({pw, rb}, {}, &r, &why));
  EXPECT_NE(r.verdict.find("rms 1.20 vs rebound 2.50, held-out rms 1.70 vs 4.00"), std::string::npos)
      << r.verdict;
}

// Issue 14: every law misfits by some 50x the noise; the order is relative only, no evidence
// label, and the verdict says that no law explains the data.
TEST(Rank, NoLawWithinTheNoiseIsRelativeOnly) {
  Ranking r;
  std::string why;
  const RankInput pw = Fit("piecewise", 57.5, 68, 4), rb = Fit("rebound", 58.4, 68, 3);
  ASSERT_TRUE(RankLaws({rb, pw}, {}, &r, &why)) << why;
  EXPECT_EQ(r.best, "piecewise");
  EXPECT_EQ(r.quality, FitQuality::kFarFromNoise);
  EXPECT_TRUE(r.RelativeOnly());
  // The AIC difference alone would read "decisive": 68 (58.4^2 - 57.5^2) - 2.
  const double d_aic = (2 * rb.cost + 6) - (2 * pw.cost + 8);
  ASSERT_GT(d_aic, 10.0);
  EXPECT_EQ(r.verdict,
            "no law explains the data to within the noise: the best, piecewise, misfits by 57.5 × "
            "the noise (weighted rms 57.5 vs rebound 58.4), far from it; the ranking is relative "
            "only (AIC difference " + FormatSignificant(d_aic) +
                ", no evidence label: it assumes a law that fits)");
  EXPECT_EQ(r.verdict.find("decisive"), std::string::npos);
  EXPECT_EQ(r.verdict.find("explains the data best"), std::string::npos);

  // Between the thresholds: not within the noise, but not "far from it".
  ASSERT_TRUE(RankLaws({Fit("piecewise", 3.2, 300, 5), Fit("rebound", 4.1, 300, 4)}, {}, &r, &why));
  EXPECT_EQ(r.quality, FitQuality::kNotWithinNoise);
  EXPECT_EQ(r.verdict.rfind("no law explains the data to within the noise", 0), 0u) << r.verdict;
  EXPECT_EQ(r.verdict.find("far from it"), std::string::npos) << r.verdict;
  // One law alone.
  ASSERT_TRUE(RankLaws({pw}, {}, &r, &why));
  EXPECT_NE(r.verdict.find("only piecewise was fitted, and it misfits by 57.5 × the noise"),
            std::string::npos) << r.verdict;
}

TEST(Rank, WithinTheNoiseKeepsTheVerdictAndTheThresholdIsAnOption) {
  Ranking r;
  std::string why;
  // rms 1.9 is within the default threshold 2: today's verdict, with its evidence label.
  ASSERT_TRUE(RankLaws({Fit("piecewise", 1.9, 300, 5), Fit("rebound", 3.4, 300, 4)}, {}, &r, &why));
  EXPECT_EQ(r.quality, FitQuality::kWithinNoise);
  EXPECT_FALSE(r.RelativeOnly());
  EXPECT_EQ(r.verdict.rfind("piecewise explains the data best: rms 1.90 vs rebound 3.40", 0), 0u) << r.verdict;
  EXPECT_NE(r.verdict.find("decisive"), std::string::npos) << r.verdict;
  // A looser threshold makes 57.5 "within the noise": the old verdict comes back.
  RankOptions o;
  o.within_noise_rms = 100;
  o.far_rms = 200;
  ASSERT_TRUE(RankLaws({Fit("piecewise", 57.5, 68, 4), Fit("rebound", 58.4, 68, 3)}, o, &r, &why));
  EXPECT_NE(r.verdict.find("explains the data best"), std::string::npos) << r.verdict;
  // A stricter one makes 1.9 a misfit.
  o.within_noise_rms = 1.5;
  o.far_rms = 5;
  ASSERT_TRUE(RankLaws({Fit("piecewise", 1.9, 300, 5), Fit("rebound", 3.4, 300, 4)}, o, &r, &why));
  EXPECT_EQ(r.quality, FitQuality::kNotWithinNoise);
  o.far_rms = 1.0;  // below within_noise_rms
  EXPECT_FALSE(RankLaws({Fit("piecewise", 1.9, 300, 5)}, o, &r, &why));
  EXPECT_NE(why.find("far_rms"), std::string::npos) << why;
}

TEST(Rank, EvidenceLabels) {
  EXPECT_EQ(EvidenceLabel(1.9), "inconclusive");
  EXPECT_EQ(EvidenceLabel(2.0), "positive");
  EXPECT_EQ(EvidenceLabel(5.9), "positive");
  EXPECT_EQ(EvidenceLabel(6.0), "strong");
  EXPECT_EQ(EvidenceLabel(10.0), "decisive");
  EXPECT_EQ(EvidenceLabel(-12.0), "decisive");
}

TEST(Rank, FormatSignificant) {
  EXPECT_EQ(FormatSignificant(1.02), "1.02");
  EXPECT_EQ(FormatSignificant(3.4), "3.40");
  EXPECT_EQ(FormatSignificant(310.4), "310");
  EXPECT_EQ(FormatSignificant(12183.2), "12183");
  EXPECT_EQ(FormatSignificant(9.996), "10.0");
  EXPECT_EQ(FormatSignificant(-0.0123), "-0.0123");
  EXPECT_EQ(FormatSignificant(0.0), "0");
  EXPECT_EQ(FormatSignificant(2.5e-5), "2.50e-05");
}

TEST(Rank, RejectsBadFits) {
  Ranking r;
  std::string why;
  EXPECT_FALSE(RankLaws({}, {}, &r, &why));
  EXPECT_FALSE(RankLaws({Fit("piecewise", 1, 10, 2), Fit("piecewise", 2, 10, 2)}, {}, &r, &why));
  EXPECT_NE(why.find("twice"), std::string::npos) << why;
  RankInput bad = Fit("rebound", 1, 10, 2);
  bad.cost = -1;
  EXPECT_FALSE(RankLaws({bad}, {}, &r, &why));
  EXPECT_NE(why.find("cost"), std::string::npos) << why;
  bad = Fit("rebound", 1, 0, 2);
  EXPECT_FALSE(RankLaws({bad}, {}, &r, &why));
  EXPECT_NE(why.find("n_residuals"), std::string::npos) << why;
  bad = Fit("rebound", std::nan(""), 10, 2);
  EXPECT_FALSE(RankLaws({bad}, {}, &r, &why));
  RankOptions o;
  o.tie_tolerance = -1;
  EXPECT_FALSE(RankLaws({Fit("a", 1, 10, 1)}, o, &r, &why));
}

class RankFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("rubid-rank-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "result.json").string();
    std::filesystem::copy_file(std::string(RUBID_TEST_DATA) + "/report_result.json", path_,
                               std::filesystem::copy_options::overwrite_existing);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
  std::string path_;
};

TEST_F(RankFile, WritesRankingAndBestIntoResultJson) {
  const nlohmann::json before = nlohmann::json::parse(Slurp(path_));
  Ranking r;
  std::string error;
  ASSERT_TRUE(RankResultFile(path_, {}, &r, &error)) << error;
  const nlohmann::json doc = nlohmann::json::parse(Slurp(path_));
  ASSERT_TRUE(doc["ranking"].is_array());
  ASSERT_EQ(doc["ranking"].size(), before["models"].size());
  // The fixture's piecewise fit has the lower rms; the ranking follows the models' numbers.
  double rms_pw = 0, rms_rb = 0;
  for (const auto& m : before["models"]) (m["law"] == "piecewise" ? rms_pw : rms_rb) = m["rms"];
  ASSERT_LT(rms_pw, rms_rb);
  EXPECT_EQ(doc["best"], "piecewise");
  EXPECT_EQ(doc["ranked_by"], "rms");
  const auto& first = doc["ranking"][0];
  for (const char* key : {"law", "rank", "rms", "aic", "aicc", "bic", "heldout_rms", "akaike_weight"}) {
    EXPECT_TRUE(first.contains(key)) << key;
  }
  EXPECT_EQ(first["rank"], 1);
  EXPECT_TRUE(first["heldout_rms"].is_null());  // the fixture has no held-out sweeps
  const auto& m0 = before["models"][0];
  const double n = m0["n_residuals"].get<double>(), rms = m0["rms"].get<double>();
  EXPECT_NEAR(first["aic"].get<double>(), n * rms * rms + 2 * m0["n_parameters"].get<int>(), 1e-9);
  // The fixture's fits use the trivial loss: sum r^2 = 2 cost too.
  EXPECT_NEAR(n * rms * rms, 2 * m0["cost"].get<double>(), 1e-9);
  EXPECT_EQ(doc["verdict"], r.verdict);
  // Everything the fit wrote is still there.
  EXPECT_EQ(doc["models"], before["models"]);
  EXPECT_EQ(doc["sweeps"], before["sweeps"]);
}

TEST_F(RankFile, RankingTwiceChangesNothing) {
  std::string error;
  ASSERT_TRUE(RankResultFile(path_, {}, nullptr, &error)) << error;
  const std::string once = Slurp(path_);
  ASSERT_TRUE(RankResultFile(path_, {}, nullptr, &error)) << error;
  EXPECT_EQ(Slurp(path_), once);
}

TEST_F(RankFile, ModelWithoutAFitIsLeftOut) {
  nlohmann::json doc = nlohmann::json::parse(Slurp(path_));
  doc["models"].push_back({{"law", "hunt-crossley"}, {"cost", nullptr}, {"converged", false}});
  std::string updated, error;
  Ranking r;
  ASSERT_TRUE(AddRankingToResultJson(doc.dump(), "x.json", {}, &updated, &r, &error)) << error;
  const auto out = nlohmann::json::parse(updated);
  EXPECT_EQ(out["ranking"].size(), 2u);
  ASSERT_EQ(out["ranking_excluded"].size(), 1u);
  EXPECT_EQ(out["ranking_excluded"][0]["law"], "hunt-crossley");
}

TEST_F(RankFile, FailedReplayIsLeftOutAndNothingRankableIsNoError) {
  nlohmann::json doc = nlohmann::json::parse(Slurp(path_));
  doc["models"][1]["sweeps"][0]["ok"] = false;  // rebound's replay failed on its first sweep
  std::string updated, error;
  Ranking r;
  ASSERT_TRUE(AddRankingToResultJson(doc.dump(), "x.json", {}, &updated, &r, &error)) << error;
  auto out = nlohmann::json::parse(updated);
  ASSERT_EQ(out["ranking"].size(), 1u);
  EXPECT_EQ(out["best"], "piecewise");
  ASSERT_EQ(out["ranking_excluded"].size(), 1u);
  EXPECT_NE(out["ranking_excluded"][0]["reason"].get<std::string>().find(
                doc["models"][1]["sweeps"][0]["name"].get<std::string>()),
            std::string::npos);
  doc["models"][0]["sweeps"][1]["ok"] = false;
  ASSERT_TRUE(AddRankingToResultJson(doc.dump(), "x.json", {}, &updated, &r, &error)) << error;
  out = nlohmann::json::parse(updated);
  EXPECT_TRUE(out["ranking"].empty());
  EXPECT_TRUE(out["best"].is_null());
  EXPECT_EQ(out["verdict"].get<std::string>().rfind("no law could be ranked", 0), 0u) << out["verdict"];
}

// The nested test goes into result.json as "nested_test"; "best" is its answer, "ranking" keeps
// the order by rms. Files without a nested pair get null (older readers ignore the key).
TEST_F(RankFile, NestedPairWritesItsTestAndTheAnswer) {
  nlohmann::json doc = nlohmann::json::parse(Slurp(path_));
  std::string updated, error;
  Ranking r;
  ASSERT_TRUE(AddRankingToResultJson(doc.dump(), "x.json", {}, &updated, &r, &error)) << error;
  EXPECT_TRUE(nlohmann::json::parse(updated)["nested_test"].is_null());
  test::AddNestedKelvinVoigt(&doc, 0.8);
  ASSERT_TRUE(AddRankingToResultJson(doc.dump(), "x.json", {}, &updated, &r, &error)) << error;
  const nlohmann::json out = nlohmann::json::parse(updated);
  EXPECT_EQ(out["ranking"][0]["law"], "kelvin-voigt");
  EXPECT_EQ(out["best"], "piecewise");
  const nlohmann::json& t = out["nested_test"];
  ASSERT_TRUE(t.is_object()) << out.dump();
  EXPECT_EQ(t["narrower"], "piecewise");
  EXPECT_EQ(t["wider"], "kelvin-voigt");
  EXPECT_EQ(t["parameter"], "Cc");
  EXPECT_EQ(t["extra_parameters"], 1);
  EXPECT_NEAR(t["likelihood_ratio"].get<double>(), 0.8, 1e-9);
  EXPECT_DOUBLE_EQ(t["limit"].get<double>(), 3.84);
  EXPECT_EQ(t["wider_needed"], false);
  EXPECT_EQ(t["preferred"], "piecewise");
  EXPECT_EQ(out["verdict"].get<std::string>().rfind("piecewise explains the data best: kelvin-voigt's C_c does not improve", 0), 0u)
      << out["verdict"];
}

TEST_F(RankFile, ErrorsNameTheFileModelAndField) {
  nlohmann::json doc = nlohmann::json::parse(Slurp(path_));
  doc["models"][1].erase("n_residuals");
  std::string updated, error;
  EXPECT_FALSE(AddRankingToResultJson(doc.dump(), "fit/result.json", {}, &updated, nullptr, &error));
  EXPECT_NE(error.find("fit/result.json"), std::string::npos) << error;
  EXPECT_NE(error.find("models[1] (rebound)"), std::string::npos) << error;
  EXPECT_NE(error.find("n_residuals"), std::string::npos) << error;
  EXPECT_FALSE(AddRankingToResultJson("{not json", "y.json", {}, &updated, nullptr, &error));
  EXPECT_NE(error.find("y.json"), std::string::npos) << error;
  EXPECT_FALSE(RankResultFile((dir_ / "missing.json").string(), {}, nullptr, &error));
  EXPECT_NE(error.find("missing.json"), std::string::npos) << error;
}

}  // namespace
}  // namespace rubid
