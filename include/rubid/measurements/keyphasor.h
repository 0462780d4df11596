// Revolutions from a keyphasor pulse train (or from an integrated speed channel).
//
// Edges are found with hysteresis: the baseline is the median of the signal, the pulse level its
// extreme (a robust percentile), the pulse may go either way (a notch reads negative, a
// projection positive). A pulse enters past the far threshold and leaves past the near one, so
// noise and a pulse several samples wide give one edge. The edge time is the linear interpolation
// of the crossing of the half level on the leading edge (Bently: the keyphasor event).
//
// Revolutions that look wrong are reported, never averaged away: a revolution about twice its
// neighbours (a missing pulse) is excluded from the reduction; an extra pulse (a glitch, giving a
// revolution much shorter than its neighbours) is removed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace rubid {

struct KeyphasorOptions {
  double hysteresis = 0.3;      // band between enter and leave thresholds, fraction of the swing
  double outlier_fraction = 5e-4;  // pulse level: this quantile of the signal (ignores spikes)
  double min_swing_to_noise = 8.0;  // pulse swing / baseline noise (robust std) below this: no pulses
  int min_pulses = 4;           // fewer keyphasor events than this is an error
  double missing_ratio = 1.5;   // revolution longer than this x the local median: missing pulse
  double glitch_ratio = 0.7;    // revolution shorter than this x the local median: glitch
  int median_window = 5;        // revolutions each side for the local median
  double max_rpm = 60000.0;     // a revolution faster than this, rpm, is an error
  int min_samples_per_rev = 8;  // raw samples per revolution needed (resolves up to 3X)
  bool IsValid(std::string* why) const;
};

// A revolution that was not what its neighbours suggest.
struct KeyphasorFinding {
  enum class Kind { kMissingPulse, kGlitch };
  Kind kind;
  double time_s;        // where it happened, s
  std::string message;  // for the user: what, where, what was done about it
};

// Revolution n spans [start_s[n], start_s[n + 1]); it is used in the reduction when used[n] != 0.
struct Revolutions {
  std::vector<double> start_s;     // keyphasor event times, s (revolutions + 1 of them)
  std::vector<std::uint8_t> used;  // per revolution
  std::vector<KeyphasorFinding> findings;
  int count() const { return start_s.empty() ? 0 : static_cast<int>(start_s.size()) - 1; }
  double Rpm(int n) const { return 60.0 / (start_s[n + 1] - start_s[n]); }
};

// Keyphasor event times (s) from the pulse train, before any plausibility check.
// Fails if the signal has no pulses (flat, or only noise).
bool FindKeyphasorEdges(const std::vector<double>& time_s, const std::vector<float>& volts,
                        const KeyphasorOptions& options, std::vector<double>* edges_s,
                        std::string* error);

// Edges -> revolutions: removes glitches, flags missing pulses, checks count and speed range and
// that the raw sampling resolves each revolution (sample_interval_s: mean raw sample interval).
bool RevolutionsFromEdges(const std::vector<double>& edges_s, double sample_interval_s,
                          const KeyphasorOptions& options, Revolutions* revs, std::string* error);

// Both steps on a keyphasor channel.
bool RevolutionsFromKeyphasor(const std::vector<double>& time_s, const std::vector<float>& volts,
                              const KeyphasorOptions& options, Revolutions* revs,
                              std::string* error);

// From a speed channel (rpm): the shaft angle is the trapezoidal integral of the speed from the
// first sample; a revolution starts each time it passes a multiple of 2 pi.
bool RevolutionsFromSpeed(const std::vector<double>& time_s, const std::vector<float>& rpm,
                          const KeyphasorOptions& options, Revolutions* revs, std::string* error);

}  // namespace rubid
