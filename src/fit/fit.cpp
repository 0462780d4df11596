#include "rubid/fit/fit.h"

#include <gsl/gsl_qrng.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include "law_problem.h"
#include "parallel_for.h"
#include "restarts.h"
#include "rubid/util/format.h"
#include "uncertainty.h"

namespace rubid {

std::vector<std::vector<double>> SobolPoints(int dim, int n) {
  std::vector<std::vector<double>> out;
  if (dim < 1 || n < 1) return out;
  gsl_qrng* q = gsl_qrng_alloc(gsl_qrng_sobol, static_cast<unsigned>(dim));
  std::vector<double> p(dim);
  while (static_cast<int>(out.size()) < n) {
    gsl_qrng_get(q, p.data());
    bool origin = true;
    for (double v : p) origin = origin && v == 0.0;
    if (!origin) out.push_back(p);
  }
  gsl_qrng_free(q);
  return out;
}

const ParameterProfile* LawFit::FindProfile(const std::string& name) const {
  for (const ParameterProfile& p : profiles) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

namespace internal {
namespace {

// The settings the multistart's starts run under: the config's, with shooting "polish" the
// continuous replay (the polish and everything after it shoot).
FitConfig StartsConfig(const FitConfig& config) {
  FitConfig c = config;
  if (c.forward.shooting == Shooting::kPolish) c.forward.shooting = Shooting::kOff;
  return c;
}

// A start of the multistart: internal coordinates, and its Sobol point's screening rank.
struct Start {
  std::vector<double> x;
  int screen_rank = -1;
};

// The free parameters, their internal bounds and the sweep targets of the law; the configured
// start in internal coordinates.
bool SetUp(const FitConfig& config, ContactLaw law, const std::vector<FitSweep>& fitted,
           const std::vector<FitSweep>& heldout, LawProblem* lp, LawFit* fit,
           std::vector<double>* x0, std::string* error) {
  const std::string lname(LawName(law));
  std::string why;
  if (!config.IsValid(&why)) {
    *error = why;
    return false;
  }
  lp->config = &config;
  lp->law = law;
  if (!FreeParameters(config, law, fitted, &lp->free, &why)) {
    *error = lname + ": " + why;
    return false;
  }
  if (static_cast<int>(lp->free.size()) > kMaxFreeParameters) {
    *error = lname + ": more than " + std::to_string(kMaxFreeParameters) + " free parameters";
    return false;
  }
  lp->targets.resize(fitted.size());
  for (size_t s = 0; s < fitted.size(); ++s) {
    if (!fitted[s].IsValid(&why) || !MakeSweepTarget(config, law, fitted[s], &lp->targets[s], &why)) {
      *error = lname + ": sweep '" + fitted[s].name + "': " + why;
      return false;
    }
    fit->n_residuals += lp->targets[s].num_residuals();
  }
  lp->held.resize(heldout.size());
  for (size_t s = 0; s < heldout.size(); ++s) {
    if (!heldout[s].IsValid(&why) || !MakeSweepTarget(config, law, heldout[s], &lp->held[s], &why)) {
      *error = lname + ": held-out sweep '" + heldout[s].name + "': " + why;
      return false;
    }
  }
  fit->n_parameters = static_cast<int>(lp->free.size());
  for (const FreeParameter& f : lp->free) {
    fit->free_names.push_back(f.name);
    lp->lower_u.push_back(f.ToInternal(f.lower));
    lp->upper_u.push_back(f.ToInternal(f.upper));
    x0->push_back(f.ToInternal(f.start));
  }
  return true;
}

// The configured values, then Sobol points of the (internal) box: the first starts - 1, or
// with screening the starts - 1 of the first screen_points whose residual-only cost is lowest.
// A far start costs as many Jacobians as a near one and mostly ends in a local minimum (cost
// 1e4-1e5 against ~80 on the bundled sweeps); a residual costs a sixth of a Jacobian, so
// ranking many points by cost is cheap next to one wasted descent.
std::vector<Start> MakeStarts(LawProblem& lp, const std::vector<double>& x0,
                              const ProgressFn& progress, LawFit* fit) {
  const FitConfig& config = *lp.config;
  const int p = static_cast<int>(lp.free.size());
  const int n_sobol = config.starts - 1;
  const int n_screen = config.screen_points > 0 && n_sobol > 0
                           ? std::max(config.screen_points, n_sobol) : 0;
  std::vector<std::vector<double>> sobol;
  for (const auto& q : SobolPoints(p, n_screen > 0 ? n_screen : n_sobol)) {
    std::vector<double> x(p);
    for (int i = 0; i < p; ++i) x[i] = lp.lower_u[i] + q[i] * (lp.upper_u[i] - lp.lower_u[i]);
    sobol.push_back(x);
  }
  std::vector<Start> starts = {{x0, -1}};
  if (n_screen == 0) {
    for (const auto& x : sobol) starts.push_back({x, -1});
    return starts;
  }
  const Clock::time_point ts = Clock::now();
  std::vector<double> cost(sobol.size());
  ParallelFor(static_cast<int>(sobol.size()), config.threads,
              [&](int i) { cost[i] = ScreenCost(lp, sobol[i]); });
  std::vector<int> order(sobol.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cost[a] < cost[b]; });
  for (int k = 0; k < n_sobol; ++k) starts.push_back({sobol[order[k]], k});
  fit->timing.screen_s = Seconds(ts);
  fit->timing.screen_evaluations = static_cast<long>(sobol.size() * lp.targets.size());
  if (progress) {
    progress("fit " + lp.LawName() + ": screened " + std::to_string(sobol.size()) +
             " Sobol points by their residuals (costs " + FormatG(cost[order.front()], 4) +
             " to " + FormatG(cost[order.back()], 4) + "), starting from the " +
             std::to_string(n_sobol) + " cheapest");
  }
  return starts;
}

// Levenberg-Marquardt from every start, `threads` at a time. With start_iterations, every
// start stops early and only the best continues (PolishBest): most of a start's Jacobians go
// into creeping through the rugged bottom of its basin, which only the best start needs to do.
void RunStarts(LawProblem& lp, const std::vector<Start>& starts, const ProgressFn& progress,
               LawFit* fit) {
  const FitConfig& config = *lp.config;
  const int n = static_cast<int>(starts.size());
  const int workers = std::max(1, std::min(config.threads, n));
  const int ceres_threads = std::max(1, config.threads / workers);
  const int budget = config.solver.start_iterations > 0
                         ? std::min(config.solver.start_iterations, config.solver.max_iterations)
                         : config.solver.max_iterations;
  fit->starts.resize(n);
  std::mutex mutex;  // guards done, best and the progress line
  int done = 0;
  double best = -1.0;
  ParallelFor(n, workers, [&](int i) {
    StartOutcome o = RunStart(lp, i, starts[i].x, ceres_threads, budget);
    o.screen_rank = starts[i].screen_rank;
    std::lock_guard<std::mutex> lock(mutex);
    ++done;
    if (!o.failed && (best < 0 || o.cost < best)) best = o.cost;
    if (progress) {
      progress("fit " + lp.LawName() + ": start " + std::to_string(done) + "/" +
               std::to_string(n) + " done (" +
               (o.failed ? "failed"
                         : "cost " + FormatG(o.cost, 6) + ", " + std::to_string(o.iterations) +
                               " iterations" + (o.converged ? "" : ", not converged")) +
               "), best cost " + (best < 0 ? std::string("-") : FormatG(best, 6)));
    }
    fit->starts[i] = std::move(o);
  });
}

// The best start is the cheapest one whose result replays: Ceres can end a start where only
// its first evaluation (with derivatives) succeeded and every plain replay failed (the two
// paths differ, e.g. with closed_form), and then reports a usable solution. Such a start has
// no rms (its residuals cannot be computed); it is failed, and the next one is tried.
bool PickBestStart(const LawProblem& lp, const ProgressFn& progress, LawFit* fit,
                   std::vector<double>* xb) {
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(fit->starts.size()); ++i) {
    if (!fit->starts[i].failed) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return fit->starts[a].cost < fit->starts[b].cost;
  });
  for (int i : order) {
    StartOutcome& o = fit->starts[i];
    std::string w;
    *xb = lp.ToInternal(o.final);
    if (Replays(lp, *xb, &w)) {
      fit->best_start = i;
      fit->cost = o.cost;
      fit->converged = o.converged;
      return true;
    }
    o.failed = true;
    o.converged = false;
    o.message = "the replay at its result failed: " + w;
    if (progress) progress("fit " + lp.LawName() + ": start " + std::to_string(i + 1) + " failed: " + o.message);
  }
  fit->ok = false;
  fit->message = "every start failed";
  if (!fit->starts.empty() && !fit->starts[0].message.empty()) {
    fit->message += "; the first: " + fit->starts[0].message;
  }
  return false;
}

// The nuisance terms (noise bias, replay spread) recomputed at the best start, then
// Levenberg-Marquardt again from there to max_iterations. The replay's spread is computed only
// here, not at the starts: at a far start it would blank the bins chaotic there, not at the
// optimum.
void PolishBest(LawProblem& lp, const ProgressFn& progress, LawFit* fit, std::vector<double>* xb) {
  const FitConfig& config = *lp.config;
  const bool polish_shoots = config.forward.shooting == Shooting::kPolish;
  if (!(config.noise_bias || config.replay_spread_draws > 0 || config.solver.start_iterations > 0 ||
        polish_shoots)) {
    return;
  }
  UpdateNuisanceAt(lp, *xb, true);
  fit->polish = RunStart(lp, -1, *xb, config.threads, config.solver.max_iterations);
  fit->polished = true;
  std::string w;
  if (!fit->polish.failed && !Replays(lp, lp.ToInternal(fit->polish.final), &w)) {
    fit->polish.failed = true;
    fit->polish.message = "the replay at its result failed: " + w;
  }
  if (!fit->polish.failed) {
    fit->cost = fit->polish.cost;
    fit->converged = fit->polish.converged;
    *xb = lp.ToInternal(fit->polish.final);
  } else if (polish_shoots) {
    fit->cost = ScreenCost(lp, *xb);  // the start's cost was the continuous replay's
  }
  if (!progress) return;
  if (config.replay_spread_draws > 0) {
    size_t above = 0, bins = 0;
    for (const SweepTarget& t : lp.targets) {
      above += t.ModelErrorBins().size();
      bins += t.sigma.size() / std::max<size_t>(1, t.features.size());
    }
    progress("fit " + lp.LawName() + ": replay spread at the best start: " + std::to_string(above) +
             " of " + std::to_string(bins) + " bins carry a model-error sigma above the data's");
  }
  progress("fit " + lp.LawName() + ": " +
           (polish_shoots ? "polished the best start with each bin shot from the record's state"
            : config.noise_bias ? "polished the best start with the noise bias at it"
                                : "continued the best start") +
           ": " +
           (fit->polish.failed ? "failed (" + fit->polish.message + "), keeping the start"
                               : "cost " + FormatG(fit->cost, 6)));
}

// shooting = "polish": the best start polished with the shooting replay (lp's config) and with
// the continuous one, each with its own nuisance terms; the one of lower -2 log likelihood as
// the ranking counts it (no robust loss: sum r^2 + 2 sum log sigma, the replay spread included)
// is kept, and the fit goes on with that replay. The shooting nodes cannot be read on some
// records (a shaft floating in the dead band), and there the continuous replay fits.
void PolishWithEitherReplay(LawProblem& lp, const FitConfig& continuous, const ProgressFn& progress,
                            LawFit* fit, std::vector<double>* xb) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> x_start = *xb;
  const double start_cost = fit->cost;
  const bool start_converged = fit->converged;
  const std::vector<SweepTarget> start_targets = lp.targets, start_held = lp.held;
  PolishBest(lp, progress, fit, xb);
  const double shot_nll = fit->polish.failed ? inf : GaussianNegTwoLogLikelihood(lp, *xb);
  const FitConfig* shooting = lp.config;
  const LawFit shot = *fit;
  const std::vector<double> x_shot = *xb;
  const std::vector<SweepTarget> shot_targets = lp.targets, shot_held = lp.held;
  lp.config = &continuous;
  lp.targets = start_targets;
  lp.held = start_held;
  fit->cost = start_cost;
  fit->converged = start_converged;
  *xb = x_start;
  PolishBest(lp, progress, fit, xb);
  const double continuous_nll = fit->polish.failed ? inf : GaussianNegTwoLogLikelihood(lp, *xb);
  const bool keep_shooting = shot_nll <= continuous_nll;
  if (keep_shooting) {
    *fit = shot;
    *xb = x_shot;
    lp.config = shooting;
    lp.targets = shot_targets;
    lp.held = shot_held;
  } else {
    fit->shot_polish = shot.polish;
  }
  fit->shooting_kept = keep_shooting;
  if (progress) {
    progress("fit " + lp.LawName() + ": -2 log likelihood " + FormatG(shot_nll, 6) + " shot, " +
             FormatG(continuous_nll, 6) + " continuous: the fit goes on with the " +
             (fit->shooting_kept ? "shooting" : "continuous") + " replay");
  }
}

