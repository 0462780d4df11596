// Switching surfaces of the rubbing rotor and what happens on each. Every event is written as
// h(t, s) <= 0 in the current mode; it fires where h becomes positive.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cmath>

#include "rubid/model/dynamics.h"

namespace rubid {

enum class EventKind {
  kContact,      // y = d: contact entry/exit (piecewise, Hunt-Crossley, Kelvin-Voigt) or impact
  kDeadband,     // |r| = db: the shaft meets or leaves the bearing clearance
  kSlip,         // x' - omega Rs = 0 while rubbing: friction reverses
  kRelease,      // rebound, stuck: the stop load turns negative
  kSeparate,     // Hunt-Crossley, Kelvin-Voigt: the damped force reaches zero (or comes back)
};
constexpr std::array<EventKind, 5> kAllEvents = {EventKind::kContact, EventKind::kDeadband,
                                                 EventKind::kSlip, EventKind::kRelease,
                                                 EventKind::kSeparate};

const char* EventName(EventKind kind);

template <typename T>
RUBID_INLINE bool EventActive(EventKind kind, const ModelT<T>& p, const Mode& mode) {
  switch (kind) {
    case EventKind::kContact:
      return !(p.law == ContactLaw::kRebound && mode.stuck);
    case EventKind::kDeadband:
      return p.db > 0.0;
    case EventKind::kSlip:
      return p.mu != 0.0 &&
             ((p.law != ContactLaw::kRebound && mode.contact) ||
              (p.law == ContactLaw::kRebound && mode.stuck && p.rebound_friction));
    case EventKind::kRelease:
      return p.law == ContactLaw::kRebound && mode.stuck;
    case EventKind::kSeparate:
      // Kelvin-Voigt without damping is the piecewise law: N = Kc δ > 0 all through a contact.
      return mode.contact && (p.law == ContactLaw::kHuntCrossley ||
                              (p.law == ContactLaw::kKelvinVoigt && p.Cc != 0.0));
  }
  return false;
}

// The event function h, signed so that h <= 0 holds in the current mode.
template <typename T>
T EventFunction(EventKind kind, const ModelT<T>& p, const Mode& mode, const KinematicsT<T>& kin,
                const StateT<T>& s) {
  switch (kind) {
    case EventKind::kContact: {
      const T g = s.y - p.d;
      return (p.law != ContactLaw::kRebound && mode.contact) ? T(-g) : g;
    }
    case EventKind::kDeadband: {
      const T g = s.x * s.x + s.y * s.y - p.db * p.db;
      return mode.outside_deadband ? T(-g) : g;
    }
    case EventKind::kSlip: {
      const T g = s.vx - kin.omega * p.Rs;
      return mode.slip_sign > 0 ? T(-g) : g;
    }
    case EventKind::kRelease:
      return -StopLoad(p, mode, kin, s);
    case EventKind::kSeparate: {
      const T g = p.law == ContactLaw::kKelvinVoigt ? contact::KelvinVoigtForce(p, s)
                                                    : contact::HuntCrossleyFactor(p, s);
      return mode.separated ? g : T(-g);
    }
  }
  return T(0.0);
}

// Time derivative of EventFunction along the flow (f = state derivative), where it has a closed
// form; NaN for the stick release, whose rate the caller takes by a difference in time.
inline double EventRateAnalytic(EventKind kind, const Model& p, const Mode& mode,
                                const KinematicsT<double>& kin, const State& s, const State& f) {
  switch (kind) {
    case EventKind::kContact:
      return (p.law != ContactLaw::kRebound && mode.contact) ? -s.vy : s.vy;
    case EventKind::kDeadband: {
      const double g = 2.0 * (s.x * s.vx + s.y * s.vy);
      return mode.outside_deadband ? -g : g;
    }
    case EventKind::kSlip: {
      const double g = f.vx - kin.alpha * p.Rs;
      return mode.slip_sign > 0 ? -g : g;
    }
    case EventKind::kSeparate: {
      const double g = p.law == ContactLaw::kKelvinVoigt ? p.Kc * s.vy + p.Cc * f.vy
                                                         : 1.5 * p.hc_alpha * f.vy;
      return mode.separated ? g : -g;
    }
    case EventKind::kRelease:
      break;
  }
  return std::nan("");
}

// The event function as a.z + a0 (z = x, y, x', y') where it is affine in the state at a given
// speed: contact (not stuck), slip and the Kelvin-Voigt force zero. False for the others (the
// dead band's is quadratic).
inline bool EventAffine(EventKind kind, const Model& p, const Mode& mode, double omega,
                        Eigen::Vector4d* a, double* a0) {
  a->setZero();
  switch (kind) {
    case EventKind::kContact: {
      if (p.law == ContactLaw::kRebound && mode.stuck) return false;
      const double sign = (p.law != ContactLaw::kRebound && mode.contact) ? -1.0 : 1.0;
      (*a)(1) = sign;
      *a0 = -sign * p.d;
      return true;
    }
    case EventKind::kSlip: {
      const double sign = mode.slip_sign > 0 ? -1.0 : 1.0;
      (*a)(2) = sign;
      *a0 = -sign * omega * p.Rs;
      return true;
    }
    case EventKind::kSeparate: {
      if (p.law != ContactLaw::kKelvinVoigt) return false;
      const double sign = mode.separated ? 1.0 : -1.0;  // Kc (y - d) + Cc y'
      (*a)(1) = sign * p.Kc;
      (*a)(3) = sign * p.Cc;
      *a0 = -sign * p.Kc * p.d;
      return true;
    }
    default:
      return false;
  }
}

// Handles an event at a state on the surface: switches the mode and projects the state exactly
// onto the surface (so that the event just handled does not fire again at once).
template <typename T>
void HandleEvent(EventKind kind, const ModelT<T>& p, const KinematicsT<T>& kin, StateT<T>* s,
                 Mode* mode, long* impacts) {
  using std::sqrt;
  switch (kind) {
    case EventKind::kContact:
      if (p.law == ContactLaw::kRebound) {
        const T slip = s->vx - kin.omega * p.Rs;
        mode->stuck = contact::ApplyReboundImpact(p, slip, StopLoad(p, *mode, kin, *s), s);
        mode->slip_sign = slip > 0.0 ? 1 : -1;
        ++*impacts;
      } else {
        mode->contact = !mode->contact;
        mode->separated = false;
        s->y = p.d;
        const T slip = s->vx - kin.omega * p.Rs;
        mode->slip_sign = slip > 0.0 ? 1 : -1;
      }
      break;
    case EventKind::kDeadband: {
      mode->outside_deadband = !mode->outside_deadband;
      const T r = sqrt(s->x * s->x + s->y * s->y);
      if (r > 0.0) {
        s->x *= p.db / r;
        s->y *= p.db / r;
      }
      break;
    }
    case EventKind::kSlip:
      mode->slip_sign = -mode->slip_sign;
      break;
    case EventKind::kRelease:
      mode->stuck = false;
      s->y = p.d;
      s->vy = T(0.0);
      break;
    case EventKind::kSeparate:
      mode->separated = !mode->separated;
      break;
  }
}

}  // namespace rubid
