// Right-hand side of Eq. (1)-(2) with the unbalance of a varying speed, the bearing-clearance dead
// band and the contact law of the current mode.
#pragma once

#include <cmath>
#include <type_traits>

#include "rubid/model/contact/hunt_crossley.h"
#include "rubid/model/contact/kelvin_voigt.h"
#include "rubid/model/contact/piecewise_linear.h"
#include "rubid/model/contact/rebound.h"
#include "rubid/model/model.h"
#include "rubid/model/scalar.h"
#include "rubid/model/speed_profile.h"
#include "rubid/model/state.h"

namespace rubid {

template <typename T>
struct KinematicsT {
  T theta, omega, alpha;  // shaft angle (rad), speed (rad/s), acceleration (rad/s^2)
};

template <typename T>
RUBID_INLINE KinematicsT<T> Kinematics(const SpeedProfile& profile, const T& t) {
  KinematicsT<T> k;
  profile.Evaluate(t, &k.theta, &k.omega, &k.alpha);
  return k;
}

// The sine and cosine of the last unbalance angle θ + β asked: a Taylor step's end rate and the
// next step's series are at the same angle, so one sincos serves both (the same values; a Jet's
// from its value's, as SinCos in scalar.h).
struct UnbalanceAngle {
  double phi = std::nan(""), sin_phi = 0, cos_phi = 1;
  void At(double angle, double* s, double* c) {
    if (!(angle == phi)) {
      phi = angle;
#if defined(__GNUC__) && !defined(__clang__)  // clang has no __builtin_sincos
      __builtin_sincos(angle, &sin_phi, &cos_phi);  // what sin(x), cos(x) together compile to
#else
      sin_phi = std::sin(angle);
      cos_phi = std::cos(angle);
#endif
    }
    *s = sin_phi;
    *c = cos_phi;
  }
  template <typename J>
  void AtJet(const J& angle, J* s, J* c) {
    double sv, cv;
    At(angle.a, &sv, &cv);
    s->a = sv;
    s->v = cv * angle.v;
    c->a = cv;
    c->v = -sv * angle.v;
  }
};

// Unbalance, damping, static load and shaft force: everything but the contact. The kinematics'
// scalar K is T, or double where the time carries no derivatives (a Jet step: fewer Jet products
// per call). angle (may be null): where the unbalance's sine and cosine are kept.
template <typename T, typename K>
RUBID_FLATTEN void FreeForce(const ModelT<T>& p, const Mode& mode, const KinematicsT<K>& kin,
                             const StateT<T>& s, T* fx, T* fy, UnbalanceAngle* angle = nullptr) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T phi = kin.theta + p.beta;
  const K w2 = kin.omega * kin.omega;
  const T me = p.m * p.e;
  // Unbalance m e (θ'² cos(θ+β) + θ'' sin(θ+β), θ'² sin(θ+β) - θ'' cos(θ+β)); Eq. (1)-(2) at θ'' = 0.
  if constexpr (std::is_arithmetic_v<T>) {
    if (angle) {
      double sin_phi, cos_phi;
      angle->At(phi, &sin_phi, &cos_phi);
      *fx = me * (w2 * cos_phi + kin.alpha * sin_phi) - p.c * s.vx;
      *fy = me * (w2 * sin_phi - kin.alpha * cos_phi) - p.c * s.vy;
    } else {
      *fx = me * (w2 * cos(phi) + kin.alpha * sin(phi)) - p.c * s.vx;
      *fy = me * (w2 * sin(phi) - kin.alpha * cos(phi)) - p.c * s.vy;
    }
  } else {
    T sin_phi, cos_phi;
    if (angle) {
      angle->AtJet(phi, &sin_phi, &cos_phi);
    } else {
      SinCos(phi, &sin_phi, &cos_phi);
    }
    *fx = me * (w2 * cos_phi + kin.alpha * sin_phi) - p.c * s.vx;
    *fy = me * (w2 * sin_phi - kin.alpha * cos_phi) - p.c * s.vy;
  }
  if (HasStaticLoad(p)) {  // a constant force on Eq. (1)-(2)'s right-hand side (gravity)
    *fx += p.W * cos(p.W_angle);
    *fy += p.W * sin(p.W_angle);
  }
  if (!(p.db > 0.0)) {
    *fx -= p.k * s.x;
    *fy -= p.k * s.y;
  } else if (mode.outside_deadband) {
    // Massless journals in round bores: F = k (1 - db/|r|) r outside the dead band, 0 inside.
    const T r = sqrt(s.x * s.x + s.y * s.y);
    const T scale = p.k * (1.0 - p.db / r);
    *fx -= scale * s.x;
    *fy -= scale * s.y;
  }
}

// Free-flight force in y with the shaft held on the stop (y = d, y' = 0): the load a stuck shaft
// puts on the protrusion; the stick ends where it turns negative.
template <typename T, typename K>
T StopLoad(const ModelT<T>& p, const Mode& mode, const KinematicsT<K>& kin, const StateT<T>& s) {
  StateT<T> on = s;
  on.y = p.d;
  on.vy = T(0.0);
  T fx, fy;
  FreeForce(p, mode, kin, on, &fx, &fy);
  return fy;
}

// Time derivative of the state (x', y', x'', y'') in the given mode (angle: as FreeForce's).
template <typename T, typename K>
RUBID_FLATTEN StateT<T> Derivative(const ModelT<T>& p, const Mode& mode, const KinematicsT<K>& kin,
                                   const StateT<T>& s, UnbalanceAngle* angle = nullptr) {
  T fx, fy;
  FreeForce(p, mode, kin, s, &fx, &fy, angle);
  switch (p.law) {
    case ContactLaw::kPiecewiseLinear:
      contact::AddPiecewiseLinearForce(p, mode, s, &fx, &fy);
      break;
    case ContactLaw::kHuntCrossley:
      contact::AddHuntCrossleyForce(p, mode, s, &fx, &fy);
      break;
    case ContactLaw::kKelvinVoigt:
      contact::AddKelvinVoigtForce(p, mode, s, &fx, &fy);
      break;
    case ContactLaw::kRebound:
      if (mode.stuck) {
        const T load = fy;  // the state is on the stop, so this is StopLoad
        contact::AddStuckForce(p, mode, load, &fx, &fy);
      }
      break;
  }
  StateT<T> ds;
  ds.x = s.vx;
  ds.y = mode.stuck ? T(0.0) : s.vy;
  ds.vx = fx / p.m;
  ds.vy = mode.stuck ? T(0.0) : fy / p.m;
  return ds;
}

}  // namespace rubid
