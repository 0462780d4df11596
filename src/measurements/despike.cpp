#include "rubid/measurements/despike.h"
#include "rubid/util/format.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace rubid {
namespace {

// The reference of sample i: the least-squares quadratic a + b q^2 (+ odd terms, which a
// symmetric fit decouples) through v[i -+ q], q = g+1 .. g+F, at q = 0. Its weights solve the
// 2x2 normal equations once.
class Reference {
 public:
  Reference(int gap, int fit) : gap_(gap) {
    double n = 2.0 * fit, s2 = 0, s4 = 0;
    for (int k = 1; k <= fit; ++k) {
      const double q2 = double(gap + k) * (gap + k);
      s2 += 2 * q2, s4 += 2 * q2 * q2;
    }
    for (int k = 1; k <= fit; ++k) {
      const double q2 = double(gap + k) * (gap + k);
      w_.push_back((s4 - q2 * s2) / (n * s4 - s2 * s2));
    }
  }
  std::size_t reach() const { return gap_ + w_.size(); }
  double At(const std::vector<float>& v, std::size_t i) const {
    double r = 0.0;
    for (std::size_t k = 0; k < w_.size(); ++k) {
      const std::size_t q = gap_ + 1 + k;
      r += w_[k] * (double(v[i - q]) + v[i + q]);
    }
    return r;
  }

 private:
  std::size_t gap_;
  std::vector<double> w_;
};

// 1.4826 MAD of sample - reference, over at most ~1e6 evenly spaced samples.
double ResidualSigma(const std::vector<float>& v, const Reference& ref) {
  const std::size_t lo = ref.reach(), hi = v.size() - ref.reach();
  const std::size_t stride = std::max<std::size_t>(1, (hi - lo) / 1000000);
  std::vector<double> r;
  r.reserve((hi - lo) / stride + 1);
  for (std::size_t i = lo; i < hi; i += stride) r.push_back(std::fabs(v[i] - ref.At(v, i)));
  const auto mid = r.begin() + r.size() / 2;
  std::nth_element(r.begin(), mid, r.end());
  return 1.4826 * *mid;
}

// Median second difference over [lo, hi] outside the run [a, b] widened by one: the local
// curvature without the spike's own (or an impact's kink's) second differences.
double Curvature(const std::vector<float>& v, std::size_t lo, std::size_t hi, std::size_t a,
                 std::size_t b) {
  std::vector<double> d;
  for (std::size_t j = std::max<std::size_t>(lo, 1); j <= std::min(hi, v.size() - 2); ++j)
    if (j + 1 < a || j > b + 1) d.push_back(double(v[j - 1]) - 2.0 * v[j] + v[j + 1]);
  if (d.empty()) return 0.0;
  const auto mid = d.begin() + d.size() / 2;
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

// Extrapolates to sample j the line through v[from], v[from + step], v[from + 2 step] after
// removing the curvature c about `from` (step +1: the right side, -1: the left).
double SideLine(const std::vector<float>& v, std::size_t from, int step, double c, std::size_t j) {
  double u[3];
  for (int q = 0; q < 3; ++q) u[q] = v[from + q * step] - 0.5 * c * q * q;
  const double slope = (u[2] - u[0]) / 2.0, mean = (u[0] + u[1] + u[2]) / 3.0;
  const double x = (double(j) - double(from)) * step;  // q of j (negative: beyond `from`)
  return mean + slope * (x - 1.0) + 0.5 * c * x * x;
}

// Whether the departures r of the run [a, b] are a spike (see the header's two guards).
bool IsSpike(const std::vector<float>& v, std::size_t a, std::size_t b, const std::vector<double>& r,
             const std::vector<double>& replacement, const Reference& ref, double sigma) {
  const double sign = r[0] > 0 ? 1.0 : -1.0;
  double peak = 0.0;
  for (double rj : r) {
    if (sign * rj <= 0) return false;
    peak = std::max(peak, std::fabs(rj));
  }
  const std::size_t reach = ref.reach();
  if (a < 2 * reach || b + 2 * reach >= v.size()) return false;
  // The echo guard: with the run replaced, its neighbours must depart by less than half its
  // peak. A spike's echo then vanishes; the echo of a spike next door (or an impact) does not.
  const std::size_t lo = a - 2 * reach;
  std::vector<float> w(v.begin() + lo, v.begin() + b + 2 * reach + 1);
  for (std::size_t j = a; j <= b; ++j) w[j - lo] = static_cast<float>(replacement[j - a]);
  for (std::size_t j = a - reach; j <= b + reach; ++j)
    if ((j < a || j > b) && std::fabs(w[j - lo] - ref.At(w, j - lo)) >= 0.5 * peak) return false;
  const double c = Curvature(v, a - 2 * reach, b + 2 * reach, a, b);
  for (std::size_t j = a; j <= b; ++j) {  // the nearer-side guard
    const std::size_t dl = j - a + 1, dr = b + 1 - j;
    const double need = std::max(0.5 * std::fabs(r[j - a]), 3.0 * sigma);
    if (dl <= dr && sign * (v[j] - SideLine(v, a - 1, -1, c, j)) < need) return false;
    if (dr <= dl && sign * (v[j] - SideLine(v, b + 1, +1, c, j)) < need) return false;
  }
  return true;
}

}  // namespace

bool DespikeOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) { *why = m; return false; };
  if (!(threshold_sigmas >= 3.0)) return fail("despike threshold must be at least 3 sigma");
  if (max_spike_samples < 1 || max_spike_samples > 8) return fail("despike max_spike_samples must be in [1, 8]");
  if (fit_samples < 2 || fit_samples > 16) return fail("despike fit_samples must be in [2, 16]");
  return true;
}

