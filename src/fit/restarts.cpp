#include "restarts.h"

#include <algorithm>

#include "parallel_for.h"
#include "rubid/util/format.h"

namespace rubid::internal {
namespace {

// Contact parameters: along these the cost has basins far apart (K_c, K_h, C_c a decade and
// more; nu, mu between regimes of the impacts), as the confusion study's fits showed.
bool IsContactParameter(const std::string& name) {
  return name == "Kc" || name == "Kh" || name == "Cc" || name == "nu" || name == "mu" ||
         name == "hc_alpha";
}

}  // namespace

bool ScanLowerPoint(LawProblem& lp, const std::vector<double>& xb, std::vector<double>* x,
                    double* gain) {
  const int n = lp.config->solver.contact_scan_points;
  if (n < 2) return false;
  std::vector<std::vector<double>> points;
  for (size_t i = 0; i < lp.free.size(); ++i) {
    if (!IsContactParameter(lp.free[i].name) || lp.free[i].periodic) continue;
    for (int k = 0; k < n; ++k) {
      std::vector<double> q = xb;
      q[i] = lp.lower_u[i] + (lp.upper_u[i] - lp.lower_u[i]) * k / (n - 1);
      points.push_back(std::move(q));
    }
  }
  if (points.empty()) return false;
  std::vector<double> cost(points.size());
  ParallelFor(static_cast<int>(points.size()), lp.config->threads,
              [&](int k) { cost[k] = ScreenCost(lp, points[k]); });
  const double at = ScreenCost(lp, xb);
  const size_t best = std::min_element(cost.begin(), cost.end()) - cost.begin();
  if (!(cost[best] < at - lp.config->solver.contact_scan_margin)) return false;
  *x = points[best];
  *gain = at - cost[best];
  return true;
}

bool ProfileLowerPoint(const LawProblem& lp, const LawFit& fit, std::vector<double>* x) {
  // With each point's own sigmas (profile_own_spread) the points and the fit compare by -log
  // likelihood; held ones, by cost (the restart then compares by -log likelihood itself).
  const bool own = lp.config->uncertainty.profile_own_spread;
  auto value = [own](const ProfilePoint& pt) { return own ? pt.neg_log_likelihood : pt.cost; };
  const ProfilePoint* best = nullptr;
  for (const ParameterProfile& pr : fit.profiles) {
    if (!pr.lower_cost_found) continue;
    for (const ProfilePoint& pt : pr.points) {
      if (pt.others.size() == lp.free.size() && (!best || value(pt) < value(*best))) best = &pt;
    }
  }
  const double fit_value = own ? NegLogLikelihood(lp, fit.cost) : fit.cost;
  if (!best || !(value(*best) < fit_value)) return false;
  *x = lp.ToInternal(best->others);
  return true;
}

bool RestartFrom(LawProblem& lp, const std::vector<double>& x, const std::string& what,
                 const ProgressFn& progress, LawFit* fit, std::vector<double>* xb,
                 StartOutcome* outcome) {
  const double before = NegLogLikelihood(lp, fit->cost);
  const std::vector<SweepTarget> saved_targets = lp.targets, saved_held = lp.held;
  UpdateNuisanceAt(lp, x, true);
  StartOutcome o = RunStart(lp, -1, x, lp.config->threads, lp.config->solver.max_iterations);
  const std::vector<double> xo = lp.ToInternal(o.final);
  std::string why;
  const bool ok = !o.failed && Replays(lp, xo, &why);
  const double after = ok ? NegLogLikelihood(lp, o.cost) : before;
  const bool better = ok && after < before;
  if (progress) {
    progress("fit " + lp.LawName() + ": " + what + "; polished from there: " +
             (ok ? "cost " + FormatG(o.cost, 6) : "failed") + ", " +
             (better ? "kept (-log likelihood " + FormatG(before, 6) + " -> " +
                           FormatG(after, 6) + ")"
                     : "not kept"));
  }
  *outcome = std::move(o);
  if (!better) {
    lp.targets = saved_targets;
    lp.held = saved_held;
    return false;
  }
  fit->cost = outcome->cost;
  fit->converged = outcome->converged;
  *xb = xo;
  return true;
}

}  // namespace rubid::internal
