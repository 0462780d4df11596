// Raw test records straight from the simulator, as `rubid synth` makes them (Advance at the
// sample times, seeded std::mt19937_64 noise on the probe axes), but starting wherever the test
// wants: from rest, mid-transient (the record begins some revolutions after the shaft started),
// or settled. Alongside: the true state at every mark and the noise-free features per bin.
#pragma once

#include <algorithm>
#include <random>
#include <stdexcept>
#include <vector>

#include "rubid/features/features.h"
#include "rubid/fit/fit_data.h"
#include "rubid/measurements/raw_record.h"
#include "rubid/simulate/simulate.h"
#include "rubid/model/speed_profile.h"
#include "rubid/util/units.h"

namespace rubid::test {

struct RecordSpec {
  Model model;                     // the truth; model.d is the clearance
  double rpm0 = 2100.0;            // shaft speed at t = 0, rpm
  double rate_rpm_per_s = -20.0;   // ramp from t = 0 (negative: a run-down)
  double duration_s = 4.0;         // of the shaft's motion from t = 0
  State start;                     // the state at t = 0 (default: rest)
  int first_rev = 0;               // the record's first keyphasor mark is the shaft's mark n
  double lead_revs = 0.3;          // raw samples begin this long before the first mark (t >= 0)
  double sample_rate_hz = 4096.0;  // raw sampling
  double noise_m = 0.5e-6;         // probe noise, m rms, per sample and probe
  double probe_angle_x_deg = 0.0, probe_angle_y_deg = 90.0;
  int samples_per_rev = 32;        // synchronous samples per revolution for the features
  double bin_rpm = 20.0;
  std::uint64_t seed = 1;
  double rtol = 1e-10;
};

struct TrueRecord {
  FitSweep sweep;                // marks, bins, features of the noisy samples, scatter, noise
  RawRecord raw;                 // noisy probe readings along the probe axes
  std::vector<Features> truth;   // noise-free features per bin
  std::vector<State> at_mark;    // true state at each record mark
  double max_y_m = 0.0;          // largest y over the samples of the record
  std::vector<double> contact_entries_s;  // times the shaft met the stop (t >= first mark)
};

// How many of the given times fall in [a, b).
inline int CountIn(const std::vector<double>& times, double a, double b) {
  return static_cast<int>(std::count_if(times.begin(), times.end(),
                                        [&](double t) { return t >= a && t < b; }));
}

inline TrueRecord SimulateRecord(const RecordSpec& spec) {
  TrueRecord out;
  const SpeedProfile ramp = SpeedProfile::Ramp(spec.rpm0, spec.rate_rpm_per_s, spec.duration_s);
  const int S = spec.samples_per_rev;
  std::vector<double> marks;
  for (int n = spec.first_rev;; ++n) {
    const double t = ramp.TimeAtAngle(2 * kPi * n);
    if (t > spec.duration_s) break;
    marks.push_back(t);
  }
  const int revs = static_cast<int>(marks.size()) - 1;
  // Requests: synchronous samples (kind 0, index n * S + j; j = 0 is a mark) and raw ones (1).
  std::vector<std::pair<double, std::pair<int, long>>> req;
  for (int r = 0; r <= revs; ++r) {
    for (int j = 0; j < (r < revs ? S : 1); ++j) {
      req.push_back({ramp.TimeAtAngle(2 * kPi * (spec.first_rev + r + double(j) / S)), {0, long(r) * S + j}});
    }
  }
  const double period = marks[1] - marks[0];
  const double t_raw = std::max(0.0, marks.front() - spec.lead_revs * period);
  for (long i = 0;; ++i) {
    const double t = t_raw + i / spec.sample_rate_hz;
    if (t > marks.back()) break;
    req.push_back({t, {1, i}});
  }
  std::stable_sort(req.begin(), req.end(), [](auto& a, auto& b) { return a.first < b.first; });
  std::vector<double> times;
  for (auto& q : req) times.push_back(q.first);
  // t = 0 itself is the start state; Advance samples (t, t_end].
  Phase phase;
  phase.s = spec.start;
  phase.mode = ConsistentMode(spec.model, ramp, 0.0, phase.s);
  IntegratorOptions io;
  io.rtol = spec.rtol;
  io.record_events = true;
  SimulationStats stats;
  std::vector<SampleT<double>> samples;
  std::vector<double> later;
  for (double t : times) later.push_back(std::max(t, 1e-12));
  const SimulationStatus st =
      Advance(spec.model, ramp, io, &phase, marks.back(), later, &samples, &stats);
  if (!st.ok) throw std::runtime_error(st.message);
  for (const SimulationStats::Event& e : stats.log) {
    if (e.kind == 0 && e.mode_after.contact && e.t >= marks.front()) {
      out.contact_entries_s.push_back(e.t);  // EventKind::kContact into contact
    }
  }
  if (samples.size() != req.size()) throw std::runtime_error("sample count");

  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> gauss(0.0, spec.noise_m);
  SynchronousRecord clean, noisy;
  clean.samples_per_rev = noisy.samples_per_rev = S;
  clean.x.resize(long(revs) * S), clean.y.resize(long(revs) * S);
  out.at_mark.resize(revs + 1);
  const double ax = spec.probe_angle_x_deg * kPi / 180, ay = spec.probe_angle_y_deg * kPi / 180;
  for (size_t k = 0; k < req.size(); ++k) {
    const SampleT<double>& s = samples[k];
    out.max_y_m = std::max(out.max_y_m, s.y);
    const auto [kind, i] = req[k].second;
    if (kind == 1) {
      out.raw.time_s.push_back(req[k].first);
      out.raw.x_m.push_back(float(s.x * std::cos(ax) + s.y * std::sin(ax) + gauss(rng)));
      out.raw.y_m.push_back(float(s.x * std::cos(ay) + s.y * std::sin(ay) + gauss(rng)));
      continue;
    }
    if (i % S == 0) out.at_mark[i / S] = State{s.x, s.y, s.vx, s.vy};
    if (i < long(revs) * S) clean.x[i] = s.x, clean.y[i] = s.y;
  }
  for (int r = 0; r < revs; ++r) clean.rpm.push_back(60.0 / (marks[r + 1] - marks[r]));
  noisy = clean;
  for (double& v : noisy.x) v += gauss(rng);
  for (double& v : noisy.y) v += gauss(rng);

  FitSweep& f = out.sweep;
  f.name = "record";
  f.synthetic = true;
  f.clearance_m = spec.model.d;
  f.down = spec.rate_rpm_per_s < 0;
  f.rig_m_kg = spec.model.m, f.rig_c_kg_per_s = spec.model.c, f.rig_k_N_per_m = spec.model.k;
  f.samples_per_rev = S;
  f.bin_rpm = spec.bin_rpm;
  f.rev_start_s = marks;
  BinningOptions b;
  b.bin_rpm = spec.bin_rpm;
  b.down = f.down;
  f.bins = BinLikeReduction(marks, {}, b);
  f.noise_m = spec.noise_m;
  auto bin_of = [&](const SynchronousRecord& all, const std::vector<int>& list) {
    SynchronousRecord rec;
    rec.samples_per_rev = S;
    for (int r : list) {
      rec.x.insert(rec.x.end(), all.x.begin() + long(r) * S, all.x.begin() + long(r + 1) * S);
      rec.y.insert(rec.y.end(), all.y.begin() + long(r) * S, all.y.begin() + long(r + 1) * S);
      rec.rpm.push_back(all.rpm[r]);
    }
    return rec;
  };
  for (const std::vector<int>& list : f.bins) {
    const SynchronousRecord n = bin_of(noisy, list);
    f.measured.push_back(ExtractFeatures(n, FeatureOptions{}));
    f.scatter.push_back(RevolutionScatter(n));
    out.truth.push_back(ExtractFeatures(bin_of(clean, list), FeatureOptions{}));
  }
  return out;
}

}  // namespace rubid::test
