// Templated sweeps (included by sweep.h).
#pragma once

#include <cmath>
#include <type_traits>

#include "rubid/simulate/simulate_impl.h"

namespace rubid {
namespace detail {

// Exact peaks are a double sweep's: derivatives (a fit) compare samples with samples.
template <typename T>
bool PeaksWanted(const SweepOptions& options) {
  return std::is_same_v<T, double> && options.exact_peaks;
}

template <typename T>
void SetExactPeaks(const Extrema& peaks, FeaturesT<T>* f) {
  if constexpr (std::is_same_v<T, double>) {
    if (peaks.steps > 0) {
      f->pp_x = peaks.pp_x();
      f->pp_y = peaks.pp_y();
    }
  }
}

}  // namespace detail

template <typename T>
SimulationStatus SampleRevolutions(const ModelT<T>& model, const SpeedProfile& profile,
                                   const IntegratorOptions& options, PhaseT<T>* phase, int first,
                                   int count, int spr, SynchronousRecordT<T>* record,
                                   SimulationStats* stats, Extrema* extrema) {
  // Scratch kept per thread: a fit samples every bin of every replay, and fresh buffers came
  // back from the kernel as page faults (9 % of a Jacobian replay, perf). The positions go
  // straight into the record, whose buffers the caller may reuse too.
  thread_local std::vector<double> times;
  times.clear();
  times.reserve(static_cast<size_t>(count) * spr);
  for (int n = first; n < first + count; ++n) {
    for (int j = 0; j < spr; ++j) times.push_back(profile.TimeAtAngle(2 * kPi * (n + double(j) / spr)));
  }
  record->samples_per_rev = spr;
  record->x.resize(times.size());
  record->y.resize(times.size());
  detail::PositionList<T> positions{record->x.data(), record->y.data(), times.size()};
  positions.extrema = extrema;
  const double t_end = profile.TimeAtAngle(2 * kPi * (first + count));
  SimulationStatus st =
      detail::AdvanceTo(model, profile, options, phase, t_end, times, &positions, stats);
  if (!st.ok) return st;
  if (positions.n != times.size()) {
    st.ok = false;
    st.message = "sampling: got " + std::to_string(positions.n) + " of " +
                 std::to_string(times.size()) + " samples (the phase started past them)";
    return st;
  }
  record->rpm.resize(count);
  for (int n = 0; n < count; ++n) {
    const double t0 = profile.TimeAtAngle(2 * kPi * (first + n));
    const double t1 = profile.TimeAtAngle(2 * kPi * (first + n + 1));
    record->rpm[n] = 60.0 / (t1 - t0);
  }
  return st;
}

template <typename T>
SimulationStatus Settle(const ModelT<T>& model, double rpm, StartState start, int revs,
                        const IntegratorOptions& options, PhaseT<T>* phase,
                        SimulationStats* stats) {
  if (start == StartState::kMeasured) {
    return {false, "start state 'measured' needs a record's own state (a fit's replay); a "
                   "simulated sweep starts from rest or from the linear steady state"};
  }
  const SpeedProfile profile = SpeedProfile::Constant(rpm);
  const Model mv = CastModel<double>(model, [](const T& v) { return ValueOf(v); });
  const State s0 = start == StartState::kLinear ? LinearSteadyState(mv, profile.Omega(0), 0.0)
                                                : State{};
  *phase = PhaseT<T>{};
  phase->s = {T(s0.x), T(s0.y), T(s0.vx), T(s0.vy)};
  phase->mode = ConsistentMode(model, profile, 0.0, phase->s);
  const std::vector<double> none;
  std::vector<SampleT<T>>* no_samples = nullptr;
  SimulationStatus st =
      Advance(model, profile, options, phase, revs * 60.0 / rpm, none, no_samples, stats);
  phase->t = T(0.0);  // a whole number of revolutions: theta = 0 mod 2 pi
  return st;
}

template <typename T>
SimulationStatus SteppedSweep(const ModelT<T>& model, const std::vector<double>& speeds_rpm,
                              const SweepOptions& options, PhaseT<T>* phase,
                              std::vector<SweepPointT<T>>* points, SimulationStats* stats) {
  SimulationStatus st;
  std::string why;
  if (!options.IsValid(&why)) return {false, why};
  int done = 0;
  // One record for all holds: a fresh one per hold came back from the kernel as page faults
  // (after a big sweep had shrunk the heap: 4,100 faults, a third of a 10-rpm sweep's time).
  SynchronousRecordT<T> record;
  for (double rpm : speeds_rpm) {
    const SpeedProfile profile = SpeedProfile::Constant(rpm);
    phase->t = T(0.0);  // each hold starts at a keyphasor mark; the state carries over
    const std::vector<double> none;
    std::vector<SampleT<T>>* no_samples = nullptr;
    st = Advance(model, profile, options.integrator, phase, options.settle_revs * 60.0 / rpm,
                 none, no_samples, stats);
    if (!st.ok) return st;
    Extrema peaks;
    st = SampleRevolutions(model, profile, options.integrator, phase, options.settle_revs,
                           options.measure_revs, options.samples_per_rev, &record, stats,
                           detail::PeaksWanted<T>(options) ? &peaks : nullptr);
    if (!st.ok) return st;
    SweepPointT<T> point;
    point.features = ExtractFeatures(record, options.features);
    if (detail::PeaksWanted<T>(options)) detail::SetExactPeaks(peaks, &point.features);
    if (options.keep_records) point.record = record;
    points->push_back(std::move(point));
    if (options.progress) options.progress(++done, static_cast<int>(speeds_rpm.size()));
  }
  return st;
}

// Settles at the profile's first speed, then samples the binned revolutions along the profile.
template <typename T>
SimulationStatus RunBins(const ModelT<T>& model, const SpeedProfile& profile,
                         const RevolutionBins& bins, StartState start, int settle_revs,
                         const SweepOptions& options, std::vector<SweepPointT<T>>* points,
                         SimulationStats* stats) {
  std::string why;
  if (!options.IsValid(&why)) return {false, why};
  PhaseT<T> phase;
  SimulationStatus st = Settle(model, RadPerSecToRpm(profile.Omega(0.0)), start, settle_revs,
                               options.integrator, &phase, stats);
  if (!st.ok) return st;
  int done = 0;
  SynchronousRecordT<T> record;  // reused, as in SteppedSweep
  for (size_t b = 0; b < bins.first.size(); ++b) {
    if (bins.first[b] > done) {  // revolutions between bins: run through, unsampled
      const std::vector<double> none;
      std::vector<SampleT<T>>* no_samples = nullptr;
      st = Advance(model, profile, options.integrator, &phase,
                   profile.TimeAtAngle(2 * kPi * bins.first[b]), none, no_samples, stats);
      if (!st.ok) return st;
    }
    Extrema peaks;
    st = SampleRevolutions(model, profile, options.integrator, &phase, bins.first[b],
                           bins.count[b], options.samples_per_rev, &record, stats,
                           detail::PeaksWanted<T>(options) ? &peaks : nullptr);
    if (!st.ok) return st;
    done = bins.first[b] + bins.count[b];
    SweepPointT<T> point;
    point.features = ExtractFeatures(record, options.features);
    if (detail::PeaksWanted<T>(options)) detail::SetExactPeaks(peaks, &point.features);
    if (options.keep_records) point.record = record;
    points->push_back(std::move(point));
    if (options.progress) options.progress(static_cast<int>(b) + 1, static_cast<int>(bins.first.size()));
  }
  return st;
}

template <typename T>
SimulationStatus Replay(const ModelT<T>& model, const RevolutionBins& bins, StartState start,
                        int settle_revs, const SweepOptions& options,
                        std::vector<SweepPointT<T>>* points, SimulationStats* stats) {
  if (bins.revolutions() < 1 || bins.first.empty()) return {false, "replay: no revolutions"};
  // Times relative to the first mark, so that theta(0) = 0 lines up with the settled phase.
  std::vector<double> t(bins.rev_start_s);
  const double t0 = t.front();
  for (double& v : t) v -= t0;
  return RunBins(model, SpeedProfile::FromRevolutions(t), bins, start, settle_revs, options,
                 points, stats);
}

}  // namespace rubid
