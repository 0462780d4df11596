// Profile-likelihood intervals (as pyPESTO and AMICI compute them for named parameters): one
// free parameter held at values stepping out from its estimate, every other free parameter
// refitted at each, until the cost has risen by the threshold. Unlike the Wald interval from
// the Jacobian at the optimum, it follows the cost where it is not quadratic (a flat or lopsided
// valley, as K_c's is where few bins rub), so an interval that the curvature makes too narrow
// shows.
#pragma once

#include <string>
#include <cstddef>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/fit/fit_data.h"
#include "rubid/fit/problem.h"

namespace rubid {

// One point of a profile: the parameter held at value, the others refitted.
struct ProfilePoint {
  double value = 0.0;       // SI
  double cost = 0.0;        // Ceres cost 0.5 sum rho(r^2) after the refit
  // cost + sum log sigma over the residuals: what the points are compared by, since with
  // ProfileOptions::own_nuisance each point has its own sigmas (NegLogLikelihood in fit/)
  double neg_log_likelihood = 0.0;
  double delta_chi2 = 0.0;  // 2 (-log likelihood - lowest of the profile) / scale
  bool converged = false;
  int iterations = 0;
  std::vector<double> others;  // SI, the refitted free parameters (LawFit::free_names order, the
                               // profiled one included at value)
};

struct ParameterProfile {
  std::string name;
  bool ok = false;           // the centre refit ran (the profile has a reference cost)
  std::string message;       // why not, or why a side stopped early
  double threshold = 3.84;   // delta chi2 that bounds the interval
  double scale = 1.0;        // chi2 / dof factor the cost rise is divided by (>= 1)
  double estimate = 0.0;     // SI: the fit's value, the profile's centre
  // The 95 % interval (SI): where delta_chi2 crosses the threshold, interpolated linearly in the
  // fitting coordinate between the last two points. Not found: the side reached the parameter's
  // bound or profile_max_steps first; lower/upper then hold the last value reached.
  double lower = 0.0, upper = 0.0;
  bool lower_found = false, upper_found = false;
  // A point with a lower cost than the centre: the fit had not found the minimum along this
  // parameter (its value then is not the profile's optimum, and the interval is about the
  // profile's lowest point).
  bool lower_cost_found = false;
  // A local minimum above the threshold, deeper than half the threshold below both its
  // neighbours: the cost has steps of the threshold's size along the parameter (bins that
  // change regime with it) and a valley outside the interval may reach below the threshold
  // between the points, so the interval cannot be trusted.
  bool rugged = false;
  double best_value = 0.0;   // SI: the parameter at the profile's lowest cost
  std::vector<ProfilePoint> points;  // ascending value, the centre included
  double wall_s = 0.0;
};

// Settings of one profile (from UncertaintySettings).
struct ProfileOptions {
  double threshold = 3.84;      // delta chi2: chi2(1) at 95 %
  int max_steps = 5;            // refits per side
  int max_iterations = 20;      // per refit
  // Bisections towards the crossing when a step lands past 1.5 x the threshold (a step in the
  // cost rather than a valley wall): each halves the uncertainty of that end.
  int refine = 2;
  double scale = 1.0;           // divides 2 x the cost rise (the fit's covariance scale)
  double first_step = 0.1;      // first step in the fitting coordinate (the Wald SE when known)
  int threads = 2;              // the two sides run in parallel
  // Points of a coarse scan over the parameter's whole range (evenly in the fitting
  // coordinate) outside the walked part: other valleys within the threshold join the interval,
  // a lower one shows as lower_cost_found. 0: none; periodic parameters are not scanned.
  int scan = 0;
  // Points of a local scan about the estimate, outside the walked part: local_scan / 2 on each
  // side, evenly out to +-local_span (fitting coordinate: log for log-scaled parameters), each
  // refitted from the centre. K_c's floor can be flat and bumpy over tens of % (chaotic and
  // jumping bins): the walk stops at the first bump past the threshold, the global scan's
  // points are a decade apart, and this sees the floor in between. 0: none.
  int local_scan = 0;
  double local_span = 0.2;
  // Each point's noise bias and replay spread recomputed at its warm start (the previous
  // point's refit, the parameter moved), not held from the estimate: a bin that is chaotic or
  // about to jump at that value gets its own model-error sigma there, so that the profile does
  // not step where the bins sensitive at the estimate are not the ones sensitive at the point.
  bool own_nuisance = false;
};

// The shape of a profile from its points (u ascending, the fitting coordinate; cost the refits'
// -log likelihood): delta chi2 = 2 (cost - lowest) / scale; the 95 % interval as the hull of the points within the
// threshold, each end interpolated linearly in u to the next point above it (not found: the
// outermost point is within the threshold); rugged: a local minimum outside the region within
// the threshold (delta chi2 at or above it) more than half the threshold below both neighbours:
// a valley between the points that may dip below the threshold unseen (one inside the region is
// part of the hull, so it does not make the interval untrustworthy); other_valley: a point above
// the threshold inside the interval.
struct ProfileShape {
  std::size_t lowest = 0;
  std::vector<double> delta_chi2;
  double lower = 0.0, upper = 0.0;  // in u
  bool lower_found = false, upper_found = false;
  bool rugged = false, other_valley = false;
};
ProfileShape ShapeOfProfile(const std::vector<double>& u, const std::vector<double>& cost,
                            double threshold, double scale);

// Profiles free parameter `name` of the law's problem at the fitted values `estimate` (SI, in
// the order of FreeParameters), the noise bias and replay spread computed at them and held
// along the profile (or, options.own_nuisance, recomputed at each point).
// false with *error for settings that do not allow it (name not free); a refit that fails ends
// its side (said in message).
bool ProfileParameter(const FitConfig& config, ContactLaw law, const std::vector<FitSweep>& fitted,
                      const std::vector<double>& estimate, const std::string& name,
                      const ProfileOptions& options, ParameterProfile* profile, std::string* error);

}  // namespace rubid
