// Whether the fits of one record tell the law that made it from the others (the confusion
// study of docs/uncertainty.md, "Confusion on DAQ-like records"): which law ranks first, the
// generating law's AIC lead over the best other law, and the told-apart criterion, in which a
// law that nests the generating one (Kelvin-Voigt with C_c = 0 is the piecewise law) is judged
// by a likelihood-ratio test instead of AIC (and Kelvin-Voigt in its stiff limit is the rebound law).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "rubid/fit/fit.h"
#include "rubid/rank/rank.h"

namespace rubid {

struct ConfusionOptions {
  // Told apart: the generating law's AIC lead over every law that does not nest it exceeds this. -
  double aic_lead = 10.0;
  // ... and against a law that nests it, the likelihood ratio stays below this: chi^2 with one
  // degree of freedom at 95 % (the nesting law's extra parameter is not needed; two extra:
  // the same significance, NestedLrLimit). -
  double nested_lr_limit = 3.84;
  RankOptions rank;  // "ranked first" by its criterion (weighted rms, the paper's, by default)
  bool IsValid(std::string* why) const;
};

// LawNests and NestedLikelihoodRatio: rubid/rank/rank.h (the ranking's verdict uses them too).

struct LawConfusion {
  std::string first;         // the law ranked first (ConfusionOptions::rank's criterion)
  // min over the other laws of AIC(other) - AIC(generating): > 0 where the generating law
  // leads them all; NaN where it is the only law. -
  double delta_aic = 0.0;
  // The likelihood ratio against the law nesting the generating one, NaN where none was fitted. -
  double nested_lr = 0.0;
  bool told_apart = false;
};

// The ranking's inputs of the laws that could be fitted (LawFit::ok), in fit order.
std::vector<RankInput> RankInputsOfFits(const std::vector<LawFit>& laws);

// Judges the fits of one record (the laws that could be fitted) against the generating law.
// Fails (saying why) when the ranking fails or the generating law is not among the fits.
bool JudgeConfusion(const std::vector<RankInput>& fits, const std::string& generating,
                    const ConfusionOptions& options, LawConfusion* out, std::string* why);

}  // namespace rubid
