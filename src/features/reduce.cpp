#include "rubid/features/reduce.h"
#include "rubid/util/format.h"

#include <gsl/gsl_interp.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <memory>
#include <sstream>

#include "rubid/util/units.h"
#include "rubid/features/feature_table.h"

namespace rubid {
namespace {

std::string Rpm1(double rpm) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << rpm << " rpm";
  return s.str();
}

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

struct InterpDeleter {
  void operator()(gsl_interp* p) const { gsl_interp_free(p); }
};
struct AccelDeleter {
  void operator()(gsl_interp_accel* p) const { gsl_interp_accel_free(p); }
};

// Subtracts the slow-roll bin's runout from every revolution of the record.
void SubtractSlowRoll(SlowRoll mode, const std::vector<int>& slow_revs, SynchronousRecord* r) {
  const int S = r->samples_per_rev;
  for (std::vector<double>* ch : {&r->x, &r->y}) {
    std::vector<double> mean(S, 0.0);
    for (int n : slow_revs)
      for (int j = 0; j < S; ++j) mean[j] += (*ch)[n * S + j] / slow_revs.size();
    std::vector<double> runout(S);
    if (mode == SlowRoll::kWaveform) {
      runout = mean;
    } else {  // the 1X component of the mean revolution
      std::complex<double> c = 0.0;
      for (int j = 0; j < S; ++j) c += mean[j] * std::polar(1.0, -2.0 * kPi * j / S);
      c *= 2.0 / S;
      for (int j = 0; j < S; ++j) runout[j] = std::real(c * std::polar(1.0, 2.0 * kPi * j / S));
    }
    for (std::size_t i = 0; i < ch->size(); ++i) (*ch)[i] -= runout[i % S];
  }
}

}  // namespace

std::string_view SlowRollName(SlowRoll s) {
  switch (s) {
    case SlowRoll::kVector: return "vector";
    case SlowRoll::kWaveform: return "waveform";
    default: return "off";
  }
}

bool ParseSlowRoll(std::string_view text, SlowRoll* s) {
  if (text == "off" || text == "none") *s = SlowRoll::kOff;
  else if (text == "vector") *s = SlowRoll::kVector;
  else if (text == "waveform") *s = SlowRoll::kWaveform;
  else return false;
  return true;
}

bool ReduceOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) { *why = m; return false; };
  if (samples_per_rev < 8 || samples_per_rev > 4096)
    return fail("samples per revolution must be in [8, 4096], not " + std::to_string(samples_per_rev));
  if (!(bin_rpm > 0.0 && bin_rpm <= 10000.0))
    return fail("speed bin width must be in (0, 10000] rpm, not " + FormatG(bin_rpm, 4));
  if (min_revs_per_bin < 1) return fail("min_revs_per_bin must be at least 1");
  if (speed_smoothing_revs < 1) return fail("speed_smoothing_revs must be at least 1");
  const double s = std::sin((probe_angle_y_deg - probe_angle_x_deg) * kPi / 180.0);
  if (!std::isfinite(s) || std::fabs(s) < 0.1)
    return fail("probe angles " + FormatG(probe_angle_x_deg, 4) + " and " + FormatG(probe_angle_y_deg, 4) +
                " deg are (nearly) parallel: they cannot resolve x and y");
  if (!(slow_roll_rpm >= 0.0)) return fail("slow-roll speed must be >= 0 rpm");
  if (!(max_gap_samples > 1.0)) return fail("max_gap_samples must be > 1");
  return features.IsValid(why);
}

