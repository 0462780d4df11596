// Order tracking and per-speed-bin reduction of a raw record with the simulator's feature code.
//
// Each revolution, keyphasor to keyphasor, is resampled at S equally spaced shaft angles (cubic
// spline of the raw samples, speed taken constant within the revolution), rotated from the probe
// axes into the contact frame (x horizontal, y toward the protrusion), optionally slow-roll
// compensated, grouped into speed bins and passed to ExtractFeatures.
#pragma once

#include <string>
#include <vector>

#include "rubid/features/features.h"
#include "rubid/features/full_spectrum.h"
#include "rubid/measurements/keyphasor.h"
#include "rubid/measurements/raw_record.h"
#include "rubid/measurements/sweep.h"

namespace rubid {

enum class SlowRoll {
  kOff,
  kVector,    // subtract the 1X vector of the slow-roll bin from every revolution
  kWaveform,  // subtract the slow-roll bin's mean revolution (DC included: positions become
              // relative to the slow-roll orbit centre, i.e. the rotor at rest)
};
std::string_view SlowRollName(SlowRoll s);  // "off", "vector", "waveform"
bool ParseSlowRoll(std::string_view text, SlowRoll* s);

struct ReduceOptions {
  int samples_per_rev = 128;       // S: resampled points per revolution
  double bin_rpm = 10.0;           // speed bin width, rpm; bins are centred on multiples of it
  int min_revs_per_bin = 3;        // bins with fewer usable revolutions are dropped
  int speed_smoothing_revs = 5;    // bins from a centred moving mean of this many revolutions'
                                   // speeds, so keyphasor jitter does not scatter neighbours
  double probe_angle_x_deg = 0.0;  // axis of the x probe, from horizontal toward +y, deg
  double probe_angle_y_deg = 90.0; // axis of the y probe (the paper: vertical, the protrusion)
  SlowRoll slow_roll = SlowRoll::kOff;
  double slow_roll_rpm = 0.0;      // slow-roll speed, rpm: the nearest bin; 0 = the slowest bin
  double max_gap_samples = 3.0;    // a raw time step over this x the mean one inside a revolution
                                   // is a data gap: the revolution is excluded
  // Period classification: noise (m) added to the repeat tolerance. Negative: 6 x the probe
  // noise estimated from the record (rev-to-rev scatter at equal shaft angle).
  double period_noise_m = -1.0;
  FeatureOptions features;         // period_noise_m is set from the field above
  bool IsValid(std::string* why) const;
};

// Order-tracked record: every used revolution at S angles, already in the contact frame.
// rev_index[k] is the index (into Revolutions) of record revolution k.
struct TrackedRecord {
  SynchronousRecord record;
  std::vector<int> rev_index;
};

// Resamples the used revolutions of the raw record (revolutions whose span contains a data gap
// are dropped with a note in *notes).
bool OrderTrack(const RawRecord& raw, const Revolutions& revs, const ReduceOptions& options,
                TrackedRecord* tracked, std::vector<std::string>* notes, std::string* error);

struct ReducedSweep {
  std::vector<Features> bins;      // in sweep order (up: rising speed; down: falling)
  std::vector<FullSpectrum> spectra;  // per bin, FullSpectrumOptions{} (full_spectrum.h)
  // Each bin is the revolutions [first_rev, first_rev + rev_count) of the Revolutions (all used),
  // so that a simulation can replay exactly them (RevolutionBins in simulate/sweep.h).
  std::vector<int> first_rev, rev_count;
  std::vector<std::string> notes;  // what the reduction did or could not do
  // Probe noise, m rms (0 when not estimable): the robust scatter of the second difference from
  // revolution to revolution at equal shaft angle, over sqrt(6); the 20th percentile over bins,
  // since bins whose motion is not periodic overstate it.
  double noise_estimate_m = 0.0;
};

// Bins an order-tracked record by speed and extracts features per bin. A bin is a run of
// consecutive revolutions whose smoothed speed rounds to the same multiple of bin_rpm; a speed
// met in several runs keeps its longest. The record's overall speed trend must match the
// direction (an up sweep labelled down is an error).
bool ReduceTracked(const TrackedRecord& tracked, SweepDirection direction,
                   const ReduceOptions& options, ReducedSweep* out, std::string* error);

// OrderTrack then ReduceTracked.
bool ReduceRecord(const RawRecord& raw, const Revolutions& revs, SweepDirection direction,
                  const ReduceOptions& options, ReducedSweep* out, std::string* error);

// Order-tracks a stored sweep's raw channels as its import did: with its marks (the estimated
// ones where stored), samples per revolution and probe angles; *revs gets those marks.
bool OrderTrackStored(const Sweep& sweep, const RawRecord& raw, Revolutions* revs,
                      TrackedRecord* tracked, std::string* error);

// The full spectrum of each bin of a stored sweep that lacks one (a store written before it),
// from its raw channels (sweep.raw loaded): order-tracked with the store's marks, each bin the
// revolutions [first_rev, first_rev + bin_revs) of its reduced table, as the import computes it.
// Fails (error says why) without raw channels, revolution spans, or for a slow-roll compensated
// sweep (the compensation is not redone here).
bool FullSpectrumFromRaw(const Sweep& sweep, FullSpectrumTable* table, std::string* error);

}  // namespace rubid