// Restarts from the contact-parameter line scans (restarts.h) while one finds a lower cost.
void ScanContactParameters(LawProblem& lp, const ProgressFn& progress, LawFit* fit,
                           std::vector<double>* xb) {
  for (int k = 0; k < lp.config->solver.contact_scan_restarts; ++k) {
    std::vector<double> x;
    double gain = 0.0;
    if (!ScanLowerPoint(lp, *xb, &x, &gain)) return;
    StartOutcome o;
    const bool moved = RestartFrom(
        lp, x, "a line scan of the contact parameters found a cost lower by " + FormatG(gain, 4),
        progress, fit, xb, &o);
    fit->scan_restarts.push_back(std::move(o));
    if (!moved) return;
  }
}

// A sweep's curves, residuals and misfits at internal xb.
SweepFit ScoreSweep(const LawProblem& lp, const SweepTarget& t, bool heldout,
                    const std::vector<double>& xb) {
  ForwardOptions fwd = lp.config->forward;
  fwd.orbit_revs = lp.config->orbit_revs;
  fwd.full_spectrum = true;
  SweepFit sf;
  sf.name = t.sweep->name;
  sf.heldout = heldout;
  sf.irregular_bins = t.irregular_bins();
  sf.sigma = t.sigma;
  sf.sigma_model = t.sigma_model;
  sf.model_error_bins = t.ModelErrorBins();
  std::string w;
  ForwardResult fr;
  sf.ok = EvaluateSweep(t, lp.free, xb.data(), fwd, &sf.residuals, &fr, &w);
  sf.message = w;
  sf.fitted = std::move(fr.features);
  sf.orbits = std::move(fr.orbits);
  sf.spectra = std::move(fr.spectra);
  if (!sf.ok) return sf;
  double s2 = 0.0;
  for (double r : sf.residuals) s2 += r * r;
  sf.rms = std::sqrt(s2 / std::max<size_t>(1, sf.residuals.size()));
  const size_t nf = t.features.size();
  sf.feature_rms.assign(nf, 0.0);
  for (size_t b = 0; b < sf.fitted.size(); ++b) {
    for (size_t f = 0; f < nf; ++f) {
      const double d = FeatureToUser(t.features[f], sf.residuals[b * nf + f] / t.scale[b * nf + f]);
      sf.feature_rms[f] += d * d;
    }
  }
  for (double& v : sf.feature_rms) v = std::sqrt(v / std::max<size_t>(1, sf.fitted.size()));
  return sf;
}

