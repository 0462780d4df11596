#include "rubid/measurements/state_estimate.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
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
  if (!(stop_margin_noise >= 0.0)) return bad("stop_margin_noise must be >= 0");
  return true;
}

namespace {

struct ProbeFrame {  // probe axes -> contact frame, as OrderTrack (reduce.cpp) rotates
  double cx, sx, cy, sy, det, gain;
  ProbeFrame(double ax_deg, double ay_deg) {
    const double ax = ax_deg * kPi / 180.0, ay = ay_deg * kPi / 180.0;
    cx = std::cos(ax), sx = std::sin(ax), cy = std::cos(ay), sy = std::sin(ay);
    det = cx * sy - sx * cy;
    // Independent probe errors of equal size: the worse contact axis's gain.
    gain = std::sqrt(std::max(sx * sx + sy * sy, cx * cx + cy * cy)) / std::fabs(det);
  }
  double X(double px, double py) const { return (sy * px - sx * py) / det; }
  double Y(double px, double py) const { return (cx * py - cy * px) / det; }
};

// A least-squares polynomial of degree p through (u_i, px_i, py_i), u scaled by the centred
// window's half length (centred: [-1, 1]; one-sided: [0, 1] or [-1, 0]); evaluated at u = 0.
struct PolyFit {
  Eigen::MatrixXd C;    // (p + 1) x 2: the coefficients of both probes
  Eigen::MatrixXd cov;  // (A^T A)^-1, per unit noise variance
  double rms = 0.0;     // residual rms, both probes
  int n = 0;
};

PolyFit FitPolynomial(const std::vector<double>& u, const std::vector<double>& px,
                      const std::vector<double>& py, int p) {
  PolyFit f;
  f.n = static_cast<int>(u.size());
  Eigen::MatrixXd A(f.n, p + 1), Y(f.n, 2);
  for (int i = 0; i < f.n; ++i) {
    double uk = 1.0;
    for (int k = 0; k <= p; ++k, uk *= u[i]) A(i, k) = uk;
    Y(i, 0) = px[i];
    Y(i, 1) = py[i];
  }
  f.C = A.colPivHouseholderQr().solve(Y);
  f.rms = std::sqrt((A * f.C - Y).squaredNorm() / std::max(1, 2 * (f.n - p - 1)));
  f.cov = (A.transpose() * A).inverse();
  return f;
}

// The samples with u = (position - at) / h in the side's window (0: [-1, 1], +1: [0, 1],
// -1: [-1, 0], 2: [0, 2], the record's start) of positions pos (times, or folded angles). A
// one-sided window reaches as far from the instant as the centred one: one as long (a quarter of
// a revolution) put the instant a whole window from its far end, where the cubic's truncation
// error made the velocity 2-5x worse on rubbing orbits. touches: a sample in the window is at or
// past the stop.
void WindowSamples(const std::vector<double>& pos, const std::vector<double>& px,
                   const std::vector<double>& py, double at, double h, int side,
                   const ProbeFrame& frame, double stop_level, std::vector<double>* u,
                   std::vector<double>* wx, std::vector<double>* wy, bool* touches) {
  const double lo = side > 0 ? 0.0 : -1.0, hi = side < 0 ? 0.0 : (side == kWindowRecordStart ? 2.0 : 1.0);
  const double from = at + lo * h, to = at + hi * h;
  u->clear(), wx->clear(), wy->clear();
  *touches = false;
  for (size_t i = 0; i < pos.size(); ++i) {
    if (pos[i] < from || pos[i] > to) continue;
    u->push_back((pos[i] - at) / h);
    wx->push_back(px[i]);
    wy->push_back(py[i]);
    if (frame.Y(px[i], py[i]) >= stop_level) *touches = true;
  }
}

// The window the state is read from (StateEstimateOptions::stop_y_m): the centred one, unless a
// sample in it is at the stop and one of its halves that `covers` has none, the half after the
// instant first (the replay runs forward from it). *touches: the chosen window has such a sample.
template <typename Covers>
int ChooseSide(const std::vector<double>& pos, const std::vector<double>& px,
               const std::vector<double>& py, double at, double h, double noise_m,
               const ProbeFrame& frame, const StateEstimateOptions& o, bool centred, Covers covers,
               PolyFit* fit, bool* touches) {
  // A contact reverses the velocity within a sample or two, which no polynomial follows: its
  // misfit biases the state at the instant (calibration task 10: 30-90 sigma in velocity).
  const double level = std::isfinite(o.stop_y_m) ? o.stop_y_m - o.stop_margin_noise * noise_m
                                                 : std::numeric_limits<double>::infinity();
  std::vector<double> u, wx, wy;
  int side = centred ? kWindowCentred : kWindowRecordStart;
  WindowSamples(pos, px, py, at, h, side, frame, level, &u, &wx, &wy, touches);
  if (*touches && centred) {
    for (int s : {kWindowAfter, kWindowBefore}) {
      if (!covers(s)) continue;
      std::vector<double> su, sx, sy;
      bool half_touches = false;
      WindowSamples(pos, px, py, at, h, s, frame, level, &su, &sx, &sy, &half_touches);
      if (half_touches || static_cast<int>(su.size()) < o.min_samples) continue;
      u.swap(su), wx.swap(sx), wy.swap(sy);
      side = s;
      *touches = false;
      break;
    }
  }
  *fit = FitPolynomial(u, wx, wy, o.degree);
  return side;
}

}  // namespace

