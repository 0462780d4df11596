#include "rubid/fit/coverage.h"

#include <cmath>

#include "rubid/fit/profile.h"
#include "rubid/util/units.h"

namespace rubid {

bool ParameterInterval(const LawFit& fit, const ParameterEstimate& p, double* lower, double* upper) {
  *lower = p.ci_lower;
  *upper = p.ci_upper;
  const ParameterProfile* pr = fit.FindProfile(p.name);
  if (!pr || !pr->lower_found || !pr->upper_found) return false;
  *lower = pr->lower, *upper = pr->upper;
  return true;
}

bool IntervalHoldsTruth(const LawFit& fit, const ParameterEstimate& p, double truth) {
  double lo = 0, hi = 0;
  ParameterInterval(fit, p, &lo, &hi);
  if (p.name == "beta") truth = p.value + std::remainder(truth - p.value, 2 * kPi);
  return lo <= truth && truth <= hi;
}

}  // namespace rubid