// Curves and residuals at internal xb, fitted and held-out sweeps alike; then the intervals.
void Score(LawProblem& lp, const std::vector<FitSweep>& fitted, const std::vector<double>& xb,
           const ProgressFn& progress, LawFit* fit) {
  fit->sweeps.clear();
  fit->parameters.clear();
  fit->profiles.clear();
  fit->singular_values.clear();
  fit->correlation.clear();
  fit->heldout_n_residuals = 0;
  fit->covariance_ok = false;
  fit->covariance_message.clear();
  double ss = 0.0, hss = 0.0;
  for (const SweepTarget& t : lp.targets) fit->sweeps.push_back(ScoreSweep(lp, t, false, xb));
  for (const SweepTarget& t : lp.held) {
    fit->sweeps.push_back(ScoreSweep(lp, t, true, xb));
    fit->heldout_n_residuals += t.num_residuals();
  }
  // A sweep that could not be replayed has no residuals: an rms over the others (or 0 over
  // none) would claim a fit that was never measured. NaN is written as null.
  bool fitted_ok = true, held_ok = true;
  for (const SweepFit& sf : fit->sweeps) {
    (sf.heldout ? held_ok : fitted_ok) &= sf.ok;
    if (!sf.ok) continue;
    double s2 = 0.0;  // per sweep, then summed: the rounding of the rms does not change
    for (double r : sf.residuals) s2 += r * r;
    (sf.heldout ? hss : ss) += s2;
  }
  fit->rms = fitted_ok ? std::sqrt(ss / std::max(1, fit->n_residuals))
                       : std::numeric_limits<double>::quiet_NaN();
  if (!lp.held.empty()) {
    fit->heldout_rms = held_ok ? std::sqrt(hss / std::max(1, fit->heldout_n_residuals))
                               : std::numeric_limits<double>::quiet_NaN();
  }
  Uncertainty(lp, xb, fit);
  fit->model_error_penalty = 0.0;
  for (const SweepTarget& t : lp.targets) {
    for (size_t i = 0; i < t.sigma.size(); ++i) {
      fit->model_error_penalty += 2.0 * std::log(t.sigma[i] / t.sigma_data[i]);
    }
  }
  Profiles(lp, fitted, xb, progress, fit);
}