void DespikeChannel(const DespikeOptions& o, std::vector<float>* values, DespikeResult* out) {
  *out = DespikeResult();
  std::vector<float>& v = *values;
  const Reference ref(o.max_spike_samples - 1, o.fit_samples);
  const std::size_t reach = ref.reach();
  if (v.size() < 4 * (reach + 1)) return;
  // A noise-free record has sigma ~0: a floor of 1 nm (probes resolve ~0.1 um) stops rounding
  // from counting as spikes.
  out->sigma = std::max(ResidualSigma(v, ref), 1e-9);
  const double threshold = o.threshold_sigmas * out->sigma;
  std::vector<double> reference, resid;  // of the current run of departures
  std::vector<std::pair<std::size_t, double>> replace;
  std::size_t run_start = 0;
  auto close_run = [&]() {
    // A spike is flat-topped: edge samples departing by less than half the peak are not in it.
    double peak = 0.0;
    for (double r : resid) peak = std::max(peak, std::fabs(r));
    while (std::fabs(resid.back()) < 0.5 * peak) resid.pop_back(), reference.pop_back();
    std::size_t trim = 0;
    while (std::fabs(resid[trim]) < 0.5 * peak) ++trim;
    resid.erase(resid.begin(), resid.begin() + trim);
    reference.erase(reference.begin(), reference.begin() + trim);
    run_start += trim;
    const std::size_t len = resid.size();
    if (len <= static_cast<std::size_t>(o.max_spike_samples) &&
        IsSpike(v, run_start, run_start + len - 1, resid, reference, ref, out->sigma)) {
      out->spike_first.push_back(run_start);
      out->spike_samples.push_back(static_cast<int>(len));
      for (std::size_t j = 0; j < len; ++j) replace.emplace_back(run_start + j, reference[j]);
    }
    reference.clear(), resid.clear();
  };
  for (std::size_t i = reach; i + reach < v.size(); ++i) {
    const double m = ref.At(v, i), r = v[i] - m;
    // A run is consecutive departures of one sign (a spike's opposite echo may adjoin it).
    if (!resid.empty() && (std::fabs(r) <= threshold || (r > 0) != (resid[0] > 0))) close_run();
    if (std::fabs(r) <= threshold) continue;
    if (resid.empty()) run_start = i;
    reference.push_back(m), resid.push_back(r);
  }
  if (!resid.empty()) close_run();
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
  const int window = 2 * (o.max_spike_samples + o.fit_samples - 1) + 1;
  std::ostringstream s;
  s << "despiked " << channel << ": " << r.spikes() << " spike" << (r.spikes() == 1 ? "" : "s") << " ("
    << r.index.size() << " sample" << (r.index.size() == 1 ? "" : "s") << ") departing more than "
    << FormatG(o.threshold_sigmas, 3) << " sigma (" << FormatG(o.threshold_sigmas * r.sigma * 1e6, 3)
    << " um) from the local quadratic of the " << window
    << "-sample neighbourhood, replaced by it; at t =";
  const std::size_t shown = std::min<std::size_t>(r.spikes(), 8);
  for (std::size_t k = 0; k < shown; ++k)
    s << (k ? ", " : " ") << FormatG(time_s[r.spike_first[k]], 7);
  s << (shown < r.spikes() ? ", ... s" : " s");
  return s.str();
}

}  // namespace rubid
