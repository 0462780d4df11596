// Rotor speed as a known function of time: constant, linear ramp, or tabulated (a keyphasor's).
// Every profile is a piecewise-linear omega(t) with knots; past the last knot the speed holds.
#pragma once

#include <atomic>
#include <cmath>
#include <string>
#include <vector>

#include "rubid/model/scalar.h"

namespace rubid {

class SpeedProfile {
 public:
  // Constant speed (rpm) with the keyphasor mark (theta = 0) at t = 0.
  static SpeedProfile Constant(double rpm);
  // From rpm0 at t = 0 at a rate (rpm/s) for a duration (s), then held.
  static SpeedProfile Ramp(double rpm0, double rate_rpm_per_s, double duration_s);
  // Tabulated speed (rpm) at strictly increasing times (s); linear in between, held past the end.
  // theta(times[0]) = 0. Throws std::invalid_argument naming the offending row.
  static SpeedProfile Table(const std::vector<double>& times_s, const std::vector<double>& rpm);
  // From keyphasor marks: revolution n spans [times[n], times[n+1]] at the constant speed
  // 2 pi / (times[n+1] - times[n]), so that theta(times[n]) = 2 pi n exactly and each measured
  // revolution is the model's revolution n. Held at the last speed past the end.
  static SpeedProfile FromRevolutions(const std::vector<double>& times_s);

  // Shaft angle theta (rad), speed omega (rad/s) and acceleration (rad/s^2) at time t.
  // Templated so that a time carrying event-time derivatives (ceres::Jet) works.
  template <typename T>
  RUBID_INLINE void Evaluate(const T& t, T* theta, T* omega, T* alpha) const {
    const int i = t_.size() == 1 ? 0 : Segment(Value(t));  // constant speed: no search
    const T dt = t - T(t_[i]);
    const double a = slope_[i];
    *alpha = T(a);
    *omega = T(w_[i]) + a * dt;
    *theta = T(theta_[i]) + T(w_[i]) * dt + 0.5 * a * dt * dt;
  }
  // Inline: the integrator asks at every step and sample. The same arithmetic as Evaluate().
  double Omega(double t) const {
    double th, w, a;
    Evaluate(t, &th, &w, &a);
    return w;
  }
  // Angular acceleration (rad/s^2) of the segment holding t: 0 on constant-speed stretches.
  double Acceleration(double t) const { return slope_[Segment(t)]; }
  double Theta(double t) const {
    double th, w, a;
    Evaluate(t, &th, &w, &a);
    return th;
  }
  // First time >= times()[0] at which theta reaches the given angle (rad). Speed must be > 0.
  double TimeAtAngle(double theta) const {
    if (t_.size() == 1) return t_[0] + (theta - theta_[0]) / w_[0];  // constant speed: a hold's samples
    return TimeAtAngleOnSegments(theta);
  }
  // Knot times (s): the integrator ends a step on each, since alpha jumps there.
  const std::vector<double>& knots() const { return t_; }
  double start_time() const { return t_.front(); }
  double end_time() const { return t_.back(); }

 private:
  template <typename T>
  static double Value(const T& t) {
    if constexpr (std::is_arithmetic_v<T>) return static_cast<double>(t); else return t.a;
  }
  int Segment(double t) const;  // last knot index with t_[i] <= t (0 before the start)
  double TimeAtAngleOnSegments(double theta) const;
  void Build(std::vector<double> t, std::vector<double> w);
  // omega at the start of segment i, its slope, and theta at knot i; a piecewise-constant
  // profile has slope 0 everywhere and a jump of omega at each knot.
  std::vector<double> t_, w_, theta_, slope_;
  // The last segment found: an integrator asks about nearby times, so this saves the search.
  // Relaxed atomic: a profile may be read from several threads; a stale hint only costs a search.
  mutable std::atomic<int> hint_{0};

 public:
  SpeedProfile() = default;
  SpeedProfile(const SpeedProfile& o)
      : t_(o.t_), w_(o.w_), theta_(o.theta_), slope_(o.slope_), hint_(0) {}
  SpeedProfile& operator=(const SpeedProfile& o) {
    t_ = o.t_; w_ = o.w_; theta_ = o.theta_; slope_ = o.slope_;
    hint_.store(0, std::memory_order_relaxed);
    return *this;
  }
};

}  // namespace rubid