// A profile that finds a lower cost than the fit's restarts the polish there, and the scoring
// is redone at the new optimum.
void RestartFromProfiles(LawProblem& lp, const std::vector<FitSweep>& fitted,
                         const ProgressFn& progress, LawFit* fit, std::vector<double>* xb) {
  for (int k = 0; k < lp.config->uncertainty.profile_restarts; ++k) {
    std::vector<double> x;
    if (!ProfileLowerPoint(lp, *fit, &x)) return;
    StartOutcome o;
    const bool moved = RestartFrom(lp, x, "a profile found a lower cost", progress, fit, xb, &o);
    fit->profile_restarts.push_back(std::move(o));
    if (!moved) return;
    Score(lp, fitted, *xb, progress, fit);
  }
}

// Iterations of a rescue or cross-law descent (SolverSettings::rescue_iterations).
int RescueBudget(const SolverSettings& s) {
  return s.rescue_iterations > 0 ? std::min(s.rescue_iterations, s.max_iterations) : s.max_iterations;
}

// The rescue's points: rescue_points Sobol points of the box past those the starts used, the
// cheapest rescue_starts of them by residual-only cost (points whose replay fails left out).
std::vector<std::vector<double>> RescuePoints(LawProblem& lp, std::vector<double>* screened) {
  const SolverSettings& s = lp.config->solver;
  const int p = static_cast<int>(lp.free.size());
  const int used = std::max(lp.config->starts - 1, lp.config->screen_points);
  const std::vector<std::vector<double>> unit = SobolPoints(p, used + s.rescue_points);
  std::vector<std::vector<double>> points;
  for (size_t k = used; k < unit.size(); ++k) {
    std::vector<double> x(p);
    for (int i = 0; i < p; ++i) x[i] = lp.lower_u[i] + unit[k][i] * (lp.upper_u[i] - lp.lower_u[i]);
    points.push_back(std::move(x));
  }
  std::vector<double> cost(points.size());
  ParallelFor(static_cast<int>(points.size()), lp.config->threads,
              [&](int k) { cost[k] = ScreenCost(lp, points[k]); });
  std::vector<int> order(points.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cost[a] < cost[b]; });
  std::vector<std::vector<double>> best;
  for (int k : order) {
    if (static_cast<int>(best.size()) == s.rescue_starts || !std::isfinite(cost[k])) break;
    best.push_back(points[k]);
    screened->push_back(cost[k]);
  }
  return best;
}

