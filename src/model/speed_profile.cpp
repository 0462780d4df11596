#include "rubid/model/speed_profile.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rubid {
namespace {
constexpr double kRpm = 2.0 * 3.14159265358979323846 / 60.0;
}

SpeedProfile SpeedProfile::Constant(double rpm) {
  if (!(std::isfinite(rpm) && rpm > 0)) {
    throw std::invalid_argument("speed " + std::to_string(rpm) + " rpm must be finite and > 0");
  }
  SpeedProfile p;
  p.Build({0.0}, {rpm * kRpm});
  return p;
}

SpeedProfile SpeedProfile::Ramp(double rpm0, double rate, double duration) {
  const double rpm1 = rpm0 + rate * duration;
  if (!(std::isfinite(rpm0) && std::isfinite(rpm1) && rpm0 > 0 && rpm1 > 0 && duration > 0)) {
    throw std::invalid_argument("ramp from " + std::to_string(rpm0) + " rpm at " +
                                std::to_string(rate) + " rpm/s for " + std::to_string(duration) +
                                " s must keep the speed > 0 over a positive duration");
  }
  SpeedProfile p;
  p.Build({0.0, duration}, {rpm0 * kRpm, rpm1 * kRpm});
  return p;
}

SpeedProfile SpeedProfile::Table(const std::vector<double>& t, const std::vector<double>& rpm) {
  if (t.size() != rpm.size() || t.empty()) {
    throw std::invalid_argument("speed table needs as many times as speeds, at least one");
  }
  std::vector<double> w(rpm.size());
  for (size_t i = 0; i < t.size(); ++i) {
    if (!(std::isfinite(t[i]) && std::isfinite(rpm[i]) && rpm[i] > 0)) {
      throw std::invalid_argument("speed table row " + std::to_string(i) +
                                  ": time and speed must be finite and the speed > 0");
    }
    if (i > 0 && !(t[i] > t[i - 1])) {
      throw std::invalid_argument("speed table row " + std::to_string(i) +
                                  ": time is not increasing");
    }
    w[i] = rpm[i] * kRpm;
  }
  SpeedProfile p;
  p.Build(t, std::move(w));
  return p;
}

SpeedProfile SpeedProfile::FromRevolutions(const std::vector<double>& t) {
  if (t.size() < 2) throw std::invalid_argument("need at least two keyphasor marks");
  SpeedProfile p;
  p.t_ = t;
  const size_t n = t.size();
  p.w_.assign(n, 0.0);
  p.slope_.assign(n, 0.0);
  p.theta_.assign(n, 0.0);
  for (size_t i = 0; i + 1 < n; ++i) {
    if (!(std::isfinite(t[i]) && std::isfinite(t[i + 1]) && t[i + 1] > t[i])) {
      throw std::invalid_argument("keyphasor mark " + std::to_string(i + 1) +
                                  ": time is not increasing");
    }
    p.w_[i] = 2.0 * 3.14159265358979323846 / (t[i + 1] - t[i]);
    p.theta_[i + 1] = 2.0 * 3.14159265358979323846 * static_cast<double>(i + 1);
  }
  p.w_[n - 1] = p.w_[n - 2];
  return p;
}

void SpeedProfile::Build(std::vector<double> t, std::vector<double> w) {
  t_ = std::move(t);
  w_ = std::move(w);
  const size_t n = t_.size();
  slope_.assign(n, 0.0);  // the last stays 0: the speed holds past the end
  theta_.assign(n, 0.0);
  for (size_t i = 0; i + 1 < n; ++i) {
    const double dt = t_[i + 1] - t_[i];
    slope_[i] = (w_[i + 1] - w_[i]) / dt;
    theta_[i + 1] = theta_[i] + 0.5 * (w_[i] + w_[i + 1]) * dt;  // exact for linear omega
  }
}

int SpeedProfile::Segment(double t) const {
  const int n = static_cast<int>(t_.size());
  if (n == 1) return 0;  // constant speed (a stepped sweep's holds): one segment, no search
  const int h = hint_.load(std::memory_order_relaxed);
  for (int i = h; i <= h + 1 && i < n; ++i) {  // the hinted segment or the next
    if (t_[i] <= t && (i + 1 == n || t < t_[i + 1])) {
      if (i != h) hint_.store(i, std::memory_order_relaxed);
      return i;
    }
  }
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const int i = it == t_.begin() ? 0 : static_cast<int>(it - t_.begin()) - 1;
  hint_.store(i, std::memory_order_relaxed);
  return i;
}

double SpeedProfile::TimeAtAngleOnSegments(double theta) const {
  // Segment whose angle range holds theta, then the root of the quadratic in dt.
  const auto it = std::upper_bound(theta_.begin(), theta_.end(), theta);
  const int i = it == theta_.begin() ? 0 : static_cast<int>(it - theta_.begin()) - 1;
  const double a = slope_[i];
  const double dth = theta - theta_[i];
  double dt;
  if (std::abs(a) < 1e-300) {
    dt = dth / w_[i];
  } else {
    // 0.5 a dt^2 + w dt - dth = 0, the root nearer zero in its stable form.
    const double disc = std::max(0.0, w_[i] * w_[i] + 2.0 * a * dth);
    dt = 2.0 * dth / (w_[i] + std::sqrt(disc));
  }
  return t_[i] + dt;
}

}  // namespace rubid
