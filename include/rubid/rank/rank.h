// Model selection between contact laws fitted to the same data: weighted rms (the paper's
// criterion), AIC, AICc and BIC for least squares with known sigma, Akaike weights, a verdict.
//
// The residuals of a fit are already divided by their sigma, so with Gaussian noise
//   -2 log L = sum r^2 + const,   sum r^2 = n rms^2 (= 2 cost with the trivial loss),
// and, with k free parameters and n residuals (docs/ranking.md):
//   AIC  = sum r^2 + 2k
//   AICc = AIC + 2k(k+1)/(n-k-1)        (infinite when n <= k+1)
//   BIC  = sum r^2 + k ln n
// The constant is the same for every law fitted to the same residuals, so differences are exact.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rubid/rank/misfit.h"
#include "rubid/util/format.h"  // FormatSignificant, used with the verdicts

namespace rubid {

// One law's fit, as the ranking needs it.
struct RankInput {
  std::string law;                    // "piecewise", "rebound", ...
  double cost = 0.0;                  // the fit's cost, 0.5 * sum rho(r^2) (trivial loss: 0.5 sum r^2), -
  int n_residuals = 0;                // n, residuals in the cost
  int n_parameters = 0;               // k, free parameters
  double rms = 0.0;                   // weighted rms residual sqrt(sum r^2 / n), -; the criteria use n rms^2
  std::optional<double> heldout_rms;  // weighted rms on held-out sweeps, - (when configured)
  bool converged = true;              // the best start's solver reported convergence
  // 2 sum log(sigma / sigma_data): the -2 log likelihood of the model-error sigmas the fit gave
  // its bins (replay spread); added to n rms^2 by the criteria, so that a law whose replay
  // wanders (wide sigmas) is not ranked up by them. 0 = none.
  double model_error_penalty = 0.0;
};

enum class RankCriterion {
  kRms,         // weighted rms on the fitted data (the paper's criterion; the default)
  kHeldoutRms,  // weighted rms on the held-out sweeps (every law must have one)
  kAic,
  kAicc,
  kBic,
};
std::string_view CriterionName(RankCriterion c);  // "rms", "heldout_rms", "aic", "aicc", "bic"
bool ParseCriterion(std::string_view text, RankCriterion* c);

struct RankOptions {
  RankCriterion criterion = RankCriterion::kRms;
  // Two criterion values closer than this, relative to the larger, are a tie; ties are broken
  // by AIC, then by fewer parameters, then by input order. -
  double tie_tolerance = 1e-9;
  // The best law's weighted rms up to which it explains the data to within the noise (rms about
  // 1 is a fit to the noise; a little more is model error the sigmas' floors allow). Above it the
  // verdict says that no law explains the data and that the ranking is relative only. -
  double within_noise_rms = 2.0;
  // Above this the verdict says "far from" the noise. -
  double far_rms = 5.0;
  // When the first two laws are a nested pair (LawNests, one or two extra free parameters), the
  // likelihood ratio above which the wider law's extra parameter is needed: chi^2 with one
  // degree of freedom at 95 % (two: the same significance, NestedLrLimit). Below it the narrower law explains the data as well and is the
  // verdict's answer (parsimony), whichever of the two the criterion ranks first. -
  double nested_lr_limit = 3.84;
  // Where the misfit sits and its likely causes (misfit.h), written beside the ranking.
  MisfitOptions misfit;

