// Probe spikes (a glitch of the probe driver, a scratch on the target) removed before the order
// tracking: a Hampel-type identifier. A sample that departs from a robust local reference by
// more than k robust sigmas is replaced by the reference.
//
// The reference is not the plain running median: where the probe moves by tens of um a sample
// (x through the critical speed: up to 50 um at 4096 Hz), a window's median is just its middle
// sample and a 30 um spike only reorders the window. It is the least-squares quadratic through
// the neighbours on both sides beyond the spike's width (samples i +- (g+1 .. g+F), g =
// max_spike_samples - 1), evaluated at i: exact for the signal's slope and curvature, blind to
// a spike of up to max_spike_samples around i. Sigma is 1.4826 MAD of sample - reference.
//
// Two guards keep it off the rotor's own motion and off the spike's echo (a spike departs the
// neighbours' references too, by up to 0.76 of itself, with the opposite sign). A run of
// departures of one sign is a spike only if, once it is replaced, no neighbour departs by half
// its peak: its own echo then vanishes, that of a spike next door (or an impact) does not. And the
// run must depart from lines fitted on its nearer side (curvature removed): the sharp turn of an
// impact on the stop (slope +s, then -s) is predicted by either side's line and is left alone.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace rubid {

struct DespikeOptions {
  bool enabled = true;            // at import: on unless --no-despike
  double threshold_sigmas = 6.0;  // k: departure from the reference, in robust sigmas (~1 false
                                  // hit per 1e9 samples of white noise)
  int max_spike_samples = 3;      // L: longest spike removed; a longer run of departures is
                                  // signal (or a step) and is left alone
  int fit_samples = 4;            // F: neighbours each side in the reference fit (the window is
                                  // +-(L + F - 1) samples: 13 by default, short against a revolution)
  bool IsValid(std::string* why) const;
};

// What despiking did to one channel. index/original let the caller put the record back as read.
struct DespikeResult {
  double sigma = 0.0;                      // robust sigma of sample - reference, channel units
  std::vector<std::size_t> spike_first;    // first sample of each spike replaced
  std::vector<int> spike_samples;          // its length, samples
  std::vector<std::size_t> index;          // every replaced sample
  std::vector<float> original;             // its value before
  std::size_t spikes() const { return spike_first.size(); }
};

// Despikes a channel in place. The first and last L + F - 1 samples have no reference and are
// left as they are (as is a channel shorter than 4 (L + F)).
void DespikeChannel(const DespikeOptions& options, std::vector<float>* values, DespikeResult* result);

// Puts the replaced samples back.
void RestoreChannel(const DespikeResult& result, std::vector<float>* values);

// The import finding for a channel ("" when nothing was replaced): count, samples, threshold in
// um (values in m), and the first spikes' times.
std::string DespikeFinding(std::string_view channel, const DespikeOptions& options,
                           const DespikeResult& result, const std::vector<double>& time_s);

}  // namespace rubid
