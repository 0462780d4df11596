// The fit of one law, inside: the uncertainty at its result. The Wald covariance and the
// identifiability flags from the Jacobian, and the profile-likelihood intervals.
#pragma once

#include <vector>

#include "law_problem.h"

namespace rubid::internal {

// Covariance (ceres::Covariance, DENSE_SVD), correlation, singular values and the
// identifiability flags at internal x: fills fit->parameters with the free parameters'
// estimates, each with its interval or the reason it has none.
void Uncertainty(LawProblem& lp, const std::vector<double>& x, LawFit* fit);

// Profile-likelihood intervals of the parameters the config names, at internal xb: each holds
// one free parameter on a path out from the estimate and refits the others
// (include/rubid/fit/profile.h). A rugged profile makes its parameter not identifiable.
void Profiles(LawProblem& lp, const std::vector<FitSweep>& fitted, const std::vector<double>& xb,
              const ProgressFn& progress, LawFit* fit);

}  // namespace rubid::internal
