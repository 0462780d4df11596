// Which speed bins a fit uses, and how much each counts. The user chooses speed ranges and
// excluded speeds (all sweeps, or per sweep); bins that are not stationary — a start-up
// transient, an amplitude trend within the bin that its neighbours do not explain, a speed that
// dwells or reverses inside a sweep, a probe spike — are flagged with the reason and, by
// default, down-weighted (their sigmas multiplied), or left out. Every decision is recorded in
// the FitSweep (bin_flags, bin_sigma_factor, left_out) so that the report can list it.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rubid/fit/fit_data.h"

namespace rubid {

// A closed speed interval, rpm.
struct SpeedInterval {
  double lo_rpm = 0.0, hi_rpm = 0.0;
  bool Contains(double rpm) const { return rpm >= lo_rpm && rpm <= hi_rpm; }
};
// "1200:2000" (rpm, units allowed: "1200rpm:2000rpm") or one speed "1590" (a bin whose speed
// rounds to it, i.e. within half a bin width, is meant). Errors say what is wrong.
bool ParseSpeedInterval(std::string_view text, SpeedInterval* out, bool* single,
                        std::string* why);

// The user's choice for a sweep: keep bins inside range, drop the bins at excluded speeds.
struct SweepBinChoice {
  std::optional<SpeedInterval> range;  // rpm; absent: all speeds
  std::vector<SpeedInterval> exclude;  // rpm; a single speed is widened by half a bin at use
  std::vector<bool> exclude_single;    // per exclude entry: given as one speed
};

enum class NonStationary { kKeep, kDownweight, kExclude };
std::string_view NonStationaryName(NonStationary n);  // "keep", "downweight", "exclude"
bool ParseNonStationary(std::string_view text, NonStationary* n);

struct BinSelectionSettings {
  SweepBinChoice all;                              // every sweep
  std::map<std::string, SweepBinChoice> per_sweep; // by sweep name, on top of `all`
  NonStationary non_stationary = NonStationary::kDownweight;
  double downweight_sigma = 3.0;    // sigma multiplier of a flagged bin (a model-error sigma)
  // Start transient: a bin that ends within this many decay times 2m/c of the record's first
  // mark (the RK-4: 2m/c = 0.29 s) still carries the start's transient.
  double transient_decay_times = 3.0;
  // Amplitude trend: the change of per-revolution pk-pk across a bin, less what the slope
  // between its neighbours explains, beyond this many times the bin's noise (sqrt(2) x probe
  // noise plus its revolution scatter) and beyond trend_fraction of its pk-pk.
  double trend_sigmas = 8.0;
  double trend_fraction = 0.05;
  // Probe spike: a revolution's pk-pk this many robust spreads (and sqrt(2) x noise) from the
  // bin's median.
  double spike_sigmas = 8.0;
  // Speed: inside a ramp, a bin whose rate is below this fraction of the sweep's median rate
  // (a dwell) or of the opposite sign (a reversal), over at least dwell_revs revolutions.
  double dwell_rate_fraction = 0.25;
  int dwell_revs = 12;
  bool IsValid(std::string* why) const;
};

// Applies the settings to a loaded sweep: bins outside the range or at excluded speeds are
// removed (into left_out), non-stationary bins are flagged and down-weighted or removed.
// Fails when no bin is left (the message names the sweep and the settings).
bool SelectBins(const BinSelectionSettings& settings, FitSweep* sweep, std::string* why);

// The non-stationarity reasons of each bin ("" = stationary), without acting on them.
std::vector<std::string> NonStationaryReasons(const BinSelectionSettings& settings,
                                              const FitSweep& sweep);

}  // namespace rubid
