// Where a law's misfit sits and what probably causes it: per-sweep and per-feature rms of the
// weighted residuals, the worst bins, and simple diagnostics on the residual pattern (the first
// bins of a sweep, the phases, the rubbing bins, the bins below the critical speed, a few
// isolated bins). Each diagnosis is shown only where its measured basis holds (docs/ranking.md,
// "Where the misfit sits").
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace rubid {

// One speed bin of one sweep, as the fit left it.
struct MisfitBin {
  int bin = 0;             // index in the sweep
  double speed_rpm = 0.0;  // rpm
  bool rubbing = false;    // the measured or the model orbit reaches the stop (see RubbingBin)
  // Per feature (MisfitSweepInput::features): weighted residual (model - measured) / sigma, -;
  // the measured and the model value in the feature's unit (um, deg). NaN where none.
  std::vector<double> residual, measured, model;
};

struct MisfitSweepInput {
  std::string name;
  double clearance_m = 0.0;           // sweeps are compared at equal speed only at equal clearance
  bool heldout = false;               // scored, not fitted: left out of the diagnostics
  std::vector<std::string> features;  // column names: "pp_x_um", "phase_1x_x_deg", ...
  std::vector<MisfitBin> bins;        // in sweep order
};

struct MisfitInput {
  std::string law;
  std::optional<double> critical_rpm;  // linear critical speed sqrt(k/m), rpm (when known)
  std::vector<MisfitSweepInput> sweeps;
};

struct MisfitOptions {
  int worst_bins = 5;               // (sweep, bin, feature) entries listed, largest |residual| first
  // Start state: the leading run of bins of a sweep that holds its misfit (a wrong start
  // decays, or keeps the replay on another branch until a jump) spans at most this share of
  // the sweep's bins. -
  double start_max_share = 0.5;
  // A set of bins "holds" the misfit when its rms is at least this times the rms of the other
  // bins of the same fitted sweeps (and above the within-noise threshold). -
  double concentration_ratio = 3.0;
  // ... and, for the rubbing and the below-critical bins, at least this share of the set's bins
  // misfit by more than the within-noise threshold (a broad misfit, not one spike among them). -
  double broad_share = 0.5;
  // Phase reference: phase residuals above the within-noise threshold in at least this share of
  // the bins, while every pk-pk feature's rms is within it. -
  double phase_bin_share = 0.75;
  // Isolated bins: at most this share of the fitted bins (at least 1 bin) whose sum r^2 is at
  // least isolated_neighbour_ratio times each neighbour's, holding at least isolated_share of the
  // total sum r^2. -
  double isolated_max_share_of_bins = 0.1;
  double isolated_neighbour_ratio = 10.0;
  double isolated_share = 0.5;
  // Near the critical speed: the bins within this share of the linear critical speed. -
  double near_critical_band = 0.05;
  // A diagnosis is shown only when its bins hold at least this share of the fitted sum r^2. -
  double min_share = 0.2;

  bool IsValid(std::string* why) const;
};

struct MisfitSweepStats {
  std::string sweep;
  bool heldout = false;
  int n_residuals = 0;
  double rms = 0.0;  // weighted, -
};

struct MisfitFeatureStats {
  std::string feature;  // column name
  int n_residuals = 0;
  double rms = 0.0;     // weighted (in sigma), over the fitted sweeps, -
};

struct MisfitWorstBin {
  std::string sweep;
  int bin = 0;
  double speed_rpm = 0.0;
  std::string feature;            // column name
  double residual = 0.0;          // (model - measured) / sigma, -
  double measured = 0.0, model = 0.0;  // in the feature's unit (um, deg); a model phase is
                                       // shown within 180 deg of the measured one
  bool rubbing = false;
};

struct MisfitDiagnosis {
  std::string id;          // "start_state", "phase_reference", "contact_law", "below_critical",
                           // "near_critical", "isolated_bins"
  std::string cause;       // what probably went wrong, one sentence
  std::string basis;       // the measured numbers the diagnosis rests on
  std::string suggestion;  // what to try
  double share = 0.0;      // share of the fitted sum r^2 in the bins concerned, 0..1
};

struct MisfitAnalysis {
  std::string law;
  double rms = 0.0;  // weighted, over the fitted sweeps' residuals found, -
  int n_residuals = 0;
  bool within_noise = true;  // rms <= the within-noise threshold: no diagnosis is looked for
  std::vector<MisfitSweepStats> sweeps;
  std::vector<MisfitFeatureStats> features;
  std::vector<MisfitWorstBin> worst;
  std::vector<MisfitDiagnosis> causes;  // only those whose basis holds
};

// Analyses one law's residuals. within_noise_rms: the weighted rms up to which a fit counts as
// explaining the data (RankOptions::within_noise_rms); above it the causes are looked for.
bool AnalyseMisfit(const MisfitInput& input, const MisfitOptions& options, double within_noise_rms,
                   MisfitAnalysis* analysis, std::string* why);

// A few lines for a terminal: where the law's misfit sits (by sweep, by feature, the worst
// bins) and its likely causes, each line starting with prefix and ending in a newline.
std::string MisfitSummary(const MisfitAnalysis& analysis, const std::string& prefix);

// Whether a bin rubs: the top of the orbit, max(mean_y, 0) + pp_y / 2 (um, from rest), reaches
// the stop at clearance_um within tolerance_um. The callers ask it of the measured and of the
// model's bin.
bool RubbingBin(double mean_y_um, double pp_y_um, double clearance_um, double tolerance_um);

// The analyses of the laws in a result.json text (models[i].sweeps[j].residuals, or, in files
// without them, measured against curves with the settings' numeric sigma), in file order; laws
// without a fit or without residuals are left out. Errors name the source and the field.
bool MisfitFromResultJson(const std::string& json_text, const std::string& source,
                          const MisfitOptions& options, double within_noise_rms,
                          std::vector<MisfitAnalysis>* analyses, std::string* error);

}  // namespace rubid
