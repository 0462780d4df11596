// What `rubid fit` leaves in its output folder: result.json (schema: docs/result-schema.md) and
// fit.h5 (the measured and fitted curves of every sweep and law, and the fitted orbits of every
// bin). Both are written atomically: a temporary file in the same folder, renamed on success.
#pragma once

#include <string>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/fit_data.h"
#include "rubid/fit/result_json.h"

namespace rubid {

// One run of `rubid fit`: the resolved settings, the data, one LawFit per law.
struct FitRun {
  FitConfig config;
  std::vector<std::string> data_files;  // the stores read (patterns expanded)
  std::vector<FitSweep> fitted, heldout;
  std::vector<LawFit> laws;
  double wall_s = 0.0;
};

// result.json: ResultJson, WriteResultJson and its reader (rubid/fit/result_json.h).
bool WriteFitH5(const std::string& path, const FitRun& run, std::string* error);

// What the report's diagnostic plots read back from fit.h5: per sweep the measured and each
// law's fitted columns (user units, one value per bin; phases in [0, 360) deg) and full spectra.
struct FitH5Curves {
  std::vector<double> speed_rpm, amp_1x_x_um, amp_1x_y_um, phase_1x_x_deg, phase_1x_y_deg,
      mean_x_um, mean_y_um;
  std::vector<double> spectrum_order;      // signed orders, X (empty: no spectrum)
  std::vector<double> spectrum_amp_pp_um;  // bins x orders, row-major, um pk-pk
};
struct FitH5Sweep {
  std::string name, direction;  // direction "up" or "down"
  double clearance_m = 0.0;
  FitH5Curves measured;
  std::vector<std::pair<std::string, FitH5Curves>> fitted;  // law -> its curves
};
// Reads those curves (datasets a file lacks stay empty). False, error naming the file and the
// object, when it is not a fit.h5 or is damaged.
bool ReadFitH5Curves(const std::string& path, std::vector<FitH5Sweep>* sweeps, std::string* error);

}  // namespace rubid