bool PeriodicStateOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (revs < 2) return bad("revs must be >= 2");
  if (!(tolerance >= 1.0)) return bad("tolerance must be >= 1");
  return local.IsValid(why);
}

bool EstimatePeriodicState(const RawRecord& raw, const std::vector<double>& marks,
                           double probe_angle_x_deg, double probe_angle_y_deg, double noise_m,
                           const PeriodicStateOptions& options, StateEstimate* out,
                           std::string* why) {
  if (!options.IsValid(why)) return false;
  const int K = options.revs;
  const std::vector<double>& t = raw.time_s;
  if (static_cast<int>(marks.size()) < K + 1 || t.empty() || t.front() > marks[0] ||
      t.back() < marks[K]) {
    *why = "the raw samples do not cover " + std::to_string(K) + " revolutions";
    return false;
  }
  // A local fit at the mark measures the noise and the cubic's misfit whatever the motion.
  StateEstimate local;
  if (!EstimateState(raw, marks[0], marks[1] - marks[0], probe_angle_x_deg, probe_angle_y_deg,
                     noise_m, options.local, &local, why)) {
    return false;
  }
  // Folded angle phi in [-h, h] (h: half the window, rad) of each sample near a mark.
  const double h = kPi * options.local.window_revs;
  std::vector<double> phi, px, py;
  const size_t a = std::lower_bound(t.begin(), t.end(), marks[0]) - t.begin();
  int rev = 0;
  for (size_t i = a; i < t.size() && t[i] < marks[K]; ++i) {
    while (t[i] >= marks[rev + 1]) ++rev;
    double f = 2 * kPi * (t[i] - marks[rev]) / (marks[rev + 1] - marks[rev]);
    if (f > kPi) f -= 2 * kPi;
    if (std::fabs(f) > h) continue;
    phi.push_back(f);
    px.push_back(raw.x_m[i]);
    py.push_back(raw.y_m[i]);
  }
  const ProbeFrame f(probe_angle_x_deg, probe_angle_y_deg);
  PolyFit fit;
  bool touches = false;
  const int side = ChooseSide(phi, px, py, 0.0, h, noise_m, f, options.local, true,
                              [](int) { return true; }, &fit, &touches);
  const int n = fit.n;
  if (n < K * options.local.min_samples) {
    *why = std::to_string(n) + " raw samples near the first marks: too few";
    return false;
  }
  const Eigen::MatrixXd& C = fit.C;
  const double rms = fit.rms;
  const double noise = std::max(noise_m, local.residual_rms_m);
  if (rms > options.tolerance * noise) {
    *why = "not periodic over the first " + std::to_string(K) + " revolutions (folded residual " +
           std::to_string(rms * 1e6) + " um rms against noise " + std::to_string(noise * 1e6) +
           " um)";
    return false;
  }
  const Eigen::MatrixXd& cov = fit.cov;
  const double rate = 2 * kPi / (marks[1] - marks[0]) / h;  // d(phi / h) / dt at the first mark
  *out = StateEstimate{};
  out->t_s = marks[0];
  out->x_m = f.X(C(0, 0), C(0, 1));
  out->y_m = f.Y(C(0, 0), C(0, 1));
  out->vx_m_per_s = f.X(C(1, 0), C(1, 1)) * rate;
  out->vy_m_per_s = f.Y(C(1, 0), C(1, 1)) * rate;
  out->sigma_position_m = f.gain * noise * std::sqrt(cov(0, 0));
  out->sigma_velocity_m_per_s = f.gain * noise * std::sqrt(cov(1, 1)) * rate;
  out->residual_rms_m = rms;
  out->samples = n;
  out->side = side;
  out->touches_stop = touches;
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
  // The samples of all three windows; the time scaled by h keeps the normal equations well
  // conditioned.
  const size_t a = std::lower_bound(t.begin(), t.end(), t_s - w) - t.begin();
  const size_t b = std::upper_bound(t.begin(), t.end(), t_s + w) - t.begin();
  const std::vector<double> ts(t.begin() + a, t.begin() + b);
  const std::vector<double> px(raw.x_m.begin() + a, raw.x_m.begin() + b);
  const std::vector<double> py(raw.y_m.begin() + a, raw.y_m.begin() + b);
  auto covers = [&](int side) {
    return side > 0 ? t.back() >= t_s + h : t.front() <= t_s - h;
  };
  const ProbeFrame f(probe_angle_x_deg, probe_angle_y_deg);
  PolyFit fit;
  bool touches = false;
  const int side =
      ChooseSide(ts, px, py, t_s, h, noise_m, f, options, centred, covers, &fit, &touches);
  const int n = fit.n;
  if (n < options.min_samples) {
    return fail(std::to_string(n) + " raw samples in the window (need " +
                std::to_string(options.min_samples) + ")");
  }
  const Eigen::MatrixXd& C = fit.C;
  const double residual_rms = fit.rms;
  const Eigen::MatrixXd& cov = fit.cov;  // per unit noise variance
  const double noise = std::max(noise_m, residual_rms);

  if (std::fabs(f.det) < 0.1) return fail("probe axes (nearly) parallel");
  auto to_x = [&](double px, double py) { return f.X(px, py); };
  auto to_y = [&](double px, double py) { return f.Y(px, py); };
  const double gain = f.gain;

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
  out->side = side;
  out->touches_stop = touches;
  return true;
}

}  // namespace rubid
