#include "rubid/measurements/keyphasor.h"
#include "rubid/util/format.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace rubid {
namespace {

// Median, lower and upper quantiles (q, 1 - q) and the median absolute deviation from the
// median, with one working copy of the signal.
struct Levels {
  double median, lo, hi, mad;
};
Levels SignalLevels(const std::vector<float>& v, double q) {
  std::vector<float> w(v);
  const std::size_t n = w.size(), mid = n / 2;
  const auto k_lo = static_cast<std::size_t>(q * (n - 1));
  const std::size_t k_hi = n - 1 - k_lo;
  std::nth_element(w.begin(), w.begin() + mid, w.end());
  Levels l;
  l.median = w[mid];
  // Below mid are the smaller half, above it the larger: each quantile is found in its half.
  std::nth_element(w.begin() + mid, w.begin() + k_hi, w.end());
  l.hi = w[k_hi];
  std::nth_element(w.begin(), w.begin() + k_lo, w.begin() + mid + 1);
  l.lo = w[k_lo];
  for (std::size_t i = 0; i < n; ++i) w[i] = std::fabs(v[i] - static_cast<float>(l.median));
  std::nth_element(w.begin(), w.begin() + mid, w.end());
  l.mad = w[mid];
  return l;
}

// Median of p[lo, hi).
double Median(const std::vector<double>& p, int lo, int hi) {
  std::vector<double> w(p.begin() + lo, p.begin() + hi);
  std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
  return w[w.size() / 2];
}

double LocalMedian(const std::vector<double>& p, int i, int window) {
  const int n = static_cast<int>(p.size());
  const int lo = std::max(0, i - window), hi = std::min(n, i + window + 1);
  return Median(p, lo, hi);
}

}  // namespace

bool KeyphasorOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) { *why = m; return false; };
  if (!(hysteresis > 0.0 && hysteresis < 0.9)) return fail("keyphasor hysteresis must be in (0, 0.9)");
  if (!(outlier_fraction >= 0.0 && outlier_fraction < 0.01))
    return fail("keyphasor outlier_fraction must be in [0, 0.01)");
  if (!(min_swing_to_noise > 1.0)) return fail("keyphasor min_swing_to_noise must be > 1");
  if (min_pulses < 2) return fail("keyphasor min_pulses must be at least 2");
  if (!(missing_ratio > 1.0)) return fail("missing_ratio must be > 1");
  if (!(glitch_ratio > 0.0 && glitch_ratio < 1.0)) return fail("glitch_ratio must be in (0, 1)");
  if (median_window < 1) return fail("median_window must be at least 1");
  if (!(max_rpm > 0.0)) return fail("max_rpm must be > 0");
  if (min_samples_per_rev < 2) return fail("min_samples_per_rev must be at least 2");
  return true;
}

bool FindKeyphasorEdges(const std::vector<double>& t, const std::vector<float>& v,
                        const KeyphasorOptions& options, std::vector<double>* edges,
                        std::string* error) {
  edges->clear();
  if (!options.IsValid(error)) return false;
  if (v.size() < 3 || v.size() != t.size()) {
    *error = "keyphasor: too few samples (" + std::to_string(v.size()) + ")";
    return false;
  }
  const Levels levels = SignalLevels(v, options.outlier_fraction);
  const double median = levels.median, lo = levels.lo, hi = levels.hi;
  const double noise = 1.4826 * levels.mad;
  const double dir = (hi - median) > (median - lo) ? 1.0 : -1.0;  // projection or notch
  const double swing = dir > 0 ? hi - median : median - lo;
  if (!(swing > 0.0) || swing < options.min_swing_to_noise * noise) {
    *error = "keyphasor: no pulses (the signal swings " + FormatG(swing, 4) + " V about its median " +
             FormatG(median, 4) + " V, noise " + FormatG(noise, 4) + " V rms)";
    return false;
  }
  // u: signal toward the pulse, in units of the swing; the half level is 0.5.
  auto u = [&](std::size_t i) { return dir * (v[i] - median) / swing; };
  const double enter = 0.5 + 0.5 * options.hysteresis, leave = 0.5 - 0.5 * options.hysteresis;
  bool in_pulse = u(0) > 0.5;  // a pulse under way at the start gives no edge
  double crossing = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 1; i < v.size(); ++i) {
    const double a = u(i - 1), b = u(i);
    if (in_pulse) {
      if (b <= leave) in_pulse = false, crossing = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    if (a <= 0.5 && b > 0.5) crossing = t[i - 1] + (0.5 - a) / (b - a) * (t[i] - t[i - 1]);
    if (b >= enter) {
      in_pulse = true;
      if (!std::isnan(crossing)) edges->push_back(crossing);
    }
  }
  return true;
}

