// result.json as the report and the quality gate read it (docs/result-schema.md): the sweeps
// that were fitted, and per contact law the estimates, the fit statistics and the fitted curves.
// Values are SI, as in the file; the report converts to user units (user_units.h).
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rubid/rank/rank.h"

namespace rubid {

struct ReportedParameter {
  std::string name;                                  // "Kc", "mu", "e", ...
  double value = 0.0;                                // SI
  std::optional<double> std_error;                   // SI; absent when fixed or not estimable
  std::optional<std::pair<double, double>> ci95;     // SI
  bool ci95_clipped = false;                          // cut at a bound
  std::string unit;                                  // SI unit as the file says ("N/m")
  bool free = true;                                  // fitted (false: held at its value)
  bool identifiable = true;
  std::string reason;                                // why not identifiable (or a note)
  // The profile-likelihood interval, when the fit computed one (result.json parameters.X.profile).
  struct Profile {
    bool ok = false;                     // the profile ran
    std::optional<double> lower, upper;  // SI; absent: that end was not found (open)
    double threshold = 3.84;             // delta chi2
    int points = 0;                      // refits
    std::string message;                 // why an end is open, or why it failed
    std::optional<double> best_value;    // SI: where the profile's cost is lowest, when that is
                                         // not the fit's estimate (lower_cost_found)
    bool Bounded() const { return ok && lower && upper; }
  };
  std::optional<Profile> profile;
};

// pk-pk against speed along one sweep, measured or fitted.
struct SpeedCurve {
  std::string sweep;
  std::vector<double> speed_rpm, pp_x_um, pp_y_um;
};

// Orbit samples at one speed (one or more revolutions), measured or fitted.
struct OrbitSamples {
  std::string sweep;
  int bin = -1;  // speed bin of the sweep, when the file says (measured and fitted match on it)
  double speed_rpm = 0.0;
  int revolutions = 0;  // whole revolutions in the samples (0: unknown); sample 0 of each is the keyphasor mark
  std::vector<double> x_um, y_um;
};

struct SweepSummary {
  std::string name;            // sweep name in the measurement store
  std::string file;            // the store it came from
  std::string direction;       // "up" or "down"
  bool synthetic = false;      // made by rubid, not recorded on a rig
  bool heldout = false;        // scored, not fitted
  double clearance_m = 0.0;
  double speed_min_rpm = 0.0, speed_max_rpm = 0.0;
  int n_bins = 0;
  std::optional<double> noise_m;  // probe noise, m rms
  SpeedCurve measured;            // may be empty when the file carries no curves
  std::vector<OrbitSamples> orbits;
  // The fit's bin selection (result.json sweeps[].bin_selection): bins flagged as not
  // stationary and bins left out, each with its speed (rpm), reason and what was done.
  struct BinNote {
    double speed_rpm = 0.0;
    std::string reason, action;
  };
  std::vector<BinNote> flagged_bins, left_out_bins;
};

struct StartsSummary {
  int total = 0, converged = 0, failed = 0;  // the rest ran but did not converge
};

// How well one law fits one sweep.
struct SweepMisfit {
  std::string sweep;
  bool heldout = false;
  bool ok = true;                // the replay at the best parameters ran
  std::string message;           // why not
  std::optional<double> rms;     // weighted, -
  // Unweighted rms misfit per feature in user units, by column name (pp_x_um, phase_1x_x_deg).
  std::vector<std::pair<std::string, double>> feature_rms;
};

struct LawSummary {
  std::string law;
  std::vector<ReportedParameter> parameters;  // in file order
  double cost = 0.0, rms = 0.0;
  double model_error_penalty = 0.0;  // result.json's; 0 in files before it
  std::optional<double> heldout_rms;
  int n_residuals = 0, n_parameters = 0;
  bool converged = true;
  bool fitted = true;  // false when every start failed (cost null)
  std::string message; // the fit's, when not fitted: why
  StartsSummary starts;
  std::vector<SweepMisfit> sweep_misfits;  // per sweep (empty when the file has none)
  std::vector<SpeedCurve> curves;     // one per sweep
  std::vector<OrbitSamples> orbits;
  // Correlation of the free parameters (empty when the file has none).
  std::vector<std::string> correlation_names;
  std::vector<std::vector<double>> correlation;
  std::vector<double> singular_values;  // of the weighted Jacobian, descending (may be empty)

  const ReportedParameter* Find(const std::string& name) const;
  const SpeedCurve* CurveFor(const std::string& sweep) const;
  // The first sweep whose replay at the best parameters failed ("" when none): such a law is
  // not ranked, and its rms means nothing.
  std::string FailedSweep() const;
};

struct FitSummary {
  std::string source;         // the file it was read from
  std::string rubid_version;  // of the program that fitted
  // Fit settings flattened to "key" = "value" (nested keys joined with '.'), in file order.
  std::vector<std::pair<std::string, std::string>> settings;
  std::vector<SweepSummary> sweeps;
  std::vector<LawSummary> laws;
  RankCriterion ranked_by = RankCriterion::kRms;
  // The thresholds of the fit-quality verdict (result.json "fit_quality", else the defaults).
  double within_noise_rms = RankOptions{}.within_noise_rms, far_rms = RankOptions{}.far_rms;
  // Where each fitted law's misfit sits (misfit.h), in file order; computed from the residuals.
  std::vector<MisfitAnalysis> misfit;

  const LawSummary* Find(const std::string& law) const;
  bool AnySynthetic() const;
};

// Parses result.json text. Errors name the source and the field (e.g. "models[1] (rebound):
// parameters.Kc.value: not a number"); arrays of one curve must have equal lengths.
bool ParseFitSummary(const std::string& json_text, const std::string& source, FitSummary* result,
                    std::string* error);
bool ReadFitSummary(const std::string& path, FitSummary* result, std::string* error);

// The ranking of the fitted laws (by the file's "ranked_by", default rms), with the misfit
// analyses in rank order. Laws without a fit
// or with a failed replay are left out; when that leaves none, the ranking is empty and its
// verdict says why (not an error).
bool RankFitSummary(const FitSummary& result, Ranking* ranking, std::string* error);

}  // namespace rubid
