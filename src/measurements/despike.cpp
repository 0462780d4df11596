#include "rubid/measurements/despike.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace rubid {
namespace {

// Median of v[lo, hi] (inclusive), through a small scratch buffer.
double WindowMedian(const std::vector<float>& v, std::size_t lo, std::size_t hi,
                    std::vector<double>* scratch) {
  scratch->assign(v.begin() + lo, v.begin() + hi + 1);
  const auto mid = scratch->begin() + scratch->size() / 2;
  std::nth_element(scratch->begin(), mid, scratch->end());
  return *mid;
}

double RunningMedian(const std::vector<float>& v, std::size_t i, int h, std::vector<double>* w) {
  const std::size_t lo = i >= static_cast<std::size_t>(h) ? i - h : 0;
  const std::size_t hi = std::min(v.size() - 1, i + h);
  return WindowMedian(v, lo, hi, w);
}

// Probe noise, robust: 1.4826 MAD of the third difference over sqrt(20) (its variance for white
// noise), over at most ~1e6 evenly spaced samples. Not the residual from the running median:
// where the signal is steep against the noise the window is monotone and that residual is 0.
// The third difference of the motion is small (A (2 pi / N)^3: 0.05 um for 85 um at N = 73).
double NoiseSigma(const std::vector<float>& v) {
  const std::size_t n = v.size() - 3, stride = std::max<std::size_t>(1, n / 1000000);
  std::vector<double> d;
  d.reserve(n / stride + 1);
  for (std::size_t i = 0; i < n; i += stride)
    d.push_back(std::fabs(double(v[i + 3]) - 3.0 * v[i + 2] + 3.0 * v[i + 1] - v[i]));
  const auto mid = d.begin() + d.size() / 2;
  std::nth_element(d.begin(), mid, d.end());
  return 1.4826 * *mid / std::sqrt(20.0);
}

// Median second difference around i (over +-2h): the local curvature, robust to a spike's own
// second differences (at most 5 of them).
double Curvature(const std::vector<float>& v, std::size_t i, int h, std::vector<double>* w) {
  const std::size_t lo = std::max<std::size_t>(1, i >= 2u * h ? i - 2 * h : 0);
  const std::size_t hi = std::min(v.size() - 2, i + 2 * h);
  w->clear();
  for (std::size_t j = lo; j <= hi; ++j) w->push_back(double(v[j - 1]) - 2.0 * v[j] + v[j + 1]);
  const auto mid = w->begin() + w->size() / 2;
  std::nth_element(w->begin(), mid, w->end());
  return *mid;
}

// Least-squares line through v[lo, lo + n), evaluated at sample j.
double LineAt(const std::vector<float>& v, std::size_t lo, int n, std::size_t j) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int q = 0; q < n; ++q) {
    const double y = v[lo + q];
    sx += q, sy += y, sxx += double(q) * q, sxy += q * y;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double x = static_cast<double>(j) - static_cast<double>(lo);
  return (sy - slope * sx) / n + slope * x;
}

// A run [a, b] of departures r (same sign) is a spike if it departs, with that sign and by at
// least half of r, from the lines fitted on each side there is room for.
bool IsSpike(const std::vector<float>& v, std::size_t a, std::size_t b, const std::vector<double>& r,
             int fit) {
  const bool left = a >= static_cast<std::size_t>(fit);
  const bool right = b + fit < v.size();
  if (!left && !right) return false;
  const double sign = r[0] > 0 ? 1.0 : -1.0;
  for (std::size_t j = a; j <= b; ++j) {
    const double rj = r[j - a];
    if (sign * rj <= 0) return false;
    if (left && sign * (v[j] - LineAt(v, a - fit, fit, j)) < 0.5 * std::fabs(rj)) return false;
    if (right && sign * (v[j] - LineAt(v, b + 1, fit, j)) < 0.5 * std::fabs(rj)) return false;
  }
  return true;
}

std::string Fmt(double v, int precision) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

}  // namespace

bool DespikeOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) { *why = m; return false; };
  if (half_window < 2 || half_window > 64) return fail("despike half_window must be in [2, 64] samples");
  if (!(threshold_sigmas >= 3.0)) return fail("despike threshold must be at least 3 sigma");
  if (max_spike_samples < 1 || max_spike_samples > half_window)
    return fail("despike max_spike_samples must be in [1, half_window]");
  if (fit_samples < 2) return fail("despike fit_samples must be at least 2");
  return true;
}

void DespikeChannel(const DespikeOptions& o, std::vector<float>* values, DespikeResult* out) {
  *out = DespikeResult();
  std::vector<float>& v = *values;
  const int h = o.half_window;
  if (v.size() < static_cast<std::size_t>(2 * (h + o.fit_samples) + 1)) return;
  std::vector<double> w;
  // A noise-free record has sigma 0: a floor of 1 nm (probes resolve ~0.1 um) stops rounding
  // from counting as spikes.
  out->sigma = std::max(NoiseSigma(v), 1e-9);
  const double base = o.threshold_sigmas * out->sigma, bias = 0.25 * h * h;
  std::vector<double> median, resid;  // of the current run of departures
  std::vector<std::pair<std::size_t, double>> replace;
  std::size_t run_start = 0;
  auto close_run = [&]() {  // the run is [run_start, run_start + len)
    const std::size_t len = median.size();
    if (len > 0 && len <= static_cast<std::size_t>(o.max_spike_samples) &&
        IsSpike(v, run_start, run_start + len - 1, resid, o.fit_samples)) {
      out->spike_first.push_back(run_start);
      out->spike_samples.push_back(static_cast<int>(len));
      for (std::size_t j = 0; j < len; ++j) replace.emplace_back(run_start + j, median[j]);
    }
    median.clear(), resid.clear();
  };
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double m = RunningMedian(v, i, h, &w), r = v[i] - m;
    const bool departs = std::fabs(r) > base && std::fabs(r) > base + bias * std::fabs(Curvature(v, i, h, &w));
    if (!departs) {
      if (!median.empty()) close_run();
      continue;
    }
    if (median.empty()) run_start = i;
    median.push_back(m), resid.push_back(r);
  }
  close_run();
  for (const auto& [i, m] : replace) {
    out->index.push_back(i);
    out->original.push_back(v[i]);
    v[i] = static_cast<float>(m);
  }
}

void RestoreChannel(const DespikeResult& r, std::vector<float>* values) {
  for (std::size_t k = 0; k < r.index.size(); ++k) (*values)[r.index[k]] = r.original[k];
}

std::string DespikeFinding(std::string_view channel, const DespikeOptions& o, const DespikeResult& r,
                           const std::vector<double>& time_s) {
  if (r.spikes() == 0) return "";
  std::ostringstream s;
  s << "despiked " << channel << ": " << r.spikes() << " spike" << (r.spikes() == 1 ? "" : "s") << " ("
    << r.index.size() << " sample" << (r.index.size() == 1 ? "" : "s") << ") departing more than "
    << Fmt(o.threshold_sigmas, 3) << " sigma (" << Fmt(o.threshold_sigmas * r.sigma * 1e6, 3)
    << " um) from the " << 2 * o.half_window + 1 << "-sample running median, replaced by it; at t =";
  const std::size_t shown = std::min<std::size_t>(r.spikes(), 8);
  for (std::size_t k = 0; k < shown; ++k)
    s << (k ? ", " : " ") << Fmt(time_s[r.spike_first[k]], 7);
  s << (shown < r.spikes() ? ", ... s" : " s");
  return s.str();
}

}  // namespace rubid