bool RevolutionsFromEdges(const std::vector<double>& e, double sample_interval_s,
                          const KeyphasorOptions& options, Revolutions* revs, std::string* error) {
  *revs = Revolutions();
  if (!options.IsValid(error)) return false;
  const int n = static_cast<int>(e.size());
  if (n < options.min_pulses) {
    *error = "only " + std::to_string(n) + " keyphasor pulse" + (n == 1 ? "" : "s") +
             " found; at least " + std::to_string(options.min_pulses) + " are needed";
    return false;
  }
  std::vector<double> raw_periods(n - 1);
  for (int i = 0; i + 1 < n; ++i) raw_periods[i] = e[i + 1] - e[i];

  // Glitches: an interval much shorter than the local median. Drop whichever of its two edges
  // leaves the neighbouring intervals closest to the median.
  std::vector<double>& kept = revs->start_s;
  kept.push_back(e[0]);
  const double inf = std::numeric_limits<double>::infinity();
  for (int j = 1; j < n; ++j) {
    const double c = e[j], l = kept.back();
    const double m = LocalMedian(raw_periods, j - 1, options.median_window);
    if (c - l >= options.glitch_ratio * m) {
      kept.push_back(c);
      continue;
    }
    double drop_c = 0.0, drop_l = 0.0;
    if (j + 1 < n) {
      drop_c += std::fabs(e[j + 1] - l - m);
      drop_l += std::fabs(e[j + 1] - c - m);
    } else {
      drop_l = inf;  // the last edge: keep what came before
    }
    if (kept.size() >= 2) {
      const double prev = kept[kept.size() - 2];
      drop_c += std::fabs(l - prev - m);
      drop_l += std::fabs(c - prev - m);
    }
    const double glitch = drop_l < drop_c ? l : c;
    if (drop_l < drop_c) kept.back() = c;
    revs->findings.push_back(
        {KeyphasorFinding::Kind::kGlitch, glitch,
         "keyphasor glitch at t = " + FormatG(glitch, 7) + " s: an extra pulse " +
             FormatG((c - l) / m, 2) + " rev from its neighbour; ignored"});
  }
  int count = static_cast<int>(kept.size()) - 1;
  if (count + 1 < options.min_pulses) {
    *error = "only " + std::to_string(count + 1) + " keyphasor pulses remain after removing " +
             "glitches; at least " + std::to_string(options.min_pulses) + " are needed";
    return false;
  }
  std::vector<double> periods(count);
  for (int i = 0; i < count; ++i) periods[i] = kept[i + 1] - kept[i];

  // Missing pulses: the revolution is split into the whole number of revolutions it spans (so
  // that revolution indices stay shaft revolutions for a replay) and those are excluded.
  std::vector<double> starts{kept[0]};
  std::vector<std::uint8_t> used;
  for (int i = 0; i < count; ++i) {
    const double m = LocalMedian(periods, i, options.median_window);
    const double ratio = periods[i] / m;
    if (ratio > options.missing_ratio) {
      const long parts = std::max(2L, std::lround(ratio));
      for (long k = 1; k < parts; ++k) starts.push_back(kept[i] + periods[i] * k / parts);
      used.insert(used.end(), parts, 0);
      revs->findings.push_back(
          {KeyphasorFinding::Kind::kMissingPulse, kept[i],
           "missing keyphasor pulse: the revolution from t = " + FormatG(kept[i], 7) + " s lasts " +
               FormatG(ratio, 3) + " x its neighbours (" + std::to_string(parts - 1) + " pulse" +
               (parts == 2 ? "" : "s") + " missing); split into " + std::to_string(parts) +
               ", excluded"});
    } else if (ratio < options.glitch_ratio) {
      used.push_back(0);
      revs->findings.push_back(
          {KeyphasorFinding::Kind::kGlitch, kept[i],
           "keyphasor: the revolution from t = " + FormatG(kept[i], 7) + " s lasts only " +
               FormatG(ratio, 3) + " x its neighbours; excluded"});
    } else {
      used.push_back(1);
    }
    starts.push_back(kept[i + 1]);
  }
  kept = std::move(starts);
  revs->used = std::move(used);
  count = static_cast<int>(revs->used.size());
  periods.resize(count);
  for (int i = 0; i < count; ++i) periods[i] = kept[i + 1] - kept[i];
  for (int i = 0; i < count; ++i) {
    if (!revs->used[i]) continue;
    const double rpm = 60.0 / periods[i];
    if (rpm > options.max_rpm) {
      *error = "speed " + FormatG(rpm, 6) + " rpm at t = " + FormatG(kept[i], 7) +
               " s is out of range (above " + FormatG(options.max_rpm, 6) + " rpm)";
      return false;
    }
    if (sample_interval_s > 0.0 && periods[i] / sample_interval_s < options.min_samples_per_rev) {
      *error = "speed " + FormatG(rpm, 6) + " rpm at t = " + FormatG(kept[i], 7) +
               " s is out of range for the sample rate " + FormatG(1.0 / sample_interval_s, 6) +
               " Hz: " + FormatG(periods[i] / sample_interval_s, 3) +
               " samples per revolution, at least " + std::to_string(options.min_samples_per_rev) +
               " are needed";
      return false;
    }
  }
  if (std::count(revs->used.begin(), revs->used.end(), 1) == 0) {
    *error = "no usable revolution between the keyphasor pulses";
    return false;
  }
  return true;
}

bool RevolutionsFromKeyphasor(const std::vector<double>& t, const std::vector<float>& v,
                              const KeyphasorOptions& options, Revolutions* revs,
                              std::string* error) {
  std::vector<double> edges;
  if (!FindKeyphasorEdges(t, v, options, &edges, error)) return false;
  const double dt = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  return RevolutionsFromEdges(edges, dt, options, revs, error);
}

bool RevolutionsFromSpeed(const std::vector<double>& t, const std::vector<float>& rpm,
                          const KeyphasorOptions& options, Revolutions* revs,
                          std::string* error) {
  if (t.size() < 2 || rpm.size() != t.size()) {
    *error = "speed_rpm: too few samples (" + std::to_string(t.size()) + ")";
    return false;
  }
  std::vector<double> edges{t[0]};
  double turns = 0.0;  // revolutions since the first sample
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double dt = t[i] - t[i - 1];
    const double next = turns + 0.5 * (rpm[i - 1] + rpm[i]) / 60.0 * dt;
    for (double k = std::floor(turns) + 1.0; k <= next; k += 1.0)
      edges.push_back(t[i - 1] + (k - turns) / (next - turns) * dt);
    turns = next;
  }
  const double dt = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  return RevolutionsFromEdges(edges, dt, options, revs, error);
}

}  // namespace rubid
