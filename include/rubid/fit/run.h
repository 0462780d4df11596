// A whole `rubid fit`: read the config's data, fit every law, keep what the output needs.
#pragma once

#include <string>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/fit/fit_data.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/output.h"

namespace rubid {

// Checks the config, reads its data (before any simulation), then fits each law in turn.
// false: a problem with the settings or the data (the error says which); a law whose starts
// all fail is not an error (its LawFit says so).
bool RunFit(const FitConfig& config, const ProgressFn& progress, FitRun* run, std::string* error);

// The weighted rms of the fitted sweeps (as LoadFitData read them for `config`, e.g.
// FitRun::fitted) replayed with `law` at every parameter of `at` (none free), compared as the fit
// compares them: the data's sigmas, the noise bias at `at`, the config's forward settings (a
// shooting config shoots). At a synthetic record's truth it is the cost a fit should reach; a
// fit that ends above it stopped in a local minimum.
bool ReplayRmsAt(const FitConfig& config, const std::vector<FitSweep>& fitted, ContactLaw law,
                 const Model& at, double* rms, std::string* error);

}  // namespace rubid