// A fit still above the noise (weighted rms > uncertainty.max_rms) after the polish, the scans
// and the profile restarts has descended, from every start,
// onto a branch the record is not on: on a record that starts from rest in a transient, with a
// dead band wider than e, the replay may float in the band or whirl on the large orbit, and
// which one it takes depends on all parameters at once (calibration record 9: all 4 starts end
// at e on its lower bound, K_c and mu on their upper bounds, rms 64). Further Sobol points of
// the box (past those the starts used), costed by residuals alone; descents from the cheapest,
// each polished and kept by -log likelihood; then the scans again from a new point. It
// runs after the profiles, whose restarts rescue other such fits from nearer (calibration
// record 23: the K_c profile's lowest point, rms 33 -> 1.3), and costs nothing on a fit that
// reaches the noise. True when *xb moved.
bool RescueAboveNoise(LawProblem& lp, const ProgressFn& progress, LawFit* fit,
                      std::vector<double>* xb) {
  const FitConfig& config = *lp.config;
  const SolverSettings& s = config.solver;
  if (s.rescue_points < 1 || s.rescue_starts < 1 || fit->rms <= config.uncertainty.max_rms) {
    return false;
  }
  std::vector<double> screened;
  const std::vector<std::vector<double>> points = RescuePoints(lp, &screened);
  const int n = static_cast<int>(points.size());
  // Descended as the multistart's starts are, in parallel, with the nuisance terms as they are
  // (the replay spread at a far point would blank the bins chaotic there, not at its minimum);
  // each for rescue_iterations; only a descent that ends below the fit's cost, comparable under
  // the same terms, is polished on with the terms recomputed (RestartFrom): a fit above the
  // noise because its law does not explain the data (rebound on the bundled piecewise sweeps)
  // pays two short descents (15 iterations each, instead of 33 and 40 to convergence).
  const int workers = std::max(1, std::min(config.threads, n));
  const int budget = RescueBudget(s);
  std::vector<StartOutcome> d(n);
  ParallelFor(n, workers, [&](int k) {
    d[k] = RunStart(lp, -1, points[k], std::max(1, config.threads / workers), budget);
  });
  bool moved = false;
  for (int k = 0; k < n; ++k) {
    const std::string what = "above the noise (weighted rms " + FormatG(fit->rms, 3) + " > " +
                             FormatG(config.uncertainty.max_rms, 3) + "): the " + std::to_string(k + 1) +
                             ". cheapest of " + std::to_string(s.rescue_points) +
                             " screened Sobol points (cost " + FormatG(screened[k], 4) +
                             ") descended to cost " +
                             (d[k].failed ? std::string("- (failed)") : FormatG(d[k].cost, 6));
    const bool lower = !d[k].failed && d[k].cost < fit->cost;
    fit->rescue_restarts.push_back(d[k]);
    if (!lower) {
      if (progress) progress("fit " + lp.LawName() + ": " + what + ", not below the fit's cost " + FormatG(fit->cost, 6));
      continue;
    }
    StartOutcome o;
    moved |= RestartFrom(lp, lp.ToInternal(d[k].final), what, progress, fit, xb, &o);
    fit->rescue_restarts.push_back(std::move(o));
  }
  if (moved) ScanContactParameters(lp, progress, fit, xb);
  return moved;
}