bool OrderTrack(const RawRecord& raw, const Revolutions& revs, const ReduceOptions& options,
                TrackedRecord* tracked, std::vector<std::string>* notes, std::string* error) {
  if (!options.IsValid(error)) return false;
  const std::vector<double>& t = raw.time_s;
  const std::size_t n = t.size();
  if (n < 4 || raw.x_m.size() != n || raw.y_m.size() != n) {
    *error = "raw record: too few samples or channels of unequal length";
    return false;
  }
  const int S = options.samples_per_rev;
  *tracked = TrackedRecord();
  tracked->record.samples_per_rev = S;
  const double mean_dt = (t.back() - t.front()) / static_cast<double>(n - 1);
  const double ax = options.probe_angle_x_deg * kPi / 180.0;
  const double ay = options.probe_angle_y_deg * kPi / 180.0;
  const double cx = std::cos(ax), sx = std::sin(ax), cy = std::cos(ay), sy = std::sin(ay);
  const double det = cx * sy - sx * cy;
  constexpr int kMargin = 4;  // raw samples beyond each end, so the spline ends do not matter
  std::vector<double> wt, wx, wy;
  std::unique_ptr<gsl_interp_accel, AccelDeleter> acc(gsl_interp_accel_alloc());
  int gaps = 0;
  for (int r = 0; r < revs.count(); ++r) {
    if (!revs.used[r]) continue;
    const double a = revs.start_s[r], b = revs.start_s[r + 1];
    if (a < t.front() || b > t.back()) continue;  // not covered by the raw samples
    const std::size_t first = std::upper_bound(t.begin(), t.end(), a) - t.begin() - 1;
    const std::size_t last = std::lower_bound(t.begin(), t.end(), b) - t.begin();
    double max_dt = 0.0;
    for (std::size_t i = first; i < last; ++i) max_dt = std::max(max_dt, t[i + 1] - t[i]);
    if (max_dt > options.max_gap_samples * mean_dt) {
      if (gaps++ < 10)
        notes->push_back("data gap of " + FormatG(max_dt, 3) + " s in the revolution from t = " +
                         FormatG(a, 7) + " s; excluded");
      continue;
    }
    const std::size_t lo = first >= kMargin ? first - kMargin : 0;
    const std::size_t hi = std::min(n - 1, last + kMargin);
    const std::size_t m = hi - lo + 1;
    wt.resize(m), wx.resize(m), wy.resize(m);
    for (std::size_t i = 0; i < m; ++i) {
      wt[i] = t[lo + i] - a;  // relative time keeps the spline well conditioned
      wx[i] = raw.x_m[lo + i];
      wy[i] = raw.y_m[lo + i];
    }
    std::unique_ptr<gsl_interp, InterpDeleter> ix(gsl_interp_alloc(gsl_interp_cspline, m));
    std::unique_ptr<gsl_interp, InterpDeleter> iy(gsl_interp_alloc(gsl_interp_cspline, m));
    gsl_interp_init(ix.get(), wt.data(), wx.data(), m);
    gsl_interp_init(iy.get(), wt.data(), wy.data(), m);
    gsl_interp_accel_reset(acc.get());
    const double period = b - a;
    for (int j = 0; j < S; ++j) {
      const double s = period * j / S;
      const double px = gsl_interp_eval(ix.get(), wt.data(), wx.data(), s, acc.get());
      const double py = gsl_interp_eval(iy.get(), wt.data(), wy.data(), s, acc.get());
      tracked->record.x.push_back((sy * px - sx * py) / det);
      tracked->record.y.push_back((cx * py - cy * px) / det);
    }
    tracked->record.rpm.push_back(60.0 / period);
    tracked->rev_index.push_back(r);
  }
  if (gaps > 10) notes->push_back(std::to_string(gaps) + " revolutions excluded for data gaps");
  if (tracked->record.revs() == 0) {
    *error = "no revolution could be order-tracked";
    return false;
  }
  return true;
}