  bool IsValid(std::string* why) const;
};

struct RankEntry {
  std::string law;
  int rank = 0;  // 1 = best; distinct ranks 1..N
  double rms = 0.0;
  std::optional<double> heldout_rms;
  double aic = 0.0, aicc = 0.0, bic = 0.0;  // aicc may be +infinity (n <= k + 1)
  double delta_aic = 0.0;                   // AIC - min AIC over the laws, >= 0
  double delta_bic = 0.0;                   // BIC - min BIC over the laws, >= 0
  double akaike_weight = 0.0;               // exp(-delta_aic/2) / sum, sums to 1 over the laws
  int n_residuals = 0, n_parameters = 0;
  bool converged = true;
  // -2 log L up to the constant shared by the laws: n rms^2 + model_error_penalty (what the
  // criteria add their penalties to). -
  double minus_2_log_l = 0.0;
};

// The likelihood-ratio test between the first two laws when one nests the other.
struct NestedTest {
  std::string narrower, wider;  // laws; wider with `parameter` fixed is narrower
  std::string parameter;        // the wider law's extra parameter as a user names it ("Cc")
  std::string symbol;           // ... as the verdict writes it ("C_c", "finite K_c")
  int degrees = 1;              // the wider law's extra free parameters
  double likelihood_ratio = 0.0;  // NestedLikelihoodRatio, -
  double limit = 3.84;            // NestedLrLimit(RankOptions::nested_lr_limit, degrees), -
  bool wider_needed = false;      // likelihood_ratio >= limit: the extra parameter is needed
  const std::string& Preferred() const { return wider_needed ? wider : narrower; }
};

// How well the best law explains the data, from its weighted rms (RankOptions).
enum class FitQuality {
  kWithinNoise,     // rms <= within_noise_rms: the ranking's evidence labels mean what they say
  kNotWithinNoise,  // within_noise_rms < rms <= far_rms
  kFarFromNoise,    // rms > far_rms
};
std::string_view FitQualityName(FitQuality q);  // "within the noise", "not within the noise", "far from the noise"

struct Ranking {
  RankCriterion criterion = RankCriterion::kRms;
  FitQuality quality = FitQuality::kWithinNoise;  // of entries[0]
  double within_noise_rms = 2.0, far_rms = 5.0;   // the thresholds used (RankOptions)
  // No law explains the data to within the noise: the order says which misfits less, not which
  // law is right, and no evidence label is given.
  bool RelativeOnly() const { return quality != FitQuality::kWithinNoise; }
  std::vector<RankEntry> entries;  // in rank order
  // The law the verdict names: entries[0], except that when the first two are a nested pair
  // (`nested`) it is the one the likelihood-ratio test prefers (the narrower one unless the
  // wider one's extra parameter is needed), even where the criterion ranks the other first.
  std::string best;
  // Set when the best law explains the data to within the noise and the first two laws are a
  // nested pair with one or two extra free parameters (LawNests).
  std::optional<NestedTest> nested;
  std::string verdict;             // one line, see Verdict()
  // Where each ranked law's misfit sits, in rank order: filled where the residuals are at hand
  // (AddRankingToResultJson, the report), empty from RankLaws alone.
  std::vector<MisfitAnalysis> misfit;
  // The misfit of `best` (the verdict's law; not always misfit.front(), see `nested`), else
  // misfit.front(); null when misfit is empty.
  const MisfitAnalysis* BestMisfit() const {
    for (const MisfitAnalysis& a : misfit)
      if (a.law == best) return &a;
    return misfit.empty() ? nullptr : &misfit.front();
  }
};

// Information criteria from the sum of squared weighted residuals (n rms^2).
double Aic(double sum_squares, int k);
double Aicc(double sum_squares, int k, int n);  // +infinity when n - k - 1 <= 0
double Bic(double sum_squares, int k, int n);

// Strength of evidence for a difference in AIC (or BIC) between two laws (docs/ranking.md):
// < 2 "inconclusive", < 6 "positive", < 10 "strong", otherwise "decisive".
std::string_view EvidenceLabel(double delta);

// Whether the law `wider` contains `narrower` as a special case or a limit, so that on the
// narrower law's data it fits at least as well with its extra parameters: Kelvin-Voigt with
// C_c = 0 is the piecewise law; in its stiff limit (K_c -> infinity with the damping ratio held,
// mu = 0) it is the rebound law, an impact whose restitution the damping ratio sets
// (docs/model.md), so there the two are one model.
bool LawNests(std::string_view wider, std::string_view narrower);
// The wider law's parameter that gives the narrower law: "Cc" (at 0), "Kc" (its stiff limit);
// empty when not nested.
std::string_view NestingParameter(std::string_view wider, std::string_view narrower);
// How the wider law becomes the narrower one, as the report writes it: "with C_c = 0",
// "in its stiff limit (K_c → ∞ at a fixed damping ratio, μ = 0)"; empty when not nested.
std::string_view NestingStatement(std::string_view wider, std::string_view narrower);
// The likelihood-ratio limit for `degrees` extra parameters at the significance that
// limit_one_degree has for one (3.84 -> 5.99 for two): chi^2 quantiles.
double NestedLrLimit(double limit_one_degree, int degrees);

// The likelihood ratio 2 (log L_wide - log L_narrow) from the -2 log L the criteria use
// (n rms^2 + model_error_penalty), divided by the wider fit's max(1, rms^2) (the scale of its
// intervals: a wider law that does not reach the noise has its ratio deflated by its misfit).
double NestedLikelihoodRatio(double minus_2_log_l_narrow, double minus_2_log_l_wide, double wide_rms);
double NestedLikelihoodRatio(const RankInput& narrower, const RankInput& wider);

// Ranks the fits. Fails (saying which law and field) on an empty list, a duplicate law, a
// negative or non-finite cost or rms, n_residuals < 1, n_parameters < 0, or a missing held-out
// rms when ranking by it.
bool RankLaws(const std::vector<RankInput>& fits, const RankOptions& options, Ranking* ranking,
              std::string* why);

// One line saying which law explains the data best and how strongly, e.g.
// "piecewise explains the data best: rms 1.02 vs rebound 3.40; AIC difference 310 — decisive".
// Adds the held-out rms when there is one, says so when AIC or BIC prefer another law, and when
// the best law's solver did not converge. When the best law's rms is above within_noise_rms:
// "no law explains the data to within the noise: the best, piecewise, misfits by 57.5 x the
// noise (weighted rms 57.5 vs rebound 58.4); the ranking is relative only (AIC difference 7100)".
// When the first two are a nested pair (Ranking::nested), the likelihood-ratio test decides:
// "piecewise explains the data best: kelvin-voigt's C_c does not improve the fit (likelihood
// ratio 0.8 < 3.84 for one extra parameter; rms 1.01 vs 1.01, AIC difference 1.2)", and the
// AIC comparison with the best law outside the pair follows.
std::string Verdict(const Ranking& ranking);


}  // namespace rubid