// Fixed parameters the law has, from the first sweep's model (m, c, k, d from the files).
void AddFixedParameters(const LawProblem& lp, LawFit* fit) {
  Model base = lp.targets.front().base;  // FindParameter takes a model it may write
  for (const std::string& name : ParameterNames()) {
    if (!LawHasParameter(lp.law, name)) continue;
    bool is_free = false;
    for (const FreeParameter& f : lp.free) is_free = is_free || f.name == name;
    if (is_free) continue;
    ParameterEstimate e;
    e.name = name;
    e.unit = std::string(ParameterUnit(name));
    e.value = *FindParameter(base, name);
    e.reason = LawUsesParameter(*lp.config, lp.law, name) ? "fixed" : "fixed (no effect in this law)";
    if (name == "d" || name == "m" || name == "c" || name == "k") {
      if (!lp.config->parameters.at(name).value) e.reason = "fixed (from the files; the first sweep's value)";
    }
    fit->parameters.push_back(e);
  }
}

// The value of the named parameter in a fit's estimates; nullptr where it is not among them.
const ParameterEstimate* Estimate(const LawFit& fit, const std::string& name) {
  for (const ParameterEstimate& e : fit.parameters) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

// fit's estimate in lp's internal coordinates, and the seed: those of the parameters `from`
// frees too replaced by from's (inside the bounds). False where fit lacks an estimate.
bool CrossLawSeed(const LawProblem& lp, const LawFit& fit, const LawFit& from,
                  std::vector<double>* xb, std::vector<double>* seed) {
  xb->clear();
  seed->clear();
  for (size_t i = 0; i < lp.free.size(); ++i) {
    const FreeParameter& f = lp.free[i];
    const ParameterEstimate* own = Estimate(fit, f.name);
    if (!own) return false;
    xb->push_back(f.ToInternal(own->value));
    const bool shared = std::find(from.free_names.begin(), from.free_names.end(), f.name) !=
                        from.free_names.end();
    const ParameterEstimate* other = shared ? Estimate(from, f.name) : nullptr;
    double u = other ? f.ToInternal(other->value) : xb->back();
    if (!f.periodic) u = std::clamp(u, lp.lower_u[i], lp.upper_u[i]);
    seed->push_back(u);
  }
  return true;
}

// lp's evaluation counters and the wall time since t0 added to fit's timing (FitLaw starts
// from zero; a cross-law restart adds its own).
void AddTiming(const LawProblem& lp, Clock::time_point t0, LawFit* fit) {
  fit->timing.wall_s += Seconds(t0);
  fit->timing.residual_evaluations += lp.counters.residual_evaluations;
  fit->timing.jacobian_evaluations += lp.counters.jacobian_evaluations;
  fit->timing.failed_evaluations += lp.counters.failures;
  fit->timing.dropped_bins += lp.counters.dropped_bins;
  fit->timing.residual_s += lp.counters.residual_ns * 1e-9;
  fit->timing.jacobian_s += lp.counters.jacobian_ns * 1e-9;
}


}  // namespace
}  // namespace internal

