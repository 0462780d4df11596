// The fit's data: the sweeps of the config's measurement stores, turned into FitSweeps — the
// keyphasor marks, the revolutions of each bin (the store's first_rev / bin_revs columns), the
// measured features, the noise estimate, and measured orbits where the store keeps raw channels.
#pragma once

#include <string>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/fit/fit_data.h"
#include "rubid/measurements/raw_record.h"
#include "rubid/measurements/sweep.h"

namespace rubid {

// The data paths of the config with glob patterns expanded ("measurements/*.h5"), in order.
// Fails naming the pattern when it matches nothing or a file does not exist.
bool ExpandDataPaths(const FitConfig& config, std::vector<std::string>* paths, std::string* error);

// The sweep's initial_state from its raw record (measurements/state_estimate.h) at the replay's
// t = 0 — the first keyphasor mark smoothed over smooth_marks_revs as the replay smooths it:
// EstimatePeriodicState where the record starts settled, else EstimateState — with the probe
// angles given, minus `runout` (the slow-roll runout and its rate
// there, when the store compensated it; null: none). The sweep's marks and noise_m must be set.
bool EstimateInitialState(const RawRecord& raw, double probe_angle_x_deg, double probe_angle_y_deg,
                          int smooth_marks_revs, const InitialState* runout, FitSweep* sweep,
                          std::string* error);

// The sweep's shooting nodes (simulation.shooting = "bins", FitSweep::shooting): per bin, the
// state at the mark lead_revs revolutions before the bin's first one (not before the first
// mark), estimated as EstimateInitialState estimates the first. A node the raw samples do not
// cover has no state (shooting_note says how many); its bin continues the replay.
void EstimateShootingNodes(const RawRecord& raw, double probe_angle_x_deg,
                           double probe_angle_y_deg, int smooth_marks_revs, int lead_revs,
                           const InitialState* runout, FitSweep* sweep);

// One stored sweep as the fit sees it. Errors name the file and the sweep.
bool FitSweepFromStore(const Sweep& sweep, const std::string& file, const FitConfig& config,
                       FitSweep* out, std::string* error);

// Reads the config's data: the sweeps to fit (config.sweeps, or all but the held-out ones) and
// the held-out ones, each checked (names unique across files, every named sweep found).
bool LoadFitData(const FitConfig& config, std::vector<FitSweep>* fitted,
                 std::vector<FitSweep>* heldout, std::string* error);

}  // namespace rubid