bool ReduceTracked(const TrackedRecord& tracked, SweepDirection direction,
                   const ReduceOptions& options, ReducedSweep* out, std::string* error) {
  *out = ReducedSweep();
  if (!options.IsValid(error)) return false;
  const SynchronousRecord& rec = tracked.record;
  const int S = rec.samples_per_rev, N = rec.revs();
  if (S != options.samples_per_rev || N == 0) {
    *error = "order-tracked record is empty or has another samples_per_rev";
    return false;
  }
  // Smoothed speed per revolution, for binning only.
  std::vector<double> speed(N);
  const int h = options.speed_smoothing_revs / 2;
  for (int i = 0; i < N; ++i) {
    const int lo = std::max(0, i - h), hi = std::min(N - 1, i + h);
    double s = 0.0;
    for (int k = lo; k <= hi; ++k) s += rec.rpm[k];
    speed[i] = s / (hi - lo + 1);
  }
  const int tail = std::max(1, N / 10);
  double start = 0.0, end = 0.0;
  for (int i = 0; i < tail; ++i) start += speed[i] / tail, end += speed[N - 1 - i] / tail;
  if (direction == SweepDirection::kUp && end < start - options.bin_rpm) {
    *error = "the speed falls from " + Rpm1(start) + " to " + Rpm1(end) +
             " but the sweep direction is 'up'";
    return false;
  }
  if (direction == SweepDirection::kDown && end > start + options.bin_rpm) {
    *error = "the speed rises from " + Rpm1(start) + " to " + Rpm1(end) +
             " but the sweep direction is 'down'";
    return false;
  }
  // A bin is a run of consecutive revolutions (no excluded one inside) with the same key, so that
  // a model can replay exactly those revolutions. A key met in several runs (an excluded
  // revolution mid-bin, a speed that comes back) keeps its longest run.
  std::map<long, std::vector<int>> bins;  // bin key -> record revolutions, consecutive
  int split = 0;
  for (int i = 0; i < N;) {
    const long key = std::lround(speed[i] / options.bin_rpm);
    int j = i + 1;
    while (j < N && std::lround(speed[j] / options.bin_rpm) == key &&
           tracked.rev_index[j] == tracked.rev_index[j - 1] + 1)
      ++j;
    std::vector<int>& run = bins[key];
    if (!run.empty()) ++split;
    if (j - i > static_cast<int>(run.size())) {
      run.resize(j - i);
      for (int k = i; k < j; ++k) run[k - i] = k;
    }
    i = j;
  }
  if (split > 0)
    out->notes.push_back(std::to_string(split) + " speed bin" + (split == 1 ? " was" : "s were") +
                         " met in more than one run of revolutions (an excluded revolution, a " +
                         "speed that came back); the longest run was used");

  // Probe noise: the second difference from revolution to revolution at equal shaft angle
  // cancels the sweep's slow drift; its robust scatter over sqrt(6) is the noise rms (per bin).
  std::vector<double> sigma_bins;
  for (const auto& [key, list] : bins) {
    std::vector<double> d2;
    for (std::size_t k = 2; k < list.size(); ++k) {
      const int a = list[k - 2], b = list[k - 1], c = list[k];
      for (const std::vector<double>* ch : {&rec.x, &rec.y})
        for (int j = 0; j < S; j += 2)
          d2.push_back(std::fabs((*ch)[c * S + j] - 2.0 * (*ch)[b * S + j] + (*ch)[a * S + j]));
    }
    if (d2.size() >= 16) sigma_bins.push_back(1.4826 * MedianOf(std::move(d2)) / std::sqrt(6.0));
  }
  // Bins where the motion itself varies from revolution to revolution (rub, transients after a
  // jump) overstate the noise; the calmest fifth of the bins does not.
  if (!sigma_bins.empty()) {
    std::sort(sigma_bins.begin(), sigma_bins.end());
    out->noise_estimate_m = sigma_bins[sigma_bins.size() / 5];
  }

  SynchronousRecord compensated;  // a copy only when compensating
  const SynchronousRecord& use = options.slow_roll == SlowRoll::kOff ? rec : compensated;
  if (options.slow_roll != SlowRoll::kOff) {
    compensated = rec;
    auto slow = bins.begin();
    if (options.slow_roll_rpm > 0.0) {
      const long want = std::lround(options.slow_roll_rpm / options.bin_rpm);
      for (auto it = bins.begin(); it != bins.end(); ++it)
        if (std::labs(it->first - want) < std::labs(slow->first - want)) slow = it;
    }
    SubtractSlowRoll(options.slow_roll, slow->second, &compensated);
    double mean_rpm = 0.0;
    for (int i : slow->second) mean_rpm += rec.rpm[i] / slow->second.size();
    out->notes.push_back("slow-roll " + std::string(SlowRollName(options.slow_roll)) +
                          " compensation from the bin at " + Rpm1(mean_rpm) + " (" +
                         std::to_string(slow->second.size()) + " revolutions)");
  }

  FeatureOptions fopt = options.features;
  fopt.period_noise_m =
      options.period_noise_m >= 0.0 ? options.period_noise_m : 6.0 * out->noise_estimate_m;
  int dropped = 0;
  auto reduce_bin = [&](const std::vector<int>& list) {
    if (static_cast<int>(list.size()) < options.min_revs_per_bin) {
      ++dropped;
      return;
    }
    SynchronousRecord bin;
    bin.samples_per_rev = S;
    for (int i : list) {
      bin.x.insert(bin.x.end(), use.x.begin() + i * S, use.x.begin() + (i + 1) * S);
      bin.y.insert(bin.y.end(), use.y.begin() + i * S, use.y.begin() + (i + 1) * S);
      bin.rpm.push_back(rec.rpm[i]);
    }
    out->bins.push_back(ExtractFeatures(bin, fopt));
    out->spectra.push_back(ComputeFullSpectrum(bin));
    out->first_rev.push_back(tracked.rev_index[list.front()]);
    out->rev_count.push_back(static_cast<int>(list.size()));
  };
  if (direction == SweepDirection::kUp)
    for (auto it = bins.begin(); it != bins.end(); ++it) reduce_bin(it->second);
  else
    for (auto it = bins.rbegin(); it != bins.rend(); ++it) reduce_bin(it->second);
  if (dropped > 0)
    out->notes.push_back(std::to_string(dropped) + " speed bin" + (dropped == 1 ? "" : "s") +
                         " with fewer than " + std::to_string(options.min_revs_per_bin) +
                         " revolutions dropped");
  if (out->bins.empty()) {
    *error = "no speed bin has " + std::to_string(options.min_revs_per_bin) +
             " usable revolutions (bin width " + FormatG(options.bin_rpm, 4) + " rpm)";
    return false;
  }
  return true;
}