bool FitLaw(const FitConfig& config, ContactLaw law, const std::vector<FitSweep>& fitted,
            const std::vector<FitSweep>& heldout, const ProgressFn& progress, LawFit* fit,
            std::string* error) {
  using namespace internal;
  const Clock::time_point t0 = Clock::now();
  *fit = LawFit{};
  fit->law = law;
  LawProblem lp;
  std::vector<double> x0;
  if (!SetUp(config, law, fitted, heldout, &lp, fit, &x0, error)) return false;
  const FitConfig starts_config = StartsConfig(config);
  lp.config = &starts_config;
  // Probe-noise bias of the measured features at the configured start (refined at the best
  // start); a start that cannot be simulated leaves it 0 until then.
  UpdateNuisanceAt(lp, x0, false);
  RunStarts(lp, MakeStarts(lp, x0, progress, fit), progress, fit);
  std::vector<double> xb;
  if (PickBestStart(lp, progress, fit, &xb)) {
    fit->ok = true;
    lp.config = &config;
    if (config.forward.shooting == Shooting::kPolish) {
      PolishWithEitherReplay(lp, starts_config, progress, fit, &xb);
    } else {
      PolishBest(lp, progress, fit, &xb);
      fit->shooting_kept = config.forward.shooting == Shooting::kBins;
    }
    ScanContactParameters(lp, progress, fit, &xb);
    Score(lp, fitted, xb, progress, fit);
    RestartFromProfiles(lp, fitted, progress, fit, &xb);
    if (RescueAboveNoise(lp, progress, fit, &xb)) {
      Score(lp, fitted, xb, progress, fit);
      RestartFromProfiles(lp, fitted, progress, fit, &xb);
    }
  }
  AddFixedParameters(lp, fit);
  AddTiming(lp, t0, fit);
  return true;
}

