// The fit of one law, inside: leaving a side valley. Points cheaper than the polished result
// (a line scan of the contact parameters, a profile's lowest point) and the polish restarted
// from them.
#pragma once

#include <string>
#include <vector>

#include "law_problem.h"

namespace rubid::internal {

// Line scans of the contact parameters (Kc, Kh, Cc, nu, mu, hc_alpha) through internal xb, the
// others held (residuals only, in parallel): the cheapest point, if it beats xb's own replay
// cost by solver.contact_scan_margin; *gain is by how much.
bool ScanLowerPoint(LawProblem& lp, const std::vector<double>& xb, std::vector<double>* x,
                    double* gain);

// The profiles' lowest point, if its -log likelihood is below the fit's: the others refitted there, so a
// better start than the fit's. Returns its internal coordinates.
bool ProfileLowerPoint(const LawProblem& lp, const LawFit& fit, std::vector<double>* x);

// Polishes from internal x with the nuisance terms (noise bias, replay spread) recomputed
// there, and keeps the result when its -log likelihood is lower than the fit's (fit->cost,
// *xb updated); else the nuisance terms are put back. `what` says where x came from, for the
// progress line. True when *xb moved.
bool RestartFrom(LawProblem& lp, const std::vector<double>& x, const std::string& what,
                 const ProgressFn& progress, LawFit* fit, std::vector<double>* xb,
                 StartOutcome* outcome);

}  // namespace rubid::internal
