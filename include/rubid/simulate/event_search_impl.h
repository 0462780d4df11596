// Event location helpers of the integrator (integrator_impl.h): the rate and typical size of
// an event function h(t, s) (events.h) and the extremum of its cubic model on a step, all in
// double (the event times carry derivatives only through the correction in StepToEvent).
#pragma once

#include <algorithm>
#include <cmath>

#include "rubid/simulate/dopri5.h"
#include "rubid/simulate/events.h"
#include "rubid/model/speed_profile.h"
#include "rubid/util/units.h"

namespace rubid {
namespace detail {

// Time derivative of an event function along the flow: analytic where events.h has it, else a
// central difference in time (only its value is needed: it scales the implicit-function
// correction of the event time).
inline double EventRate(EventKind kind, const Model& p, const Mode& mode,
                        const SpeedProfile& profile, double t, const State& s, const State& f) {
  const double exact = EventRateAnalytic(kind, p, mode, Kinematics(profile, t), s, f);
  if (!std::isnan(exact)) return exact;
  const double eps = 1e-6 * 2.0 * kPi / std::max(1.0, profile.Omega(t));
  auto h = [&](double dt) {
    return EventFunction(kind, p, mode, Kinematics(profile, t + dt), Axpy(s, dt, f));
  };
  return (h(eps) - h(-eps)) / (2.0 * eps);
}

// Typical size of an event function, to tell "on the surface" (|h| below kOnSurface times it:
// the rounding left by HandleEvent's projection) from a state clearly on one side.
inline double EventScale(EventKind kind, const Model& p, double omega) {
  switch (kind) {
    case EventKind::kContact: return p.d;
    case EventKind::kDeadband: return p.db * p.db;
    case EventKind::kSlip: return omega * p.Rs;
    case EventKind::kRelease: return p.k * p.d + p.m * p.e * omega * omega + std::abs(p.W);
    case EventKind::kSeparate:  // Hunt-Crossley: a factor; Kelvin-Voigt: a force
      return p.law == ContactLaw::kKelvinVoigt ? p.Kc * p.d + p.Cc * omega * p.d : 1.0;
  }
  return 1.0;
}
constexpr double kOnSurface = 1e-9;

// Cubic Hermite model of h on [0, 1]: extremum of a0 + a1 u + a2 u^2 + a3 u^3 inside (0, 1).
inline bool CubicExtremum(double h0, double d0, double h1, double d1, bool want_max, double* u,
                          double* value) {
  const double a1 = d0, a2 = -3 * h0 - 2 * d0 + 3 * h1 - d1, a3 = 2 * h0 + d0 - 2 * h1 + d1;
  double roots[2];
  int n = 0;
  if (std::abs(a3) < 1e-14 * (std::abs(a1) + std::abs(a2))) {
    if (a2 != 0) roots[n++] = -a1 / (2 * a2);
  } else {
    const double disc = a2 * a2 - 3 * a1 * a3;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      roots[n++] = (-a2 + sq) / (3 * a3);
      roots[n++] = (-a2 - sq) / (3 * a3);
    }
  }
  bool found = false;
  for (int i = 0; i < n; ++i) {
    const double r = roots[i];
    if (!(r > 0 && r < 1)) continue;
    const double v = h0 + r * (a1 + r * (a2 + r * a3));
    const double curv = 2 * a2 + 6 * a3 * r;
    if (want_max ? curv > 0 : curv < 0) continue;
    if (!found || (want_max ? v > *value : v < *value)) {
      *u = r;
      *value = v;
      found = true;
    }
  }
  return found;
}

}  // namespace detail
}  // namespace rubid
