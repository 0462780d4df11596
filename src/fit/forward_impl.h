// Templated forward model (included by forward.cpp for double and by the Jet cost files).
#pragma once

#include <algorithm>
#include <exception>

#include "rubid/fit/forward.h"
#include "rubid/simulate/simulate_impl.h"
#include "rubid/simulate/sweep_impl.h"
#include "rubid/util/units.h"

namespace rubid {

template <typename T>
StateT<T> LinearSteadyStateT(const ModelT<T>& p, double omega, double theta) {
  // z = m e w^2 e^{i(theta + beta)} / (k - m w^2 + i c w), in real arithmetic so Jets pass.
  using std::cos;
  using std::sin;
  const T a = p.k - p.m * (omega * omega), b = p.c * omega;  // denominator a + i b
  const T den = a * a + b * b;
  const T f = p.m * p.e * (omega * omega);
  const T cr = cos(p.beta + theta), ci = sin(p.beta + theta);
  const T zr = f * (cr * a + ci * b) / den, zi = f * (ci * a - cr * b) / den;
  StateT<T> s;
  s.x = zr;
  s.y = zi;
  s.vx = -omega * zi;  // v = i w z
  s.vy = omega * zr;
  return s;
}

namespace forward_internal {

// Largest derivative of the state's position (velocity over omega) over the orbit's size.
template <typename T>
double RelativeSensitivity(const StateT<T>& s, double omega) {
  if constexpr (std::is_arithmetic_v<T>) {
    return 0.0;
  } else {
    const double size = std::max({std::hypot(s.x.a, s.vx.a / omega),
                                  std::hypot(s.y.a, s.vy.a / omega), 1e-6});
    const double d = std::max({s.x.v.cwiseAbs().maxCoeff(), s.y.v.cwiseAbs().maxCoeff(),
                               s.vx.v.cwiseAbs().maxCoeff() / omega,
                               s.vy.v.cwiseAbs().maxCoeff() / omega});
    return d / size;
  }
}

// Restarts the state's derivatives from zero (values kept).
template <typename T>
void DropDerivatives(StateT<T>* s) {
  if constexpr (!std::is_arithmetic_v<T>) {
    for (T* v : {&s->x, &s->y, &s->vx, &s->vy}) v->v.setZero();
  }
}

template <typename T>
void DropDerivatives(FeaturesT<T>* f) {
  if constexpr (!std::is_arithmetic_v<T>) {
    for (T* v : {&f->pp_x, &f->pp_y, &f->mean_x, &f->mean_y, &f->amp_1x_x, &f->amp_1x_y,
                 &f->phase_1x_x, &f->phase_1x_y, &f->amp_2x_x, &f->amp_2x_y, &f->amp_3x_x,
                 &f->amp_3x_y, &f->amp_half_x, &f->amp_half_y, &f->amp_third_x, &f->amp_third_y}) {
      v->v.setZero();
    }
  }
}

// The measured state moved to record time t_start (the replay's t = 0, the smoothed first mark,
// or a shooting node's mark; the estimate sits there unless the smoothing changed since loading).
// A rebound stop cannot be penetrated: a state past it (noise, or a fitted d below the set
// clearance) starts on it.
template <typename T>
StateT<T> MeasuredStart(const ModelT<T>& model, const InitialState& m, double t_start) {
  const double dt = t_start - m.t_s;
  StateT<T> s;
  s.x = T(m.x_m + m.vx_m_per_s * dt);
  s.y = T(m.y_m + m.vy_m_per_s * dt);
  s.vx = T(m.vx_m_per_s);
  s.vy = T(m.vy_m_per_s);
  if (model.law == ContactLaw::kRebound && ValueOf(s.y) >= ValueOf(model.d)) {
    s.y = model.d;
    if (s.vy > 0.0) s.vy = T(0.0);
  }
  return s;
}

// How far the replayed state is from the measured one, in the estimate's standard errors.
template <typename T>
double StandardErrorsOff(const StateT<T>& replay, const StateT<T>& measured, const InitialState& m) {
  const double dp = std::hypot(ValueOf(replay.x) - ValueOf(measured.x),
                               ValueOf(replay.y) - ValueOf(measured.y));
  const double dv = std::hypot(ValueOf(replay.vx) - ValueOf(measured.vx),
                               ValueOf(replay.vy) - ValueOf(measured.vy));
  return std::max(dp / std::max(m.sigma_position_m, 1e-12),
                  dv / std::max(m.sigma_velocity_m_per_s, 1e-12));
}

// Multiple shooting: the phase restarted at bin b's node (replay time of its mark: marks[rev],
// record time marks[rev] + t0) from the record's state there, with no parameter derivatives;
// with a tolerance, only where the replay has left the record (ForwardOptions). Untouched when
// the node has no state; fails on a node after its bin or a replay that fails reaching it.
template <typename T>
bool ShootBin(const ModelT<T>& model, const FitSweep& sweep, const std::vector<double>& marks,
              double t0, const SpeedProfile& profile, const ForwardOptions& options, size_t b,
              PhaseT<T>* phase, ForwardResultT<T>* result, std::string* why) {
  const FitSweep::ShootingNode& node = sweep.shooting[b];
  if (node.rev < 0 || node.rev > sweep.bins[b].front()) {
    *why = "shooting node of bin " + std::to_string(b) + " at revolution " +
           std::to_string(node.rev) + " is not at or before the bin's first revolution";
    return false;
  }
  if (!node.state) return true;
  const double t = marks[node.rev];
  const StateT<T> measured = MeasuredStart(model, *node.state, t + t0);
  const double slack = 1e-9 * (marks[1] - marks[0]);  // rounding of the marks' times
  if (options.shooting_tolerance > 0 && ValueOf(phase->t) <= t + slack) {
    if (ValueOf(phase->t) < t - slack) {  // a gap before the bin: run on to the node
      const std::vector<double> none;
      std::vector<SampleT<T>>* no_samples = nullptr;
      const SimulationStatus st = Advance(model, profile, options.integrator, phase, t, none,
                                          no_samples, &result->stats);
      if (!st.ok) {
        *why = st.message;
        return false;
      }
    }
    if (StandardErrorsOff(phase->s, measured, *node.state) <= options.shooting_tolerance) {
      return true;  // the replay follows the record here
    }
  }
  ++result->shooting_restarts;
  phase->s = measured;
  phase->t = T(t);
  phase->mode = ConsistentMode(model, profile, t, phase->s);
  phase->h = 0.0;
  return true;
}

}  // namespace forward_internal

template <typename T>
SimulationStatus SimulateSweep(const ModelT<T>& model, const FitSweep& sweep,
                               const ForwardOptions& options, ForwardResultT<T>* result) {
  using forward_internal::DropDerivatives;
  using forward_internal::RelativeSensitivity;
  *result = ForwardResultT<T>{};
  SimulationStats* stats = &result->stats;
  const bool guard = !std::is_arithmetic_v<T> && options.sensitivity_limit > 0;
  auto fail = [&](const std::string& why) {
    return SimulationStatus{false, "sweep '" + sweep.name + "': " + why};
  };
  std::string why;
  if (!options.IsValid(&why) || !sweep.IsValid(&why)) return fail(why);
  const int spr = options.samples_per_rev > 0 ? options.samples_per_rev : sweep.samples_per_rev;
  const size_t nb = sweep.bins.size();
  result->features.assign(nb, FeaturesT<T>{});
  if (options.orbit_revs > 0) result->orbits.assign(nb, SynchronousRecordT<T>{});
  result->derivatives_dropped.assign(nb, false);

  // Revolution n of the record is the model's revolution n: theta(mark n) = 2 pi n.
  std::vector<double> marks = options.marks == MarkSource::kLocalQuadratic
                                  ? SmoothMarks(sweep.rev_start_s, options.smooth_marks_revs)
                                  : sweep.rev_start_s;
  const double t0 = marks.front();
  for (double& v : marks) v -= t0;
  const SpeedProfile profile = SpeedProfile::FromRevolutions(marks);
  const double rpm0 = 60.0 / marks[1];

  // The record's own state at t = 0, or settle at the first speed from the start state (the
  // linear start carries its derivatives).
  PhaseT<T> phase;
  if (StartsMeasured(options, sweep)) {
    phase.s = forward_internal::MeasuredStart(model, *sweep.initial_state, t0);
    phase.mode = ConsistentMode(model, profile, 0.0, phase.s);
  } else {
    const SpeedProfile hold = SpeedProfile::Constant(rpm0);
    if (options.start != StartState::kRest) {
      phase.s = LinearSteadyStateT(model, hold.Omega(0.0), 0.0);
    }
    phase.mode = ConsistentMode(model, hold, 0.0, phase.s);
    const std::vector<double> none;
    std::vector<SampleT<T>>* no_samples = nullptr;
    SimulationStatus st = Advance(model, hold, options.integrator, &phase,
                                  options.settle_revs * 60.0 / rpm0, none, no_samples, stats);
    if (!st.ok) return fail("settling at " + std::to_string(rpm0) + " rpm: " + st.message);
    phase.t = T(0.0);  // whole revolutions: the record's first mark
    if (guard && RelativeSensitivity(phase.s, hold.Omega(0.0)) > options.sensitivity_limit) {
      DropDerivatives(&phase.s);
      ++result->derivative_restarts;
    }
  }

  // Revolutions in time order with their bin; runs of one bin are sampled in one go.
  std::vector<std::pair<int, int>> order;  // (revolution, bin)
  for (size_t b = 0; b < sweep.bins.size(); ++b) {
    for (int r : sweep.bins[b]) order.emplace_back(r, static_cast<int>(b));
  }
  std::sort(order.begin(), order.end());
  std::vector<SynchronousRecordT<T>> records(sweep.bins.size());
  for (auto& rec : records) rec.samples_per_rev = spr;
  SynchronousRecordT<T> run;
  const bool shoots = Shoots(options, sweep);
  std::vector<bool> shot(shoots ? nb : 0, false);  // bins already restarted
  for (size_t i = 0; i < order.size();) {
    size_t j = i + 1;
    while (j < order.size() && order[j].second == order[i].second &&
           order[j].first == order[j - 1].first + 1) {
      ++j;
    }
    const int first = order[i].first, count = static_cast<int>(j - i);
    if (shoots && !shot[order[i].second]) {  // a bin's first run: from the record's state
      shot[order[i].second] = true;
      if (!forward_internal::ShootBin(model, sweep, marks, t0, profile, options, order[i].second,
                                      &phase, result, &why)) {
        return fail(why);
      }
    }
    SimulationStatus st = SampleRevolutions(model, profile, options.integrator, &phase, first,
                                            count, spr, &run, stats);
    if (!st.ok) return fail(st.message);
    SynchronousRecordT<T>& rec = records[order[i].second];
    rec.x.insert(rec.x.end(), run.x.begin(), run.x.end());
    rec.y.insert(rec.y.end(), run.y.begin(), run.y.end());
    rec.rpm.insert(rec.rpm.end(), run.rpm.begin(), run.rpm.end());
    if (guard) {
      const double omega = RpmToRadPerSec(run.rpm.back());
      if (RelativeSensitivity(phase.s, omega) > options.sensitivity_limit) {
        DropDerivatives(&phase.s);
        ++result->derivative_restarts;
        result->derivatives_dropped[order[i].second] = true;
      }
    }
    i = j;
  }
  try {
    for (size_t b = 0; b < records.size(); ++b) {
      result->features[b] = ExtractFeatures(records[b], options.features);
      if constexpr (std::is_same_v<T, double>) {
        if (options.full_spectrum) result->spectra.push_back(ComputeFullSpectrum(records[b]));
      }
      if (result->derivatives_dropped[b]) DropDerivatives(&result->features[b]);
      if (options.orbit_revs > 0) {
        const SynchronousRecordT<T>& rec = records[b];
        const int keep = std::min(options.orbit_revs, rec.revs());
        SynchronousRecordT<T>& o = result->orbits[b];
        o.samples_per_rev = spr;
        o.x.assign(rec.x.end() - static_cast<long>(keep) * spr, rec.x.end());
        o.y.assign(rec.y.end() - static_cast<long>(keep) * spr, rec.y.end());
        o.rpm.assign(rec.rpm.end() - keep, rec.rpm.end());
      }
    }
  } catch (const std::exception& e) {
    return fail(std::string("features: ") + e.what());
  }
  return SimulationStatus{};
}

}  // namespace rubid
