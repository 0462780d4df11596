// Non-template parts of the response features: option checks, record checks, the DFT kernel,
// the period classifier, phase unwrapping and orbit extraction.
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "rubid/features/features.h"

namespace rubid {

bool FeatureOptions::IsValid(std::string* why) const {
  std::ostringstream msg;
  if (max_period < 1) {
    msg << "max_period = " << max_period << ": must be >= 1 (revolutions)";
  } else if (!std::isfinite(period_tolerance) || period_tolerance < 0.0) {
    msg << "period_tolerance = " << period_tolerance << ": must be finite and >= 0 (relative)";
  } else if (!std::isfinite(period_noise_m) || period_noise_m < 0.0) {
    msg << "period_noise_m = " << period_noise_m << ": must be finite and >= 0 (m)";
  } else {
    return true;
  }
  if (why) *why = msg.str();
  return false;
}

namespace features_internal {

void CheckRecord(int samples_per_rev, std::size_t nx, std::size_t ny, std::size_t nrpm) {
  std::ostringstream msg;
  msg << "synchronous record: ";
  if (samples_per_rev <= 0) {
    msg << "samples_per_rev = " << samples_per_rev << " must be > 0";
  } else if (nx != ny) {
    msg << "x has " << nx << " samples but y has " << ny;
  } else if (nx == 0) {
    msg << "no samples";
  } else if (nx % static_cast<std::size_t>(samples_per_rev) != 0) {
    msg << nx << " samples is not a whole number of revolutions of " << samples_per_rev;
  } else if (nrpm != nx / samples_per_rev) {
    msg << "rpm has " << nrpm << " entries for " << nx / samples_per_rev << " revolutions";
  } else {
    return;
  }
  throw std::invalid_argument(msg.str());
}

void DftKernel(int n, const std::vector<double>** cos_table,
               const std::vector<double>** sin_table) {
  // A sweep's records all have the same length: the table is made once per length and thread
  // (it was 7 % of a closed-form sweep's instructions, 2 n trig calls per record).
  thread_local int cached_n = -1;
  thread_local std::vector<double> c, s;
  if (n != cached_n) {
    c.resize(n);
    s.resize(n);
    for (int m = 0; m < n; ++m) {
      const double angle = 2.0 * 3.14159265358979323846 * m / n;
      c[m] = std::cos(angle);
      s[m] = std::sin(angle);
    }
    cached_n = n;
  }
  *cos_table = &c;
  *sin_table = &s;
}

int ClassifyPeriod(const std::vector<double>& zx, const std::vector<double>& zy, double tolerance,
                   int max_period) {
  const int revs = static_cast<int>(zx.size());
  for (int p = 1; p <= max_period && 2 * p <= revs; ++p) {
    bool repeats = true;
    for (int n = 0; n + p < revs && repeats; ++n) {
      repeats = std::hypot(zx[n + p] - zx[n], zy[n + p] - zy[n]) <= tolerance;
    }
    if (repeats) return p;
  }
  return 0;
}

}  // namespace features_internal

void UnwrapPhaseDeg(std::vector<double>* phase_deg) {
  // Each value moves by a multiple of 360 to lie within 180 of the last finite one; NaN (no
  // phase, e.g. zero 1X amplitude) is kept and skipped.
  std::vector<double>& p = *phase_deg;
  bool have_previous = false;
  double previous = 0.0;
  for (double& v : p) {
    if (!std::isfinite(v)) continue;
    if (have_previous) v = previous + std::remainder(v - previous, 360.0);
    previous = v;
    have_previous = true;
  }
}

Orbit ExtractOrbit(const SynchronousRecord& record, int first, int count) {
  features_internal::CheckRecord(record.samples_per_rev, record.x.size(), record.y.size(),
                                 record.rpm.size());
  const int revs = record.revs();
  if (first < 0 || count <= 0 || first + count > revs) {
    std::ostringstream msg;
    msg << "orbit: revolutions [" << first << ", " << first + count << ") are outside the record's "
        << revs << " revolutions";
    throw std::out_of_range(msg.str());
  }
  const std::size_t S = record.samples_per_rev;
  const std::size_t begin = first * S, end = (first + count) * S;
  Orbit orbit;
  double sx = 0.0, sy = 0.0, srpm = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    sx += record.x[i];
    sy += record.y[i];
  }
  for (int n = first; n < first + count; ++n) srpm += record.rpm[n];
  const double mx = sx / (end - begin), my = sy / (end - begin);
  orbit.speed_rpm = srpm / count;
  orbit.x.reserve(end - begin);
  orbit.y.reserve(end - begin);
  for (std::size_t i = begin; i < end; ++i) {
    orbit.x.push_back(record.x[i] - mx);
    orbit.y.push_back(record.y[i] - my);
  }
  for (int n = first; n < first + count; ++n) {
    orbit.dot_x.push_back(record.x[n * S] - mx);
    orbit.dot_y.push_back(record.y[n * S] - my);
  }
  return orbit;
}

}  // namespace rubid
