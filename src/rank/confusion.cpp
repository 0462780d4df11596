#include "rubid/rank/confusion.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rubid {

bool ConfusionOptions::IsValid(std::string* why) const {
  if (!(aic_lead >= 0) || !std::isfinite(aic_lead)) {
    if (why) *why = "ConfusionOptions: aic_lead must be a finite number >= 0";
    return false;
  }
  if (!(nested_lr_limit > 0) || !std::isfinite(nested_lr_limit)) {
    if (why) *why = "ConfusionOptions: nested_lr_limit must be a finite number > 0";
    return false;
  }
  return rank.IsValid(why);
}

std::vector<RankInput> RankInputsOfFits(const std::vector<LawFit>& laws) {
  std::vector<RankInput> in;
  for (const LawFit& f : laws) {
    if (!f.ok) continue;
    in.push_back({std::string(LawName(f.law)), f.cost, f.n_residuals, f.n_parameters, f.rms,
                  std::nullopt, f.converged, f.model_error_penalty});
  }
  return in;
}

bool JudgeConfusion(const std::vector<RankInput>& fits, const std::string& generating,
                    const ConfusionOptions& options, LawConfusion* out, std::string* why) {
  if (!options.IsValid(why)) return false;
  const auto gen = std::find_if(fits.begin(), fits.end(), [&](const RankInput& f) { return f.law == generating; });
  if (gen == fits.end()) {
    if (why) *why = "the generating law " + generating + " has no fit to judge";
    return false;
  }
  Ranking ranking;
  if (!RankLaws(fits, options.rank, &ranking, why)) return false;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  LawConfusion c;
  c.first = ranking.entries.front().law;  // ranked first by the criterion (best may be the nested answer)
  c.delta_aic = nan;
  c.nested_lr = nan;
  c.told_apart = true;
  double aic_gen = 0.0;
  for (const RankEntry& e : ranking.entries) aic_gen = e.law == generating ? e.aic : aic_gen;
  for (const RankEntry& e : ranking.entries) {
    if (e.law == generating) continue;
    const double lead = e.aic - aic_gen;
    c.delta_aic = std::isnan(c.delta_aic) ? lead : std::min(c.delta_aic, lead);
    if (LawNests(e.law, generating)) {
      const auto w = std::find_if(fits.begin(), fits.end(), [&](const RankInput& f) { return f.law == e.law; });
      c.nested_lr = NestedLikelihoodRatio(*gen, *w);
      const int degrees = std::max(1, w->n_parameters - gen->n_parameters);
      if (!(c.nested_lr < NestedLrLimit(options.nested_lr_limit, degrees))) c.told_apart = false;
    } else if (!(lead > options.aic_lead)) {
      c.told_apart = false;
    }
  }
  *out = c;
  return true;
}

}  // namespace rubid
