// result.json, written and read in one place (schema: docs/result-schema.md). The fit writes it
// from its FitRun; the rank and the report read it into a FitResult, from the file or, without
// one, from a FitRun in memory (the same reader on the document the writer builds, so the two
// agree by construction). The stages after the fit add their own top-level sections
// (SetResultSections) and read them back here.
//
// Missing fields: a field the schema marks required is an error naming the source (the file)
// and the field ("fit/result.json: models[1] (rebound): \"n_residuals\" missing"); an optional
// one takes the default docs/result-schema.md gives it ("Reading result.json").
// Values are SI, as in the file; curves are in user units (um, deg), as in the file.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rubid {

struct FitConfig;
struct FitRun;

// ---- Writing ----

// The run as result.json text (pretty-printed).
std::string ResultJson(const FitRun& run);
// The resolved settings as JSON text (the "settings" object of result.json).
std::string SettingsJson(const FitConfig& config);
bool WriteResultJson(const std::string& path, const FitRun& run, std::string* error);

// Sets top-level sections of a result.json text (name, JSON text of its value), replacing
// earlier ones in place and adding new ones at the end in the order given; the rest keeps its
// order. updated: pretty-printed. Errors name the source.
bool SetResultSections(const std::string& json_text, const std::string& source,
                       const std::vector<std::pair<std::string, std::string>>& sections,
                       std::string* updated, std::string* error);

// ---- Reading ----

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

// Columns by name (pp_x_um, phase_1x_x_deg, ...), one value per bin; null entries are NaN.
using NamedColumns = std::vector<std::pair<std::string, std::vector<double>>>;
const std::vector<double>* FindColumn(const NamedColumns& columns, const std::string& name);

// pk-pk against speed along one sweep, measured or fitted, and every column the file has.
struct SpeedCurve {
  std::string sweep;
  std::vector<double> speed_rpm, pp_x_um, pp_y_um;
  NamedColumns columns;  // every array of the curve object, those three included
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
  std::optional<double> rig_m_kg, rig_k_N_per_m;  // the store's rig (absent in older files)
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
  // The weighted residual of each bin per feature column (in sigma; NaN: none); absent in
  // files without them and when the replay failed.
  std::optional<NamedColumns> residuals;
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
  // Why the law is left out of the ranking and the misfit analysis ("" when it is not): no
  // successful start, or a failed replay.
  std::string Exclusion() const;
};

// A feature's settings as the fit used them (settings.features): the sigma when it is a number
// (um or deg; absent for "auto": then the per-bin sigma is not in the file), floor and weight.
struct FeatureSettingSummary {
  std::string name;  // "pp_x", "phase_1x_x"
  std::optional<double> sigma;
  double floor = 0.0, weight = 1.0;
};

struct FitResult {
  std::string source;         // the file it was read from
  std::string rubid_version;  // of the program that fitted
  // Fit settings flattened to "key" = "value" (nested keys joined with '.'), in file order.
  std::vector<std::pair<std::string, std::string>> settings;
  std::vector<FeatureSettingSummary> features;
  std::vector<SweepSummary> sweeps;
  std::vector<LawSummary> laws;
  // What the rank stage wrote: its criterion ("ranked_by"; "rms" when not ranked) and the
  // fit-quality thresholds ("fit_quality"; absent when not ranked).
  std::string ranked_by = "rms";
  std::optional<double> within_noise_rms, far_rms;

  const LawSummary* Find(const std::string& law) const;
  const SweepSummary* FindSweep(const std::string& name) const;
  bool AnySynthetic() const;
};

// Parses result.json text. Errors name the source and the field (e.g. "models[1] (rebound):
// parameters.Kc.value: not a number"); arrays of one curve must have equal lengths.
bool ParseFitResult(const std::string& json_text, const std::string& source, FitResult* result,
                    std::string* error);
bool ReadFitResult(const std::string& path, FitResult* result, std::string* error);
// The same view of a run in memory, without a file (source "the fit in memory").
bool FitResultFromRun(const FitRun& run, FitResult* result, std::string* error);

}  // namespace rubid
