// Sweeps through the critical speed as an RK-4 user runs them: stepped (a hold at each speed,
// the state carried from speed to speed), continuous run-ups and run-downs, and the replay of a
// measured record revolution by revolution. Features come from the shared feature code.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rubid/features/features.h"
#include "rubid/simulate/extrema.h"
#include "rubid/simulate/simulate.h"

namespace rubid {

struct SweepOptions {
  int settle_revs = 100;      // stepped: revolutions at each speed before measuring
  int measure_revs = 48;      // stepped: measured revolutions per speed (a multiple of 6 for 1/2X, 1/3X)
  int samples_per_rev = 128;  // shaft-synchronous samples per revolution
  double bin_rpm = 10.0;      // run-ups: width of the speed bins, rpm
  IntegratorOptions integrator;
  // Simulated motion repeats to rounding once settled: a tight repeat tolerance tells period 4
  // or a slow drift from period 2 (measured records need the noise allowance instead).
  FeatureOptions features = [] {
    FeatureOptions f;
    f.period_tolerance = 1e-6;
    return f;
  }();
  bool keep_records = false;  // keep each point's synchronous samples (for orbits)
  // pk-pk (pp_x, pp_y) from the trajectory's true extremes between the samples (double sweeps),
  // independent of samples_per_rev; false: from the samples, as a measured record's.
  bool exact_peaks = true;
  // Called after each speed (stepped) or bin (continuous) with the count done and the total.
  std::function<void(int done, int total)> progress;
  bool IsValid(std::string* why) const;
};

template <typename T>
struct SweepPointT {
  FeaturesT<T> features;
  SynchronousRecordT<T> record;  // filled when keep_records
};
using SweepPoint = SweepPointT<double>;

// How a sweep starts: from rest, or from the linear (Jeffcott) steady state at its first speed;
// then settle_revs at that speed before the sweep proper. kMeasured: a replay starts from the
// record's own state at its first mark, without settling (the fit's replay, forward.h); where no
// such state is known the fit falls back to kLinear. Settle() refuses it (it has no record).
enum class StartState { kRest, kLinear, kMeasured };

// Samples revolutions [first, first + count) of a profile whose keyphasor marks sit at
// theta = 2 pi n, S samples each at theta = 2 pi (n + j / S). Advances the phase to the end of
// the last revolution. rpm per revolution from its duration. With `extrema` (double only), also
// the trajectory's true extremes over those revolutions, between the samples too.
template <typename T>
SimulationStatus SampleRevolutions(const ModelT<T>& model, const SpeedProfile& profile,
                                   const IntegratorOptions& options, PhaseT<T>* phase, int first,
                                   int count, int samples_per_rev, SynchronousRecordT<T>* record,
                                   SimulationStats* stats = nullptr, Extrema* extrema = nullptr);

// Stepped sweep over the speeds in the order given (rpm). The phase carries the state in and out,
// so `both` is an up-sweep continued by a down-sweep from its top.
template <typename T>
SimulationStatus SteppedSweep(const ModelT<T>& model, const std::vector<double>& speeds_rpm,
                              const SweepOptions& options, PhaseT<T>* phase,
                              std::vector<SweepPointT<T>>* points, SimulationStats* stats = nullptr);

// Puts the phase in the start state at a constant speed and settles it there (revs, then t = 0
// at a keyphasor mark, ready for the next profile).
template <typename T>
SimulationStatus Settle(const ModelT<T>& model, double rpm, StartState start, int revs,
                        const IntegratorOptions& options, PhaseT<T>* phase,
                        SimulationStats* stats = nullptr);

// A record's revolutions grouped into bins: [first, first + count) per bin, in record order.
struct RevolutionBins {
  std::vector<double> rev_start_s;  // keyphasor marks, s (one more than revolutions)
  std::vector<int> first, count;
  int revolutions() const { return static_cast<int>(rev_start_s.size()) - 1; }
};

// Bins consecutive revolutions whose speeds round to the same multiple of bin_rpm; bins with
// fewer than min_revs revolutions are dropped.
RevolutionBins BinRevolutions(const std::vector<double>& rev_start_s, double bin_rpm, int min_revs);

// Replays a record: settles at the first revolution's speed, then runs the revolutions at the
// recorded keyphasor times and extracts features per bin — the model side of a fit.
template <typename T>
SimulationStatus Replay(const ModelT<T>& model, const RevolutionBins& bins, StartState start,
                        int settle_revs, const SweepOptions& options,
                        std::vector<SweepPointT<T>>* points, SimulationStats* stats = nullptr);

// A continuous sweep along a profile (ramp or table) from t = 0 to t_end, binned by speed.
SimulationStatus ContinuousSweep(const Model& model, const SpeedProfile& profile, double t_end,
                                 StartState start, int settle_revs, const SweepOptions& options,
                                 std::vector<SweepPoint>* points, SimulationStats* stats = nullptr);

// The library ships the double instantiations (src/simulate/sweep.cpp); a file that needs another
// scalar (ceres::Jet, the fit's derivatives) includes rubid/simulate/sweep_impl.h.
extern template SimulationStatus SampleRevolutions<double>(const Model&, const SpeedProfile&,
                                                           const IntegratorOptions&, Phase*, int,
                                                           int, int, SynchronousRecord*,
                                                           SimulationStats*, Extrema*);
extern template SimulationStatus SteppedSweep<double>(const Model&, const std::vector<double>&,
                                                      const SweepOptions&, Phase*,
                                                      std::vector<SweepPoint>*, SimulationStats*);
extern template SimulationStatus Settle<double>(const Model&, double, StartState, int,
                                                const IntegratorOptions&, Phase*, SimulationStats*);
extern template SimulationStatus Replay<double>(const Model&, const RevolutionBins&, StartState,
                                                int, const SweepOptions&,
                                                std::vector<SweepPoint>*, SimulationStats*);

}  // namespace rubid
