// Templated implementation of ExtractFeatures (included by features.h; do not include directly).
// Works for T = double and T = ceres::Jet<double, N>: only arithmetic and ADL math on T, and every
// branch (which sample is the extreme, whether a bin exists) decided on the value part.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace rubid {
namespace features_internal {

// The value part of a scalar: the number itself for double, .a for a ceres::Jet.
template <typename T>
double ValueOf(const T& v) {
  if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(v);
  } else {
    return v.a;
  }
}

// Throws std::invalid_argument naming the problem when x, y, rpm and S do not form whole revolutions.
void CheckRecord(int samples_per_rev, std::size_t nx, std::size_t ny, std::size_t nrpm);

// Revolutions the DFT uses: the largest multiple of 6 <= revs, or all of them when revs < 6.
inline int DftRevs(int revs) { return revs >= 6 ? revs / 6 * 6 : revs; }

// Smallest p in 1..max_period with |z_{n+p} - z_n| <= tolerance for every n of the window;
// p is only tried when the window holds at least 2p revolutions. 0 when none.
int ClassifyPeriod(const std::vector<double>& zx, const std::vector<double>& zy, double tolerance,
                   int max_period);

// cos and sin of 2 pi m / n, m = 0..n-1: the DFT kernel, exact to rounding for every bin. The
// tables are the calling thread's, valid until its next call with another n.
void DftKernel(int n, const std::vector<double>** cos_table, const std::vector<double>** sin_table);

// Extreme (max if is_max, else min) at sample i of the continuous record. With refine, the vertex
// of the parabola through samples i-1, i, i+1, accepted only if it curves the right way and lies
// within one sample spacing; a plateau (a neighbour equal to the extreme, e.g. a clipped signal)
// and the record ends keep the sample.
template <typename T>
T RefinedExtreme(const std::vector<T>& x, std::size_t i, bool is_max, bool refine) {
  if (!refine || i == 0 || i + 1 >= x.size()) return x[i];
  const double y0 = ValueOf(x[i - 1]), y1 = ValueOf(x[i]), y2 = ValueOf(x[i + 1]);
  if (y0 == y1 || y2 == y1) return x[i];
  const T a = 0.5 * (x[i - 1] + x[i + 1]) - x[i];  // curvature term of y1 + b t + a t^2
  const double av = ValueOf(a);
  if (is_max ? !(av < 0.0) : !(av > 0.0)) return x[i];
  const T b = 0.5 * (x[i + 1] - x[i - 1]);
  const double t_vertex = -ValueOf(b) / (2.0 * av);
  if (!(std::abs(t_vertex) <= 1.0)) return x[i];
  return x[i] - b * b / (4.0 * a);
}

// Largest and smallest sample-or-vertex over the record, in one pass. Every local extreme sample
// is a candidate, not only the extreme sample: in a periodic record the top of each revolution is
// equal to rounding, and the first one found may sit at a record end where there is no parabola.
template <typename T>
void RecordExtremes(const std::vector<T>& x, bool refine, T* max, T* min) {
  T hi = x[0], lo = x[0];
  const std::size_t n = x.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double v = ValueOf(x[i]);
    const double prev = i > 0 ? ValueOf(x[i - 1]) : v, next = i + 1 < n ? ValueOf(x[i + 1]) : v;
    if (!(v < prev) && !(v < next)) {  // (a NaN neighbour does not rule a sample out)
      const T candidate = RefinedExtreme(x, i, true, refine);
      if (ValueOf(candidate) > ValueOf(hi)) hi = candidate;
    }
    if (!(v > prev) && !(v > next)) {
      const T candidate = RefinedExtreme(x, i, false, refine);
      if (ValueOf(candidate) < ValueOf(lo)) lo = candidate;
    }
  }
  *max = hi;
  *min = lo;
}

// Direct pk-pk and mean over all samples.
template <typename T>
void DirectFeatures(const std::vector<T>& x, bool refine, T* pp, T* mean) {
  T sum(0.0);
  for (const T& v : x) sum += v;
  T hi, lo;
  RecordExtremes(x, refine, &hi, &lo);
  *pp = hi - lo;
  *mean = sum / static_cast<double>(x.size());
}

// One channel's DFT window [first, first + n) with its mean removed (the mean does not reach the
// bins we read, but removing it keeps rounding small when the DC dwarfs the AC part).
template <typename T>
class DftWindow {
 public:
  DftWindow(const std::vector<T>& x, std::size_t first, int n, const std::vector<double>& c,
            const std::vector<double>& s)
      : n_(n), c_(c), s_(s), x_(x.data() + first) {
    mean_ = T(0.0);
    for (int j = 0; j < n; ++j) mean_ += x_[j];
    mean_ = mean_ / static_cast<double>(n);
  }

  // X_k = sum_j x_j exp(-2 pi i k j / n) for K bins 0 < k < n (k <= 0: left 0). The kernel of
  // bin k repeats every n / gcd(k, n) samples, so the window folds onto the least common
  // multiple L of those periods first (G_r = sum_m x_{r + m L}): the 1X ... 1/3X bins of a
  // 128-sample, 48-revolution window then sum over 768 samples, not 6144 (the bins were 13 % of
  // a closed-form sweep). The bins' chains of additions run side by side.
  template <int K>
  void Bins(const long (&k)[K], T (&re)[K], T (&im)[K]) const {
    long L = 1;
    for (int b = 0; b < K; ++b) {
      if (k[b] > 0) L = std::lcm(L, n_ / std::gcd(k[b], static_cast<long>(n_)));
    }
    // The calling thread's buffer (a fresh one per window came back as page faults in sweeps).
    thread_local std::vector<T> folded;
    folded.resize(L);  // L divides n
    for (long r = 0; r < L; ++r) folded[r] = x_[r] - mean_;
    for (long base = L; base < n_; base += L) {
      for (long r = 0; r < L; ++r) folded[r] += x_[base + r] - mean_;
    }
    long m[K];
    for (int b = 0; b < K; ++b) {
      re[b] = T(0.0);
      im[b] = T(0.0);
      m[b] = 0;
    }
    for (long j = 0; j < L; ++j) {
      const T& a = folded[j];
      for (int b = 0; b < K; ++b) {
        if (k[b] <= 0) continue;
        re[b] += a * c_[m[b]];
        im[b] -= a * s_[m[b]];
        m[b] += k[b];  // k j mod n, without a division per term
        if (m[b] >= n_) m[b] -= n_;
      }
    }
  }

