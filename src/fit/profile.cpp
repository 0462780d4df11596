#include "rubid/fit/profile.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "fit/cost.h"
#include "parallel_for.h"

namespace rubid {
namespace {

struct ProfileProblem {
  const FitConfig* config = nullptr;
  std::vector<FreeParameter> free;
  std::vector<SweepTarget> targets;
  std::vector<double> lower_u, upper_u;
  int index = -1;  // the profiled parameter
  EvaluationCounters counters;
};

double SumLogSigma(const std::vector<SweepTarget>& targets) {
  double v = 0.0;
  for (const SweepTarget& t : targets) {
    for (double s : t.sigma) v += std::log(s);
  }
  return v;
}

// Refits every free parameter but the profiled one (held at x[index]) from x, with the sweeps'
// targets (their sigmas and noise bias; own: first recomputed at x, as a restart recomputes
// them at its start). On success x holds the refit and point its cost and -log likelihood.
// threads: Ceres threads over the sweeps (the centre runs alone; the two walks run side by side
// with one each).
bool Refit(ProfileProblem& pp, std::vector<SweepTarget>& targets, bool own, int max_iterations,
           std::vector<double>* x, ProfilePoint* point, std::string* why, int threads = 1) {
  const int p = static_cast<int>(pp.free.size());
  if (own) {
    for (SweepTarget& t : targets) UpdateNuisance(*pp.config, pp.free, x->data(), &t);
  }
  StartLog log;
  ceres::Problem problem;
  for (const SweepTarget& t : targets) {
    problem.AddResidualBlock(NewSweepCost(&t, &pp.free, pp.config->forward,
                                          pp.config->derivatives, &pp.counters, &log),
                             nullptr, x->data());  // the loss acts per bin, inside
  }
  if (p > 1) {
    problem.SetManifold(x->data(), new ceres::SubsetManifold(p, {pp.index}));
    for (int i = 0; i < p; ++i) {
      if (i == pp.index || pp.free[i].periodic) continue;
      problem.SetParameterLowerBound(x->data(), i, pp.lower_u[i]);
      problem.SetParameterUpperBound(x->data(), i, pp.upper_u[i]);
    }
  } else {
    problem.SetParameterBlockConstant(x->data());
  }
  const ceres::Solver::Options opt =
      LevenbergMarquardtOptions(pp.config->solver, max_iterations, threads);
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  if (!summary.IsSolutionUsable() || !(summary.final_cost >= 0)) {
    *why = log.last_failure.empty() ? summary.message : log.last_failure;
    return false;
  }
  point->value = pp.free[pp.index].FromInternal((*x)[pp.index]);
  point->cost = summary.final_cost;
  point->neg_log_likelihood = summary.final_cost + SumLogSigma(targets);
  point->converged = summary.termination_type == ceres::CONVERGENCE;
  point->iterations = summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  point->others.clear();
  for (int i = 0; i < p; ++i) point->others.push_back(pp.free[i].FromInternal((*x)[i]));
  return true;
}

struct Side {
  std::vector<std::pair<double, ProfilePoint>> points;  // (internal coordinate, point)
  std::string message;
};

// Steps from the centre in direction dir (+1, -1) until the rise of -log likelihood passes the
// threshold, a bound is reached, max_steps are done or a refit fails. Each refit starts from the
// previous point's parameters (a continuation), so it needs few iterations.
void Walk(ProfileProblem& pp, const ProfileOptions& o, const std::vector<double>& centre,
          double centre_cost, int dir, Side* side) {
  const FreeParameter& f = pp.free[pp.index];
  // With own_nuisance, this side's own copy (the sides run in parallel); else read in place.
  std::vector<SweepTarget> own;
  std::vector<SweepTarget>& targets = o.own_nuisance ? (own = pp.targets) : pp.targets;
  const double u0 = centre[pp.index];
  std::vector<double> x = centre;
  double h = o.first_step;
  for (int step = 0; step < o.max_steps; ++step) {
    double u = x[pp.index] + dir * h;
    bool at_bound = false;
    if (!f.periodic) {
      if (u <= pp.lower_u[pp.index]) u = pp.lower_u[pp.index], at_bound = true;
      if (u >= pp.upper_u[pp.index]) u = pp.upper_u[pp.index], at_bound = true;
    }
    if (at_bound && std::abs(u - x[pp.index]) < 1e-12) {
      side->message = "reached its " + std::string(dir < 0 ? "lower" : "upper") + " bound";
      return;
    }
    std::vector<double> trial = x;
    trial[pp.index] = u;
    ProfilePoint pt;
    std::string why;
    if (!Refit(pp, targets, o.own_nuisance, o.max_iterations, &trial, &pt, &why)) {
      side->message = "the refit at " + f.name + " = " + std::to_string(f.FromInternal(u)) +
                      " failed: " + why;
      return;
    }
    const double delta = 2.0 * (pt.neg_log_likelihood - centre_cost) / o.scale;
    side->points.push_back({u, pt});
    if (delta >= o.threshold) {
      // Far past the threshold in one step: the cost is not quadratic here (where a bin starts
      // or stops rubbing it steps by tens), and a straight line from the last point would put
      // the end anywhere in between. Bisect towards the crossing, each refit warm from the last
      // point below it.
      double below = x[pp.index], above = u, d_above = delta;
      for (int r = 0; r < o.refine && d_above > 1.5 * o.threshold; ++r) {
        std::vector<double> mid = x;
        mid[pp.index] = 0.5 * (below + above);
        ProfilePoint q;
        if (!Refit(pp, targets, o.own_nuisance, o.max_iterations, &mid, &q, &why)) break;
        const double dq = 2.0 * (q.neg_log_likelihood - centre_cost) / o.scale;
        side->points.push_back({mid[pp.index], q});
        if (dq >= o.threshold) {
          above = mid[pp.index];
          d_above = dq;
        } else {
          below = mid[pp.index];
          x = mid;
        }
      }
      return;
    }
    x = trial;
    if (at_bound) {
      side->message = "reached its " + std::string(dir < 0 ? "lower" : "upper") + " bound";
      return;
    }
    // Next step: where a quadratic through the centre and this point reaches the threshold
    // (with 20 % to spare), at least half and at most twice the distance covered so far.
    const double dist = std::abs(u - u0);
    const double a = std::max(delta, 1e-3 * o.threshold) / (dist * dist);
    const double target = std::sqrt(1.2 * o.threshold / a);
    h = std::clamp(target - dist, 0.5 * dist, 2.0 * dist);
  }
  side->message = "not reached within " + std::to_string(o.max_steps) + " steps";
}

// A coarse scan of the parameter's whole range outside the walked part: o.scan points evenly
// spaced in the fitting coordinate, each the others refitted from the centre's. A weakly
// identified parameter (K_c where few bins rub) can have other valleys within the threshold,
// which the walk from the estimate never reaches; they belong in the interval.
// With o.local_scan, also points about the centre out to +-o.local_span (ProfileOptions).
std::vector<std::pair<double, ProfilePoint>> Scan(ProfileProblem& pp, const ProfileOptions& o,
                                                  const std::vector<double>& centre,
                                                  double walked_lo, double walked_hi) {
  std::vector<std::pair<double, ProfilePoint>> out;
  const int k = pp.index;
  if (pp.free[k].periodic) return out;
  std::vector<double> us;
  for (int i = 0; i < o.scan; ++i) {
    const double u = pp.lower_u[k] + (pp.upper_u[k] - pp.lower_u[k]) * (i + 0.5) / o.scan;
    if (u < walked_lo || u > walked_hi) us.push_back(u);
  }
  const int side = o.local_scan / 2;
  for (int i = 1; i <= side; ++i) {
    for (int dir : {-1, +1}) {
      const double u = centre[k] + dir * o.local_span * i / side;
      if (u > pp.lower_u[k] && u < pp.upper_u[k] && (u < walked_lo || u > walked_hi)) us.push_back(u);
    }
  }
  if (us.empty()) return out;
  std::vector<ProfilePoint> pts(us.size());
  std::vector<char> ok(us.size(), 0);
  ParallelFor(static_cast<int>(us.size()), o.threads, [&](int i) {
    std::vector<double> x = centre;
    x[k] = us[i];
    std::string why;
    std::vector<SweepTarget> own;
    std::vector<SweepTarget>& targets = o.own_nuisance ? (own = pp.targets) : pp.targets;
    ok[i] = Refit(pp, targets, o.own_nuisance, o.max_iterations, &x, &pts[i], &why);
  });
  for (size_t i = 0; i < us.size(); ++i) {
    if (ok[i]) out.push_back({us[i], pts[i]});
  }
  return out;
}

}  // namespace

ProfileShape ShapeOfProfile(const std::vector<double>& u, const std::vector<double>& cost,
                            double threshold, double scale) {
  ProfileShape s;
  const size_t n = u.size();
  if (n == 0 || cost.size() != n) return s;
  for (size_t i = 0; i < n; ++i) s.lowest = cost[i] < cost[s.lowest] ? i : s.lowest;
  for (size_t i = 0; i < n; ++i) s.delta_chi2.push_back(2.0 * (cost[i] - cost[s.lowest]) / scale);
  const std::vector<double>& d = s.delta_chi2;
  // From the outermost point below the threshold on each side of the lowest to its neighbour
  // above: the hull of the region within the threshold (a two-valley profile: the first crossing
  // from the lowest point would hold only the valley the fit happened to end in).
  auto crossing = [&](int dir, double* end, bool* found) {
    size_t i = s.lowest;
    for (size_t k = 0; k < n; ++k) {
      if (d[k] < threshold && (dir < 0 ? k < i : k > i)) i = k;
    }
    for (size_t k = std::min(i, s.lowest); k <= std::max(i, s.lowest); ++k) {
      s.other_valley = s.other_valley || d[k] >= threshold;
    }
    if ((dir < 0 && i == 0) || (dir > 0 && i + 1 >= n)) {
      *end = u[i];
      *found = false;
      return;
    }
    const size_t j = dir < 0 ? i - 1 : i + 1;
    const double w = d[j] > d[i] ? (threshold - d[i]) / (d[j] - d[i]) : 1.0;
    *end = u[i] + w * (u[j] - u[i]);
    *found = true;
  };
  crossing(-1, &s.lower, &s.lower_found);
  crossing(+1, &s.upper, &s.upper_found);
  for (size_t i = 1; i + 1 < n; ++i) {
    const double deep = d[i] + 0.5 * threshold;
    s.rugged = s.rugged || (d[i] >= threshold && deep < d[i - 1] && deep < d[i + 1]);
  }
  return s;
}

bool ProfileParameter(const FitConfig& config, ContactLaw law, const std::vector<FitSweep>& fitted,
                      const std::vector<double>& estimate, const std::string& name,
                      const ProfileOptions& options, ParameterProfile* profile,
                      std::string* error) {
  const auto t0 = std::chrono::steady_clock::now();
  *profile = ParameterProfile{};
  profile->name = name;
  profile->threshold = options.threshold;
  profile->scale = std::max(1.0, options.scale);
  ProfileOptions o = options;
  o.scale = profile->scale;
  ProfileProblem pp;
  pp.config = &config;
  std::string why;
  if (!FreeParameters(config, law, fitted, &pp.free, &why)) {
    *error = why;
    return false;
  }
  const int p = static_cast<int>(pp.free.size());
  for (int i = 0; i < p; ++i) {
    if (pp.free[i].name == name) pp.index = i;
    pp.lower_u.push_back(pp.free[i].ToInternal(pp.free[i].lower));
    pp.upper_u.push_back(pp.free[i].ToInternal(pp.free[i].upper));
  }
  if (pp.index < 0) {
    *error = "profile: '" + name + "' is not a free parameter of " + std::string(LawName(law));
    return false;
  }
  if (static_cast<int>(estimate.size()) != p) {
    *error = "profile: " + std::to_string(estimate.size()) + " values for " + std::to_string(p) +
             " free parameters";
    return false;
  }
  std::vector<double> x(p);
  for (int i = 0; i < p; ++i) x[i] = pp.free[i].ToInternal(estimate[i]);
  pp.targets.resize(fitted.size());
  for (size_t s = 0; s < fitted.size(); ++s) {
    if (!MakeSweepTarget(config, law, fitted[s], &pp.targets[s], &why)) {
      *error = "profile: sweep '" + fitted[s].name + "': " + why;
      return false;
    }
    // The probe-noise bias and the replay spread at the estimate, held along the profile (as the fit's polish holds it
    // at the best start): the profile then moves the model only.
    UpdateNuisance(config, pp.free, x.data(), &pp.targets[s]);
  }
  profile->estimate = estimate[pp.index];
  o.first_step = options.first_step > 0 ? options.first_step : 0.1;

  // The centre: the others refitted with the parameter at its estimate (the reference cost).
  ProfilePoint centre;
  std::vector<double> xc = x;
  // The nuisance is already the estimate's (above).
  if (!Refit(pp, pp.targets, false, o.max_iterations, &xc, &centre, &why, std::max(1, o.threads))) {
    profile->message = "the refit at the estimate failed: " + why;
    profile->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return true;
  }
  profile->ok = true;
  Side down, up;
  ParallelFor(2, o.threads, [&](int i) {  // the two walks, down and up
    Walk(pp, o, xc, centre.neg_log_likelihood, i == 0 ? -1 : +1, i == 0 ? &down : &up);
  });

  // All points in ascending order of the fitting coordinate; delta chi2 from the lowest cost.
  std::vector<std::pair<double, ProfilePoint>> all = down.points;
  all.push_back({xc[pp.index], centre});
  all.insert(all.end(), up.points.begin(), up.points.end());
  double walked_lo = xc[pp.index], walked_hi = xc[pp.index];
  for (const auto& [u, pt] : all) walked_lo = std::min(walked_lo, u), walked_hi = std::max(walked_hi, u);
  const std::vector<std::pair<double, ProfilePoint>> scanned = Scan(pp, o, xc, walked_lo, walked_hi);
  all.insert(all.end(), scanned.begin(), scanned.end());
  std::sort(all.begin(), all.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<double> us, costs;
  for (const auto& [u, pt] : all) us.push_back(u), costs.push_back(pt.neg_log_likelihood);
  const ProfileShape shape = ShapeOfProfile(us, costs, o.threshold, o.scale);
  const size_t best = shape.lowest;
  // A lower cost than the centre's by more than 1 % of the threshold: the fit stopped short.
  profile->lower_cost_found =
      2.0 * (centre.neg_log_likelihood - costs[best]) / o.scale > 0.01 * o.threshold;
  profile->best_value = all[best].second.value;
  for (size_t i = 0; i < all.size(); ++i) all[i].second.delta_chi2 = shape.delta_chi2[i];
  const FreeParameter& f = pp.free[pp.index];
  // The interval holds the estimate it is reported with, also where a lower valley was found
  // that the fit's restart did not keep (fit.cpp, RestartFromProfile).
  profile->lower = f.FromInternal(std::min(shape.lower, xc[pp.index]));
  profile->upper = f.FromInternal(std::max(shape.upper, xc[pp.index]));
  profile->lower_found = shape.lower_found, profile->upper_found = shape.upper_found;
  profile->rugged = shape.rugged;
  const bool other_valley = shape.other_valley;
  std::string msg;
  if (!profile->lower_found) msg += "lower end " + (down.message.empty() ? "not reached" : down.message);
  if (!profile->upper_found) {
    msg += std::string(msg.empty() ? "" : "; ") + "upper end " +
           (up.message.empty() ? "not reached" : up.message);
  }
  if (profile->rugged) {
    msg += std::string(msg.empty() ? "" : "; ") + "the profile is rugged (a local minimum " +
           "above the threshold, deeper than half the threshold below its neighbours): a " +
           "valley outside the interval may reach below the threshold, so the interval is not " +
           "trusted";
  }
  if (other_valley) {
    msg += std::string(msg.empty() ? "" : "; ") + "the profile has more than one valley within " +
           "the threshold: the interval spans them";
  }
  if (profile->lower_cost_found) {
    // best_value says where (the caller formats it in its units).
    msg += std::string(msg.empty() ? "" : "; ") + "the profile found a lower cost than the fit's " +
           "(the fit had not reached the minimum along " + name + ")";
  }
  profile->message = msg;
  for (auto& [u, pt] : all) profile->points.push_back(pt);
  profile->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

}  // namespace rubid
