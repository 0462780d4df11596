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
  std::string best;                // law of entries[0]
  std::string verdict;             // one line, see Verdict()
  // Where each ranked law's misfit sits, in rank order: filled where the residuals are at hand
  // (AddRankingToResultJson, the report), empty from RankLaws alone.
  std::vector<MisfitAnalysis> misfit;
};

// Information criteria from the sum of squared weighted residuals (n rms^2).
double Aic(double sum_squares, int k);
double Aicc(double sum_squares, int k, int n);  // +infinity when n - k - 1 <= 0
double Bic(double sum_squares, int k, int n);

// Strength of evidence for a difference in AIC (or BIC) between two laws (docs/ranking.md):
// < 2 "inconclusive", < 6 "positive", < 10 "strong", otherwise "decisive".
std::string_view EvidenceLabel(double delta);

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
std::string Verdict(const Ranking& ranking);


}  // namespace rubid
