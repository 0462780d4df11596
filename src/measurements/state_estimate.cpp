#include "rubid/measurements/state_estimate.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "rubid/util/units.h"

namespace rubid {

bool StateEstimateOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(window_revs > 0.0 && window_revs <= 2.0)) return bad("window_revs must be in (0, 2]");
  if (degree < 2 || degree > 8) return bad("degree must be in [2, 8]");
  if (min_samples < degree + 3) return bad("min_samples must be >= degree + 3");
  return true;
}

bool EstimateState(const RawRecord& raw, double t_s, double period_s, double probe_angle_x_deg,
                   double probe_angle_y_deg, double noise_m, const StateEstimateOptions& options,
                   StateEstimate* out, std::string* error) {
  auto fail = [&](const std::string& m) {
    std::ostringstream s;
    s.precision(7);
    s << "state at t = " << t_s << " s: " << m;
    *error = s.str();
    return false;
  };
  if (!options.IsValid(error)) return false;
  const std::vector<double>& t = raw.time_s;
  if (t.size() < 2 || raw.x_m.size() != t.size() || raw.y_m.size() != t.size()) {
    return fail("raw record too short or channels of unequal length");
  }
  if (!(period_s > 0.0)) return fail("revolution period must be > 0");
  // Centred where the record covers both sides (half the noise of a one-sided window's end).
  const double w = options.window_revs * period_s, h = 0.5 * w;
  const bool centred = t.front() <= t_s - h && t.back() >= t_s + h;
  if (!centred && !(t.front() <= t_s + 1e-9 * period_s && t.back() >= t_s + w)) {
    return fail("the raw samples do not cover a " + std::to_string(options.window_revs) +
                "-revolution window there");
  }
  const double lo = centred ? t_s - h : t_s, hi = centred ? t_s + h : t_s + w;
  const size_t a = std::lower_bound(t.begin(), t.end(), lo) - t.begin();
  const size_t b = std::upper_bound(t.begin(), t.end(), hi) - t.begin();
  const int n = static_cast<int>(b - a), p = options.degree;
  if (n < options.min_samples) {
    return fail(std::to_string(n) + " raw samples in the window (need " +
                std::to_string(options.min_samples) + ")");
  }
  // Time scaled to [-1, 1] (centred) or [0, 2] keeps the normal equations well conditioned.
  Eigen::MatrixXd A(n, p + 1), Y(n, 2);
  for (int i = 0; i < n; ++i) {
    const double u = (t[a + i] - t_s) / h;
    double uk = 1.0;
    for (int k = 0; k <= p; ++k, uk *= u) A(i, k) = uk;
    Y(i, 0) = raw.x_m[a + i];
    Y(i, 1) = raw.y_m[a + i];
  }
  const Eigen::MatrixXd C = A.colPivHouseholderQr().solve(Y);
  const double rss = (A * C - Y).squaredNorm();
  const double residual_rms = std::sqrt(rss / std::max(1, 2 * (n - p - 1)));
  const Eigen::MatrixXd cov = (A.transpose() * A).inverse();  // per unit noise variance
  const double noise = std::max(noise_m, residual_rms);

  const double ax = probe_angle_x_deg * kPi / 180.0, ay = probe_angle_y_deg * kPi / 180.0;
  const double cx = std::cos(ax), sx = std::sin(ax), cy = std::cos(ay), sy = std::sin(ay);
  const double det = cx * sy - sx * cy;
  if (std::fabs(det) < 0.1) return fail("probe axes (nearly) parallel");
  auto to_x = [&](double px, double py) { return (sy * px - sx * py) / det; };
  auto to_y = [&](double px, double py) { return (cx * py - cy * px) / det; };
  // Independent probe errors of equal size: the worse contact axis's gain.
  const double gain = std::sqrt(std::max(sx * sx + sy * sy, cx * cx + cy * cy)) / std::fabs(det);

  *out = StateEstimate{};
  out->t_s = t_s;
  out->x_m = to_x(C(0, 0), C(0, 1));
  out->y_m = to_y(C(0, 0), C(0, 1));
  out->vx_m_per_s = to_x(C(1, 0), C(1, 1)) / h;
  out->vy_m_per_s = to_y(C(1, 0), C(1, 1)) / h;
  out->sigma_position_m = gain * noise * std::sqrt(cov(0, 0));
  out->sigma_velocity_m_per_s = gain * noise * std::sqrt(cov(1, 1)) / h;
  out->residual_rms_m = residual_rms;
  out->samples = n;
  out->centred = centred;
  return true;
}

}  // namespace rubid
