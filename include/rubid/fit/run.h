// A whole `rubid fit`: read the config's data, fit every law, keep what the output needs.
#pragma once

#include <string>

#include "rubid/fit/config.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/output.h"

namespace rubid {

// Checks the config, reads its data (before any simulation), then fits each law in turn.
// false: a problem with the settings or the data (the error says which); a law whose starts
// all fail is not an error (its LawFit says so).
bool RunFit(const FitConfig& config, const ProgressFn& progress, FitRun* run, std::string* error);

}  // namespace rubid
