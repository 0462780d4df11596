// What to fit and how: the fit configuration (a TOML file in fits/, overridden by the command
// line). Every setting and its default is documented in docs/fit-config.md. Contradictions are
// refused before any work, each with its own message.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rubid/fit/bin_loss.h"
#include "rubid/fit/bin_selection.h"
#include "rubid/fit/fit_data.h"
#include "rubid/fit/forward.h"
#include "rubid/model/model.h"

namespace rubid {

std::string_view LossName(LossKind loss);  // "trivial", "huber", "cauchy"
enum class Derivatives { kAutomatic, kNumeric };
std::string_view DerivativesName(Derivatives d);  // "automatic", "numeric"

// One model parameter: its value (fixed value, or start value when free) and its bounds.
struct ParameterSetting {
  std::optional<double> value;  // SI; absent: the model default, or the file's (m, c, k, d)
  double lower = 0.0;           // SI bounds of a free parameter
  double upper = 0.0;
  bool value_given = false;     // the config or --set gave a value (for "no law has it")
  bool in_config = false;       // a [parameters.NAME] block sets it (for the note when unused)
};

// Defaults per parameter (value absent for m, c, k, d: they come from each sweep's file).
ParameterSetting DefaultParameterSetting(const std::string& name);
// Fitting scale: positive parameters in log(value + offset); mu, nu, beta linear.
bool ParameterIsLog(const std::string& name, double* offset_si);

// A residual feature: (model - measured) / sigma, times sqrt(weight), per speed bin.
struct FeatureSetting {
  std::string name;        // pp_x, pp_y, mean_x, mean_y, amp_1x_x, amp_1x_y, phase_1x_x,
                           // phase_1x_y, amp_2x_x, amp_2x_y, amp_half_x, amp_half_y
  double weight = 1.0;
  bool sigma_auto = true;  // sigma from the sweep's probe-noise estimate (see docs)
  double sigma = 0.0;      // given sigma, SI (m, or deg for phases)
  double floor = 0.0;      // lower limit of sigma, SI (m or deg): model error the noise misses
};
// The default floor of a feature: 0.5 um for amplitudes, 1 deg for phases.
double DefaultSigmaFloor(const std::string& feature);
// FitConfig's defaults: every parameter's setting, the pk-pk features with their floors.
std::map<std::string, ParameterSetting> DefaultParameterSettings();
std::vector<FeatureSetting> DefaultFeatureSettings();

struct SolverSettings {
  int max_iterations = 50;             // Levenberg-Marquardt iterations per start
  // > 0: each start of the multistart runs at most this many iterations, and only the best
  // then continues (as the polish, up to max_iterations). 0: every start runs to the end.
  int start_iterations = 0;
  double function_tolerance = 1e-6;    // relative cost decrease that counts as converged
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;   // relative step (internal coordinates)
  double initial_trust_region_radius = 1e3;
  bool bounds_line_search = false;     // Ceres' line search along the projected step at bounds
  // Line scans of the contact parameters (Kc, Kh, Cc, nu, mu, hc_alpha) at the polished point:
  // this many residual-only replays evenly spaced over each one's range (fitting coordinate),
  // the others held. Their cost has basins a decade apart that a local descent cannot leave;
  // a point cheaper than the polish by more than contact_scan_margin restarts it there. 0 = off.
  int contact_scan_points = 12;
  double contact_scan_margin = 1.0;    // cost (half the delta chi2) a scan point must gain
  int contact_scan_restarts = 2;       // restarts from the scans at most
  // A fit still above the noise after the polish and the scans (its cost says the weighted rms
  // exceeds uncertainty.max_rms: the descents ended on a branch the record is not on) screens
  // this many further Sobol points of the box by residuals and restarts the polish from the
  // rescue_starts cheapest, each kept when its -log likelihood is lower. 0 = off.
  int rescue_points = 32;
  int rescue_starts = 2;
  // Iterations of each rescue descent; only one that ends below the fit's cost is polished on
  // to max_iterations (a law that cannot explain the data pays little). 0: max_iterations.
  int rescue_iterations = 15;
  // A law whose weighted rms exceeds this x the lowest of the other laws' descends once more
  // (rescue_iterations, then polished on when it ends lower) from that law's estimates of the
  // parameters both free (e, beta, db; K_c, mu where both have them), its own as they are; kept
  // by -log likelihood. The generating law of a confusion record that stopped short of the noise
  // where another law reached it is the case. 0 = off; otherwise >= 1.
  double cross_law_ratio = 0.0;
};

struct UncertaintySettings {
  bool scale_by_residual = true;       // multiply the covariance by max(1, chi2 / dof)
  double max_relative_stderr = 0.5;    // flag when stderr / |value| exceeds this
  double null_space_tolerance = 1e-5;  // flag directions with singular value / largest below this
  double null_space_share = 0.3;       // ... for parameters whose weight in them exceeds this
  double bound_tolerance = 1e-3;       // fraction of the (internal) range: "on a bound"
  // A fit whose weighted rms exceeds this has not reached the noise (a wrong minimum, or a law
  // that does not explain the data): its parameters are not flagged identifiable, whatever
  // their covariance, since an interval about a wrong minimum would hold nothing.
  double max_rms = 3.0;
  // Profile-likelihood intervals (pyPESTO/AMICI style) for these free parameters, at the best
  // start of each law that frees them: the parameter held at values stepping out from its
  // estimate, the other free ones refitted at each, until 2 x the cost has risen by
  // profile_threshold x the covariance scale (chi2 / dof, as for the Wald interval).
  std::vector<std::string> profile;
  double profile_threshold = 3.84;     // delta chi2 of the interval: chi2(1) at 95 %
  int profile_max_steps = 5;           // refits per side before an end counts as not found
  int profile_max_iterations = 20;     // Levenberg-Marquardt iterations per refit (warm start)
  int profile_refine = 2;              // bisections toward an end a step overshot (0: none)
  // A profile point with a lower cost than the fit's means the fit stopped in a side valley:
  // the polish restarts from that point (the nuisance terms recomputed there) and, if it ends
  // lower, the intervals are redone at the new optimum; at most this many times (0: never).
  int profile_restarts = 2;
  int profile_scan = 8;                // points of a coarse scan of the whole range (profile.h)
  // Points of a local scan about the estimate (profile.h); 0: none. Off by default: on the
  // calibration study it did not raise K_c's coverage (74 % against 75 %, docs/uncertainty.md).
  int profile_local_scan = 0;
  double profile_local_span = 0.2;     // its half-width, fitting coordinate (log K_c: +-22 %)
  // Each profile point's nuisance terms (noise bias, replay spread) recomputed at its warm start
  // and the points compared by -log likelihood (cost + sum log sigma), as the restarts are;
  // false: those at the estimate held along the whole profile.
  bool profile_own_spread = false;
};

struct FitConfig {
  std::string source;                   // the config file ("" = built-in defaults)
  std::vector<std::string> data;        // measurement stores (paths resolved against source)
  std::vector<std::string> sweeps;      // sweep names to fit; empty = all but the held-out
  std::vector<std::string> heldout;     // sweep names scored at the fit, never fitted
  std::vector<ContactLaw> laws = {ContactLaw::kPiecewiseLinear};
  std::vector<std::string> free = {"e", "beta", "db", "Kc", "mu"};
  std::map<std::string, ParameterSetting> parameters = DefaultParameterSettings();  // every ParameterNames() entry
  bool rebound_friction = false;        // rebound law: friction impulse (then mu acts in it)
  std::vector<FeatureSetting> features = DefaultFeatureSettings();  // pp_x, pp_y
  LossKind loss = LossKind::kTrivial;
  double loss_scale = 3.0;              // residual (in sigma) where a robust loss bends
  int starts = 8;                       // multistart: the given start, then a Sobol sample
  int threads = 2;                      // starts in parallel
  // Screening of the multistart: this many Sobol points (at least starts - 1) are costed by
  // residuals alone (no derivatives, in `threads` threads), and Levenberg-Marquardt starts from
  // the configured values and the starts - 1 cheapest of them. 0 = off: the first starts - 1
  // Sobol points, whatever their cost.
  int screen_points = 0;
  Derivatives derivatives = Derivatives::kAutomatic;
  SolverSettings solver;
  UncertaintySettings uncertainty;
  // Start state, settle revs, integrator. The replay starts where each record starts (linear +
  // settle for a sweep without raw data).
  ForwardOptions forward = [] {
    ForwardOptions f;
    f.start = StartState::kMeasured;
    return f;
  }();
  BinSelectionSettings bins;            // speed ranges, excluded speeds, non-stationary bins
  int speed_smoothing_revs = 5;         // binning of the reduction (see BinningOptions)
  int min_revs_per_bin = 3;
  int orbit_revs = 2;                   // fitted orbits kept per bin in fit.h5
  bool noise_bias = true;               // add the probe noise's mean effect to model features
  int noise_bias_draws = 16;            // noise draws averaged for it
  // Model-error sigma per bin: the spread of the model's features over this many replays with e
  // and beta perturbed by replay_spread_perturbation (relative, rad), added in quadrature to the
  // data's sigma; computed at the start and at the best start, held along each descent. Bins
  // whose replay amplifies rounding (chaos, a branch about to jump) lose their grip. 0 = off.
  int replay_spread_draws = 4;
  double replay_spread_perturbation = 1e-6;
  // A bin whose measured pk-pk scatters from revolution to revolution by more than this times
  // what the probe noise explains (sqrt(2) x noise) is irregular (rubbing that never settles):
  // its residuals count, its derivatives (erratic there) do not. 0 = off. Needs raw channels.
  double irregular_scatter = 3.0;

