#include "rubid/fit/fit_data.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>

#include "line_stats.h"

namespace rubid {

std::string_view DirectionName(const FitSweep& sweep) { return sweep.down ? "down" : "up"; }

bool FitSweep::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (rev_start_s.size() < 2) return bad("fewer than one revolution of keyphasor marks");
  for (size_t i = 1; i < rev_start_s.size(); ++i) {
    if (!(rev_start_s[i] > rev_start_s[i - 1])) {
      return bad("keyphasor marks not increasing at revolution " + std::to_string(i - 1));
    }
  }
  if (bins.empty()) return bad("no speed bins");
  if (measured.size() != bins.size()) {
    return bad(std::to_string(measured.size()) + " measured bins for " +
               std::to_string(bins.size()) + " revolution bins");
  }
  for (size_t b = 0; b < bins.size(); ++b) {
    if (bins[b].empty()) return bad("bin " + std::to_string(b) + " has no revolutions");
    for (size_t i = 0; i < bins[b].size(); ++i) {
      const int r = bins[b][i];
      if (r < 0 || r >= revolutions() || (i > 0 && r <= bins[b][i - 1])) {
        return bad("bin " + std::to_string(b) + ": revolution " + std::to_string(r) +
                   " out of order or outside the record");
      }
    }
  }
  if (!(clearance_m > 0)) return bad("clearance must be > 0");
  if (samples_per_rev < 8) return bad("samples_per_rev must be >= 8");
  return true;
}

bool BinningOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(bin_rpm > 0)) return bad("bin_rpm must be > 0");
  if (speed_smoothing_revs < 1) return bad("speed_smoothing_revs must be >= 1");
  if (min_revs_per_bin < 1) return bad("min_revs_per_bin must be >= 1");
  return true;
}

std::vector<std::vector<int>> BinLikeReduction(const std::vector<double>& marks,
                                               const std::vector<std::uint8_t>& used,
                                               const BinningOptions& options) {
  // The reduction's record holds the used revolutions only; smoothing runs over that record.
  std::vector<int> revs;
  std::vector<double> rpm;
  for (int n = 0; n + 1 < static_cast<int>(marks.size()); ++n) {
    if (!used.empty() && (n >= static_cast<int>(used.size()) || !used[n])) continue;
    revs.push_back(n);
    rpm.push_back(60.0 / (marks[n + 1] - marks[n]));
  }
  const int N = static_cast<int>(revs.size());
  const int h = options.speed_smoothing_revs / 2;
  std::map<long, std::vector<int>> bins;
  for (int i = 0; i < N; ++i) {
    const int lo = std::max(0, i - h), hi = std::min(N - 1, i + h);
    double s = 0.0;
    for (int k = lo; k <= hi; ++k) s += rpm[k];
    bins[std::lround(s / (hi - lo + 1) / options.bin_rpm)].push_back(revs[i]);
  }
  std::vector<std::vector<int>> out;
  for (auto& [key, list] : bins) {
    if (static_cast<int>(list.size()) >= options.min_revs_per_bin) out.push_back(std::move(list));
  }
  if (options.down) std::reverse(out.begin(), out.end());
  return out;
}

namespace {

// Trend, and the revolution farthest from the trend line (x or y, whichever is farther) with
// the robust spread of the others about it.
void Stationarity(const std::vector<double>& ppx, const std::vector<double>& ppy, BinScatter* out) {
  using internal::Median;
  for (const std::vector<double>* v : {&ppx, &ppy}) {
    const double n = static_cast<double>(v->size()), slope = internal::SlopePerIndex(*v);
    (v == &ppx ? out->pp_trend_x : out->pp_trend_y) = slope * (n - 1.0);  // last minus first
    std::vector<double> res(v->size());
    for (size_t r = 0; r < v->size(); ++r) res[r] = (*v)[r] - slope * (r - 0.5 * (n - 1.0));
    const double med = Median(res);
    std::vector<double> dev(v->size());
    for (size_t r = 0; r < v->size(); ++r) dev[r] = std::fabs(res[r] - med);
    const double spread = 1.4826 * Median(dev);
    for (size_t r = 0; r < v->size(); ++r) {
      if (dev[r] > out->pp_outlier) {
        out->pp_outlier = dev[r];
        out->pp_spread = spread;
        out->outlier_rev = static_cast<int>(r);
      }
    }
  }
}

}  // namespace

BinScatter RevolutionScatter(const SynchronousRecord& bin) {
  BinScatter out;
  const int S = bin.samples_per_rev, n = bin.revs();
  out.revs = n;
  if (n < 3 || S < 1) return out;
  std::vector<double> ppx(n), ppy(n);
  std::vector<std::complex<double>> vx(n), vy(n);
  for (int r = 0; r < n; ++r) {
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    std::complex<double> cx = 0.0, cy = 0.0;
    for (int j = 0; j < S; ++j) {
      const double x = bin.x[r * S + j], y = bin.y[r * S + j];
      xmin = std::min(xmin, x), xmax = std::max(xmax, x);
      ymin = std::min(ymin, y), ymax = std::max(ymax, y);
      const std::complex<double> w = std::polar(1.0, -2.0 * 3.14159265358979323846 * j / S);
      cx += x * w;
      cy += y * w;
    }
    ppx[r] = xmax - xmin;
    ppy[r] = ymax - ymin;
    vx[r] = cx * (2.0 / S);
    vy[r] = cy * (2.0 / S);
  }
  auto scatter = [&](auto value) {
    double s2 = 0.0;
    for (int r = 1; r + 1 < n; ++r) s2 += std::norm(value(r + 1) - 2.0 * value(r) + value(r - 1));
    return std::sqrt(s2 / (n - 2) / 6.0);
  };
  Stationarity(ppx, ppy, &out);
  out.pp_x = scatter([&](int r) { return std::complex<double>(ppx[r]); });
  out.pp_y = scatter([&](int r) { return std::complex<double>(ppy[r]); });
  out.v1x_x = scatter([&](int r) { return vx[r]; });
  out.v1x_y = scatter([&](int r) { return vy[r]; });
  return out;
}

double MeanRpm(const std::vector<double>& marks, const std::vector<int>& revs) {
  double s = 0.0;
  for (int r : revs) s += 60.0 / (marks[r + 1] - marks[r]);
  return revs.empty() ? 0.0 : s / revs.size();
}

}  // namespace rubid