  // The bin of order num/den in a window of window_revs revolutions: k = num*M/den; 0 when the
  // order is off the bins or at or above the Nyquist bin.
  long OrderBin(int num, int den, int window_revs) const {
    if (window_revs % den != 0) return 0;
    const long k = static_cast<long>(num) * (window_revs / den);
    return k <= 0 || 2 * k >= n_ ? 0 : k;
  }

  // pk-pk of a bin X: 2 * 2|X|/n.
  T AmplitudePp(const T& re, const T& im) const {
    using std::sqrt;
    const T mag2 = re * re + im * im;
    if (!(ValueOf(mag2) > 0.0)) return T(0.0);  // sqrt has no derivative at 0 (nor a bin off the list)
    return (4.0 / n_) * sqrt(mag2);
  }

 private:
  int n_;
  const std::vector<double>& c_;
  const std::vector<double>& s_;
  const T* x_;  // the window's first sample; the record outlives the window
  T mean_;
};

// Bently phase lag (deg in [0, 360)) of x = A cos(theta - phi) given its 1X bin X = (n A/2) e^{-i phi}.
template <typename T>
T PhaseLagDeg(const T& re, const T& im) {
  using std::atan2;
  if (ValueOf(re) == 0.0 && ValueOf(im) == 0.0) return T(0.0);
  T deg = atan2(-im, re) * (180.0 / 3.14159265358979323846);
  if (ValueOf(deg) < 0.0) deg += 360.0;
  if (ValueOf(deg) >= 360.0) deg -= 360.0;
  return deg;
}

}  // namespace features_internal

template <typename T>
FeaturesT<T> ExtractFeatures(const SynchronousRecordT<T>& record, const FeatureOptions& options) {
  namespace fi = features_internal;
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("feature options: " + why);
  const int S = record.samples_per_rev;
  fi::CheckRecord(S, record.x.size(), record.y.size(), record.rpm.size());
  FeaturesT<T> f;
  fi::DirectFeatures(record.x, options.refine_peaks, &f.pp_x, &f.mean_x);
  fi::DirectFeatures(record.y, options.refine_peaks, &f.pp_y, &f.mean_y);

  const int revs = record.revs();
  const int M = fi::DftRevs(revs);
  const int first_rev = revs - M;
  const int N = M * S;
  f.n_revs = M;
  double rpm_sum = 0.0;
  for (int n = first_rev; n < revs; ++n) rpm_sum += record.rpm[n];
  f.speed_rpm = rpm_sum / M;

  const std::vector<double>* c = nullptr;
  const std::vector<double>* s = nullptr;
  fi::DftKernel(N, &c, &s);
  const std::size_t first = static_cast<std::size_t>(first_rev) * S;
  const fi::DftWindow<T> wx(record.x, first, N, *c, *s), wy(record.y, first, N, *c, *s);
  // 1X, 2X, 3X, 1/2X, 1/3X.
  constexpr int kOrders = 5;
  const int num[kOrders] = {1, 2, 3, 1, 1}, den[kOrders] = {1, 1, 1, 2, 3};
  long k[kOrders];
  for (int o = 0; o < kOrders; ++o) k[o] = wx.OrderBin(num[o], den[o], M);
  T re_x[kOrders], im_x[kOrders], re_y[kOrders], im_y[kOrders];
  wx.Bins(k, re_x, im_x);
  wy.Bins(k, re_y, im_y);
  T* amp_x[kOrders] = {&f.amp_1x_x, &f.amp_2x_x, &f.amp_3x_x, &f.amp_half_x, &f.amp_third_x};
  T* amp_y[kOrders] = {&f.amp_1x_y, &f.amp_2x_y, &f.amp_3x_y, &f.amp_half_y, &f.amp_third_y};
  for (int o = 0; o < kOrders; ++o) {
    *amp_x[o] = wx.AmplitudePp(re_x[o], im_x[o]);
    *amp_y[o] = wy.AmplitudePp(re_y[o], im_y[o]);
  }
  f.phase_1x_x = fi::PhaseLagDeg(re_x[0], im_x[0]);
  f.phase_1x_y = fi::PhaseLagDeg(re_y[0], im_y[0]);

  std::vector<double> zx, zy;
  for (int n = first_rev; n < revs; ++n) {
    zx.push_back(fi::ValueOf(record.x[static_cast<std::size_t>(n) * S]));
    zy.push_back(fi::ValueOf(record.y[static_cast<std::size_t>(n) * S]));
  }
  const double tolerance =
      options.period_tolerance * std::max(fi::ValueOf(f.pp_x), fi::ValueOf(f.pp_y)) +
      options.period_noise_m;
  f.period = fi::ClassifyPeriod(zx, zy, tolerance, options.max_period);
  return f;
}

}  // namespace rubid
