// What `rubid fit` leaves in its output folder: result.json (schema: docs/result-schema.md) and
// fit.h5 (the measured and fitted curves of every sweep and law, and the fitted orbits of every
// bin). Both are written atomically: a temporary file in the same folder, renamed on success.
#pragma once

#include <string>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/fit_data.h"

namespace rubid {

// One run of `rubid fit`: the resolved settings, the data, one LawFit per law.
struct FitRun {
  FitConfig config;
  std::vector<std::string> data_files;  // the stores read (patterns expanded)
  std::vector<FitSweep> fitted, heldout;
  std::vector<LawFit> laws;
  double wall_s = 0.0;
};

// The run as result.json text (pretty-printed).
std::string ResultJson(const FitRun& run);
// The resolved settings as JSON text (the "settings" object of result.json).
std::string SettingsJson(const FitConfig& config);

bool WriteResultJson(const std::string& path, const FitRun& run, std::string* error);
bool WriteFitH5(const std::string& path, const FitRun& run, std::string* error);

}  // namespace rubid