const LawFit* CrossLawSource(const std::vector<LawFit>& laws, const LawFit& fit, double ratio) {
  if (ratio <= 0.0 || !fit.ok || !std::isfinite(fit.rms)) return nullptr;
  const LawFit* best = nullptr;
  for (const LawFit& other : laws) {
    if (other.law == fit.law || !other.ok || !std::isfinite(other.rms)) continue;
    if (!best || other.rms < best->rms) best = &other;
  }
  return best && fit.rms > ratio * best->rms ? best : nullptr;
}

// As the rescue (RescueAboveNoise): a descent under the nuisance terms at the fit's estimate,
// for rescue_iterations; polished on (RestartFrom) only when it ends below the fit's cost
// there; then the scans, the scoring and the profiles again.
bool ReseedFromLaw(const FitConfig& config, const std::vector<FitSweep>& fitted,
                   const std::vector<FitSweep>& heldout, const LawFit& from,
                   const ProgressFn& progress, LawFit* fit, std::string* error) {
  using namespace internal;
  const Clock::time_point t0 = Clock::now();
  LawProblem lp;
  LawFit scratch;
  std::vector<double> x0, xb, seed;
  if (!SetUp(config, fit->law, fitted, heldout, &lp, &scratch, &x0, error)) return false;
  if (!CrossLawSeed(lp, *fit, from, &xb, &seed) || seed == xb) return true;
  UpdateNuisanceAt(lp, xb, true);
  LawFit here = *fit;  // its cost under the terms recomputed at its estimate
  here.cost = ScreenCost(lp, xb);
  const SolverSettings& s = config.solver;
  const int budget = RescueBudget(s);
  StartOutcome d = RunStart(lp, -1, seed, config.threads, budget);
  const std::string what = "weighted rms " + FormatG(fit->rms, 3) + " > " +
                           FormatG(s.cross_law_ratio, 3) + " x " + std::string(LawName(from.law)) +
                           "'s " + FormatG(from.rms, 3) + ": a descent from " +
                           std::string(LawName(from.law)) + "'s estimates ended at cost " +
                           (d.failed ? std::string("- (failed)") : FormatG(d.cost, 6));
  d.message = "from " + std::string(LawName(from.law)) + "'s estimates" +
              (d.message.empty() ? "" : "; " + d.message);
  const bool lower = !d.failed && d.cost < here.cost;
  const std::vector<double> end = lp.ToInternal(d.final);
  fit->cross_law_restarts.push_back(std::move(d));
  bool moved = false;
  if (lower) {
    StartOutcome o;
    moved = RestartFrom(lp, end, what, progress, &here, &xb, &o);
    fit->cross_law_restarts.push_back(std::move(o));
  } else if (progress) {
    progress("fit " + lp.LawName() + ": " + what + ", not below the fit's cost " + FormatG(here.cost, 6));
  }
  if (moved) {
    // Kept only where the ranking's -2 log likelihood (sum r^2 + the replay spread's penalty)
    // falls too: the polish keeps by the robust cost's, and a restart for the ranking's sake
    // must not leave the law ranked worse than it was.
    LawFit kept = *fit;
    kept.cost = here.cost;
    kept.converged = here.converged;
    ScanContactParameters(lp, progress, &kept, &xb);
    Score(lp, fitted, xb, progress, &kept);
    RestartFromProfiles(lp, fitted, progress, &kept, &xb);
    AddFixedParameters(lp, &kept);
    auto ranked = [](const LawFit& f) { return f.n_residuals * f.rms * f.rms + f.model_error_penalty; };
    if (std::isfinite(kept.rms) && ranked(kept) < ranked(*fit)) {
      *fit = std::move(kept);
    } else {
      fit->cross_law_restarts.back().message += "; not kept: the ranking's -2 log likelihood " +
                                                FormatG(ranked(*fit), 6) + " -> " + FormatG(ranked(kept), 6);
      if (progress) progress("fit " + lp.LawName() + ": " + fit->cross_law_restarts.back().message);
    }
  }
  AddTiming(lp, t0, fit);
  return true;
}

}  // namespace rubid
