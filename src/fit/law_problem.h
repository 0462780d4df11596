// The fit of one law, inside: the problem its starts, polishes and restarts share, and the
// operations on it (a residual-only cost, a Levenberg-Marquardt run, the Jacobian, the nuisance
// terms, the likelihood). FitLaw (fit.cpp) strings them into its steps.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <chrono>
#include <string>
#include <vector>

#include "fit/cost.h"
#include "rubid/fit/fit.h"

namespace rubid::internal {

using Clock = std::chrono::steady_clock;
inline double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Everything one law's starts share (read-only during the solves; the nuisance terms of the
// targets change only between them).
struct LawProblem {
  const FitConfig* config = nullptr;
  ContactLaw law = ContactLaw::kPiecewiseLinear;
  std::vector<FreeParameter> free;
  std::vector<SweepTarget> targets;      // fitted sweeps
  std::vector<SweepTarget> held;         // held-out sweeps: scored at the result, never fitted
  std::vector<double> lower_u, upper_u;  // internal bounds
  EvaluationCounters counters;

  std::vector<double> ToInternal(const std::vector<double>& si) const;
  std::string LawName() const;
};

// Ceres' cost 0.5 sum over bins of rho(|r_bin|^2) at x, from residuals alone (no
// derivatives: a sixth of a Jacobian's price); +inf where a simulation fails, so that such a
// point ranks last. Its simulations count among the residual evaluations.
double ScreenCost(LawProblem& lp, const std::vector<double>& x);

// One residual block per fitted sweep over the one parameter block x (the loss acts per bin,
// inside the cost); with bounds, the internal bounds of the non-periodic parameters.
void AddSweepResiduals(LawProblem& lp, std::vector<double>& x, StartLog* log, bool bounds,
                       ceres::Problem* problem);

// Levenberg-Marquardt from internal x; index -1 for a polish or restart.
StartOutcome RunStart(LawProblem& lp, int index, std::vector<double> x, int ceres_threads,
                      int max_iterations);

// Dense weighted Jacobian at x (residuals x free, sweeps stacked), loss not applied; the bins
// whose derivatives the chaos guard dropped, per sweep.
bool Jacobian(LawProblem& lp, const std::vector<double>& x, Eigen::MatrixXd* J,
              std::vector<int>* dropped, std::string* why);

// Every fitted sweep replays at internal x (the value path; the Jet path can differ).
bool Replays(const LawProblem& lp, const std::vector<double>& x, std::string* why);

// The nuisance terms of every target, fitted and held out, at internal x: the probe-noise bias
// and, with spread, the replay's own spread (model-error sigma). The sweeps in parallel.
void UpdateNuisanceAt(LawProblem& lp, const std::vector<double>& x, bool spread);

// -log likelihood up to a constant: the cost plus the log of each residual's sigma, so that
// points whose replay spreads differ (model-error sigma, ComputeReplaySpread) compare fairly.
double NegLogLikelihood(const LawProblem& lp, double cost);

// The ranking's -2 log likelihood at internal x, up to a constant: the sum of the squared
// weighted residuals (no robust loss) plus 2 sum log sigma; +inf where a replay fails.
double GaussianNegTwoLogLikelihood(LawProblem& lp, const std::vector<double>& x);

}  // namespace rubid::internal