bool ReduceRecord(const RawRecord& raw, const Revolutions& revs, SweepDirection direction,
                  const ReduceOptions& options, ReducedSweep* out, std::string* error) {
  TrackedRecord tracked;
  std::vector<std::string> notes;
  if (!OrderTrack(raw, revs, options, &tracked, &notes, error)) return false;
  if (!ReduceTracked(tracked, direction, options, out, error)) return false;
  out->notes.insert(out->notes.begin(), notes.begin(), notes.end());
  return true;
}

bool OrderTrackStored(const Sweep& sweep, const RawRecord& raw, Revolutions* revs,
                      TrackedRecord* tracked, std::string* error) {
  revs->start_s = sweep.angle_start_s.empty() ? sweep.revolution_start_s : sweep.angle_start_s;
  revs->used = sweep.revolution_used;
  ReduceOptions ro;
  ro.samples_per_rev = sweep.info.samples_per_rev > 0 ? sweep.info.samples_per_rev : 128;
  ro.probe_angle_x_deg = sweep.info.probe_angle_x_deg;
  ro.probe_angle_y_deg = sweep.info.probe_angle_y_deg;
  std::vector<std::string> notes;
  return OrderTrack(raw, *revs, ro, tracked, &notes, error);
}

bool FullSpectrumFromRaw(const Sweep& sweep, FullSpectrumTable* table, std::string* error) {
  const std::string where = "sweep '" + sweep.info.name + "': full spectrum from the raw channels: ";
  const ReducedColumn* first = sweep.reduced.Find("first_rev");
  const ReducedColumn* count = sweep.reduced.Find("bin_revs");
  if (!sweep.raw || !first || !count || sweep.revolution_start_s.size() < 2) {
    *error = where + "the sweep has no raw channels or revolution spans";
    return false;
  }
  if (sweep.info.slow_roll != "off") {
    *error = where + "slow-roll compensated (" + sweep.info.slow_roll + "), not redone here";
    return false;
  }
  Revolutions revs;
  TrackedRecord tracked;
  if (!OrderTrackStored(sweep, *sweep.raw, &revs, &tracked, error)) {
    *error = where + *error;
    return false;
  }
  const int S = tracked.record.samples_per_rev;
  std::vector<int> at(revs.start_s.size(), -1);  // revolution -> tracked index
  for (std::size_t k = 0; k < tracked.rev_index.size(); ++k) at[tracked.rev_index[k]] = static_cast<int>(k);
  std::vector<FullSpectrum> spectra;
  for (std::size_t b = 0; b < first->values.size(); ++b) {
    SynchronousRecord rec;
    rec.samples_per_rev = S;
    const double f0 = first->values[b], c0 = count->values[b];
    if (!(f0 >= 0 && f0 < at.size() && c0 >= 1 && c0 <= at.size())) {
      *error = where + "bin " + std::to_string(b) + ": first_rev/bin_revs outside the revolutions";
      return false;
    }
    const int r0 = static_cast<int>(f0), n = static_cast<int>(c0);
    for (int r = r0; r < r0 + n; ++r) {
      const int k = r >= 0 && r < static_cast<int>(at.size()) ? at[r] : -1;
      if (k < 0) continue;
      rec.x.insert(rec.x.end(), tracked.record.x.begin() + k * S, tracked.record.x.begin() + (k + 1) * S);
      rec.y.insert(rec.y.end(), tracked.record.y.begin() + k * S, tracked.record.y.begin() + (k + 1) * S);
      rec.rpm.push_back(tracked.record.rpm[k]);
    }
    if (rec.rpm.empty()) {
      *error = where + "bin " + std::to_string(b) + " has no usable revolution";
      return false;
    }
    spectra.push_back(ComputeFullSpectrum(rec));
  }
  *table = MakeFullSpectrumTable(spectra);
  return true;
}

}  // namespace rubid