  // Settings checked without data: each contradiction with its own message.
  bool IsValid(std::string* why) const;
};

// FitConfig{}: the defaults every setting documents (docs/fit-config.md); a file or the flags
// change them from there.
FitConfig DefaultFitConfig();
// The default configuration file, fits/rk4.toml as it was when rubid was built (CMake embeds
// it): what `rubid fit` fits outside the rubid folder, and `rubid fit --print-config` prints.
std::string_view BuiltinFitConfigText();
// It, parsed; source "built-in fits/rk4.toml", data paths as written (relative to fits/).
bool LoadBuiltinFitConfig(FitConfig* config, std::string* error);
// Reads a TOML fit config over the defaults. Errors name the file, the line and the key.
bool LoadFitConfig(const std::string& path, FitConfig* config, std::string* error);
// The same from text (name stands for the file in messages; data paths are taken as given).
bool ParseFitConfig(const std::string& text, const std::string& name, FitConfig* config,
                    std::string* error);

// One parameter setting as the command line gives it (--set, --vary, FitOverrides::sets):
// NAME=VALUE with units ("36um", "1.5deg", "2000k": a multiple of the shaft stiffness k) and,
// where bounds are allowed, NAME.lower=VALUE and NAME.upper=VALUE; rebound_friction=0/1/true/false.
struct ParameterAssignment {
  std::string name;             // a ParameterNames() entry, or "rebound_friction"
  std::string field = "value";  // "value", "lower", "upper"
  double value = 0.0;           // SI; rebound_friction: 1 (with friction) or 0
};
struct AssignmentRules {
  bool bounds = false;            // NAME.lower / NAME.upper accepted
  std::optional<ContactLaw> law;  // refuse a parameter (and rebound_friction) this law lacks
  double k = Model{}.k;           // N/m, for values given as multiples of k
};
// False with why (not naming the setting: the caller names its flag and the text) on a text
// without '=', an unknown parameter or field, a parameter the law lacks, or a bad value.
bool ParseParameterAssignment(const std::string& text, const AssignmentRules& rules,
                              ParameterAssignment* out, std::string* why);

// Command-line overrides of `rubid fit` (empty = keep the config's). With --laws but no --free,
// the config's free list keeps the parameters the new laws have, and the config's values are
// no longer checked against the laws (they were meant for its own laws); --set values are.
struct FitOverrides {
  std::vector<std::string> data;
  std::string laws;                     // "piecewise,rebound"
  std::string free;                     // "e,beta,db,Kc,mu,nu"
  std::vector<std::string> sets;        // NAME=VALUE, NAME.lower=VALUE, NAME.upper=VALUE
  int starts = 0;                       // 0 = keep
  std::vector<std::string> speed_ranges;  // [SWEEP=]LO:HI (rpm): replaces the config's range
  std::vector<std::string> excludes;      // [SWEEP=]RPM or [SWEEP=]LO:HI: added to its list
  std::string non_stationary;             // keep | downweight | exclude
};
bool ApplyOverrides(const FitOverrides& overrides, FitConfig* config, std::string* error);

// Whether the parameter acts in the law under these settings (mu in rebound only with friction).
bool LawUsesParameter(const FitConfig& config, ContactLaw law, const std::string& name);

// What a config sets for parameters that none of the laws being fitted uses (a [parameters.nu]
// block when only piecewise is fitted, "nu" in its free list) is ignored rather than refused:
// such free parameters leave the free list (when prune_free: not when --free named them), such
// values stop counting as "given". Returns one note per parameter, for the user.
std::vector<std::string> IgnoreUnusedParameters(FitConfig* config, bool prune_free);

}  // namespace rubid
