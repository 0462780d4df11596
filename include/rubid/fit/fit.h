// Identification: Levenberg-Marquardt with bounds (Ceres) from a multistart over the bounds,
// then the uncertainty at the best start (ceres::Covariance, DENSE_SVD) and the parameters the
// data cannot determine, each named with the reason.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rubid/features/full_spectrum.h"
#include "rubid/fit/config.h"
#include "rubid/fit/fit_data.h"
#include "rubid/fit/problem.h"
#include "rubid/fit/profile.h"

namespace rubid {

// One start of the multistart.
struct StartOutcome {
  int index = 0;
  std::vector<double> initial, final;  // SI, in the order of LawFit::free_names
  double initial_cost = -1.0, cost = -1.0;  // Ceres cost 0.5 sum rho(r^2); -1: not evaluated
  // With screen_points: the rank of its Sobol point's residual-only cost among the screened
  // points (0: the cheapest); -1: not screened (the configured start, or screening off).
  int screen_rank = -1;
  int iterations = 0;
  bool converged = false;  // Ceres reported CONVERGENCE (a tolerance was met)
  bool failed = false;     // no usable result (the start's simulation failed, ...)
  std::string termination; // Ceres' message
  std::string message;     // for failures and failed steps: the simulation's last message
  long failed_evaluations = 0;
  double time_s = 0.0;
};

// An estimate (SI). Non-identifiable parameters keep their value (the curves need it) but no
// standard error or interval: the reason says why.
struct ParameterEstimate {
  std::string name, unit;
  bool free = false;
  double value = 0.0;
  double std_error = -1.0;        // -1: none (fixed, or not identifiable)
  double ci_lower = 0.0, ci_upper = 0.0;  // 95 % interval (log scale: exp of the log interval)
  bool ci_clipped = false;        // the interval reached past a bound and was cut there
  bool identifiable = false;      // free, with a usable standard error
  std::string reason;             // why not (or "fixed")
  double lower = 0.0, upper = 0.0;  // bounds of a free parameter
  bool log_scale = false;
};

// A sweep at the best parameters.
struct SweepFit {
  std::string name;
  bool heldout = false;
  bool ok = false;
  std::string message;             // the simulation's, when !ok
  std::vector<Features> fitted;    // per bin
  std::vector<SynchronousRecord> orbits;  // per bin: the last orbit_revs revolutions
  std::vector<FullSpectrum> spectra;      // per bin (fit.h5; empty when the replay failed)
  std::vector<double> residuals;   // weighted, per (bin, feature)
  std::vector<double> sigma;       // per (bin, feature), SI: the sigma the residual is divided by
  std::vector<double> sigma_model; // per (bin, feature), SI: its replay-spread part
  std::vector<int> model_error_bins;  // bins where it exceeds the data's sigma in some feature
  double rms = 0.0;                // sqrt(mean of residual^2)
  std::vector<double> feature_rms; // per feature, in user units (um, deg): unweighted misfit
  int derivatives_dropped_bins = 0; // bins whose derivatives the chaos guard dropped at the best
  int irregular_bins = 0;           // bins whose measured motion is irregular (no derivatives)
};

struct FitTiming {
  double wall_s = 0.0;
  long residual_evaluations = 0, jacobian_evaluations = 0, failed_evaluations = 0;
  long dropped_bins = 0;  // bins whose derivatives the chaos guard dropped, over all Jacobians
  double residual_s = 0.0, jacobian_s = 0.0;  // wall time inside each kind, summed over threads
  double screen_s = 0.0;     // wall time of the screening (screen_points), its simulations
  long screen_evaluations = 0;  // are counted among the residual evaluations too
};

struct LawFit {
  const ParameterProfile* FindProfile(const std::string& name) const;
  ContactLaw law = ContactLaw::kPiecewiseLinear;
  bool ok = false;                 // at least one start gave a result
  std::string message;             // when !ok: why
  std::vector<std::string> free_names;
  std::vector<ParameterEstimate> parameters;  // free ones (config order), then the fixed ones
  double cost = 0.0;               // best start's Ceres cost
  double rms = 0.0;                // sqrt(sum r^2 / n) over the fitted sweeps
  // 2 sum log(sigma / sigma_data) over the fitted residuals: what the replay spread's wider
  // sigmas cost in -2 log likelihood (0 without spread); the ranking adds it to sum r^2.
  double model_error_penalty = 0.0;
  int n_residuals = 0, n_parameters = 0;
  bool converged = false;          // the best start converged
  int best_start = -1;
  std::vector<StartOutcome> starts;
  // With noise_bias: the bias recomputed at the best start, then Levenberg-Marquardt again from
  // there (index -1 when not run); with solver.start_iterations: the best start continued to
  // max_iterations. Its result is the fit's.
  StartOutcome polish;
  bool polished = false;
  // shooting = "polish": the best start is polished with either replay, and false here where the
  // continuous polish reached the lower -log likelihood (a record whose nodes the estimate cannot
  // read, as a shaft floating in the dead band): the shooting polish is then in shot_polish, and
  // the fit went on with the continuous replay (its polish in polish). True with "bins".
  bool shooting_kept = false;
  StartOutcome shot_polish;
  // Polishes restarted from a profile's lower point (UncertaintySettings::profile_restarts),
  // in order; the last accepted one is the fit's result.
  std::vector<StartOutcome> profile_restarts;
  // Polishes restarted from a contact-parameter line scan's lower point
  // (SolverSettings::contact_scan_points), in order, before the intervals.
  std::vector<StartOutcome> scan_restarts;
  // The rescue (SolverSettings::rescue_points) of a fit above the noise: each descent from a
  // screened Sobol point, then its polish when the descent ended below the fit's cost; in order.
  std::vector<StartOutcome> rescue_restarts;
  // The descent from another law's estimates (SolverSettings::cross_law_ratio; its message
  // names the law), then its polish when the descent ended below the fit's cost.
  std::vector<StartOutcome> cross_law_restarts;
  bool covariance_ok = false;
  std::string covariance_message;
  double covariance_scale = 1.0;   // chi2 / dof multiplier applied (>= 1), or 1
  std::vector<std::vector<double>> correlation;  // free x free (internal coordinates)
  std::vector<double> singular_values;           // of the weighted Jacobian, descending
  // Profile-likelihood intervals of the parameters uncertainty.profile names (those this law
  // frees), at the best start.
  std::vector<ParameterProfile> profiles;
  std::vector<SweepFit> sweeps;    // fitted sweeps, then held-out ones
  double heldout_rms = -1.0;       // -1: no held-out sweep
  int heldout_n_residuals = 0;
  FitTiming timing;
};

// Called with one line of progress (starts done, best cost so far); may be empty.
using ProgressFn = std::function<void(const std::string&)>;

// Fits one law to the fitted sweeps (scored on the held-out ones). Returns false only for
// problems found before any simulation (bad settings for these data); failures of the fit
// itself (every start failed) give true with fit->ok = false and the reason.
bool FitLaw(const FitConfig& config, ContactLaw law, const std::vector<FitSweep>& fitted,
            const std::vector<FitSweep>& heldout, const ProgressFn& progress, LawFit* fit,
            std::string* error);

// The law among `laws` (not fit's own, fitted) of the lowest weighted rms, when fit's exceeds
// ratio x that (SolverSettings::cross_law_ratio); nullptr otherwise or with ratio 0.
const LawFit* CrossLawSource(const std::vector<LawFit>& laws, const LawFit& fit, double ratio);

// One more descent of fit's law from `from`'s estimates of the parameters both free, the others
// at fit's (SolverSettings::cross_law_ratio), kept by -log likelihood; fit is rescored (its
// intervals and profiles too) where it moved. False only for bad settings, as FitLaw.
bool ReseedFromLaw(const FitConfig& config, const std::vector<FitSweep>& fitted,
                   const std::vector<FitSweep>& heldout, const LawFit& from,
                   const ProgressFn& progress, LawFit* fit, std::string* error);

// n points of the dim-dimensional Sobol sequence (GSL) in [0, 1)^dim, skipping the origin.
std::vector<std::vector<double>> SobolPoints(int dim, int n);

}  // namespace rubid
