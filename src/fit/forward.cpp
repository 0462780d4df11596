#include "fit/forward_impl.h"

#include <algorithm>

namespace rubid {

IntegratorOptions FitIntegratorOptions() {
  IntegratorOptions o;
  o.rtol = 1e-7;
  o.atol_position = 1e-12;
  o.atol_velocity = 1e-10;
  o.max_steps_per_rev = 5000;  // a fit must not stall on a stiff corner of the bounds
  return o;
}

std::vector<double> SmoothMarks(const std::vector<double>& marks, int window) {
  const int n = static_cast<int>(marks.size());
  if (window < 3 || n < window) return marks;
  const int h = window / 2;
  std::vector<double> out(n);
  for (int i = 0; i < n; ++i) {
    const int c = std::min(std::max(i, h), n - 1 - h);  // window centre
    // Least squares t = a + b u + c u^2 over u = k - c, k in [c - h, c + h], evaluated at i - c.
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, t0 = 0, t1 = 0, t2 = 0;
    for (int k = c - h; k <= c + h; ++k) {
      const double u = k - c, t = marks[k] - marks[c];
      s0 += 1, s1 += u, s2 += u * u, s3 += u * u * u, s4 += u * u * u * u;
      t0 += t, t1 += t * u, t2 += t * u * u;
    }
    // Symmetric window: s1 = s3 = 0, so the normal equations split.
    const double b = t1 / s2;
    const double cq = (t2 * s0 - t0 * s2) / (s4 * s0 - s2 * s2);
    const double a = (t0 - cq * s2) / s0;
    const double u = i - c;
    out[i] = marks[c] + a + b * u + cq * u * u;
  }
  return out;
}

bool StartsMeasured(const ForwardOptions& options, const FitSweep& sweep) {
  return options.start == StartState::kMeasured && sweep.initial_state.has_value();
}

bool Shoots(const ForwardOptions& options, const FitSweep& sweep) {
  return options.shooting != Shooting::kOff && !sweep.shooting.empty() &&
         sweep.shooting.size() == sweep.bins.size();
}

std::string_view ShootingName(Shooting s) {
  switch (s) {
    case Shooting::kBins: return "bins";
    case Shooting::kPolish: return "polish";
    case Shooting::kOff: break;
  }
  return "off";
}

bool ParseShooting(std::string_view text, Shooting* s) {
  if (text == "off") *s = Shooting::kOff;
  else if (text == "bins") *s = Shooting::kBins;
  else if (text == "polish") *s = Shooting::kPolish;
  else return false;
  return true;
}

std::string_view MarkSourceName(MarkSource m) {
  switch (m) {
    case MarkSource::kLocalQuadratic: return "local-quadratic";
    case MarkSource::kDetected: return "detected";
    default: return "spline";
  }
}

bool ParseMarkSource(std::string_view text, MarkSource* m) {
  if (text == "spline") *m = MarkSource::kSpline;
  else if (text == "local-quadratic") *m = MarkSource::kLocalQuadratic;
  else if (text == "detected") *m = MarkSource::kDetected;
  else return false;
  return true;
}

bool ForwardOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (settle_revs < 0) return bad("settle_revs must be >= 0");
  if (samples_per_rev != 0 && samples_per_rev < 8) return bad("samples_per_rev must be 0 or >= 8");
  if (orbit_revs < 0) return bad("orbit_revs must be >= 0");
  if (smooth_marks_revs < 0 || (smooth_marks_revs > 1 && smooth_marks_revs % 2 == 0)) {
    return bad("smooth_marks_revs must be 0, 1 or odd");
  }
  if (!(sensitivity_limit >= 0)) return bad("sensitivity_limit must be >= 0 (0: off)");
  if (shooting_lead_revs < 0) return bad("shooting_lead_revs must be >= 0");
  if (!(shooting_tolerance >= 0)) return bad("shooting_tolerance must be >= 0 (0: every bin)");
  return integrator.IsValid(why) && features.IsValid(why);
}

template StateT<double> LinearSteadyStateT<double>(const Model&, double, double);
template SimulationStatus SimulateSweep<double>(const Model&, const FitSweep&,
                                                const ForwardOptions&, ForwardResult*);

}  // namespace rubid
