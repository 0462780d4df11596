// Probe spikes (a glitch of the probe driver, a scratch on the target) removed before the order
// tracking: a Hampel filter, i.e. a sample that departs from the running median of its
// neighbours by more than k robust sigmas is replaced by that median.
//
// Two guards keep it off the rotor's own motion. The departure allowed grows with the local
// curvature (the median of a smooth peak lies below the peak by about 2 second differences), and
// a flagged run of samples counts as a spike only if it departs from straight lines fitted on
// both sides of it: the sharp turn of an impact on the stop (slope +s, then -s) is predicted by
// either side's line and is left alone.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace rubid {

struct DespikeOptions {
  bool enabled = true;            // at import: on unless --no-despike
  int half_window = 4;            // h: running median over 2 h + 1 samples (short against a
                                  // revolution: at 16 samples per revolution, half a revolution)
  double threshold_sigmas = 6.0;  // k: departure from the median, in robust sigmas of the probe
                                  // noise (from third differences); 6: ~1 false hit per 1e9
  int max_spike_samples = 3;      // a longer run of departures is signal (or a step): left alone
  int fit_samples = 4;            // samples each side of a run fitted with a line for the check
  bool IsValid(std::string* why) const;
};

// What despiking did to one channel. index/original let the caller put the record back as read.
struct DespikeResult {
  double sigma = 0.0;                      // probe noise estimate, channel units (floor 1e-9)
  std::vector<std::size_t> spike_first;    // first sample of each spike replaced
  std::vector<int> spike_samples;          // its length, samples
  std::vector<std::size_t> index;          // every replaced sample
  std::vector<float> original;             // its value before
  std::size_t spikes() const { return spike_first.size(); }
};

// Despikes a channel in place. Channels shorter than 2 (h + fit_samples) + 1 are left as they are.
void DespikeChannel(const DespikeOptions& options, std::vector<float>* values, DespikeResult* result);

// Puts the replaced samples back.
void RestoreChannel(const DespikeResult& result, std::vector<float>* values);

// The import finding for a channel ("" when nothing was replaced): count, samples, threshold in
// um (values in m), and the first spikes' times.
std::string DespikeFinding(std::string_view channel, const DespikeOptions& options,
                           const DespikeResult& result, const std::vector<double>& time_s);

}  // namespace rubid
