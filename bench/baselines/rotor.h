// The rubbing Jeffcott rotor at constant speed, written again from Eq. (1)-(3) for the baseline
// integrators — independent of rubid's simulator (only rubid's parameter struct is shared).
// Conventions as rubid's: rotation from +x to +y, protrusion at y = d, friction -mu N sign(slip)
// in x with slip = x' - omega Rs, bearing dead band F = k (1 - db/|r|) r for |r| > db, 0 inside.
#pragma once

#include <cmath>

#include "rubid/model/model.h"

namespace rubid::bench {

// Which side of each switching surface the motion is on. Event-located baselines hold it fixed
// over a step and switch it at located roots; the fixed-step RK4 re-tests signs at every stage.
struct Side {
  bool contact = false;  // y > d
  bool outside = true;   // |r| > db (always true when db = 0)
  int slip = -1;         // sign of x' - omega Rs
};

// Parameters of the piecewise-linear law at one constant speed; theta = omega t + beta.
struct Rotor {
  double m, c, k, e, beta, db, d, Rs, Kc, mu, omega;
  Rotor(const Model& p, double rpm)
      : m(p.m), c(p.c), k(p.k), e(p.e), beta(p.beta), db(p.db), d(p.d), Rs(p.Rs), Kc(p.Kc),
        mu(p.mu), omega(rpm * 2.0 * 3.14159265358979323846 / 60.0) {}

  // State u = (x, y, x', y'); writes du/dt on the given side of every surface.
  void Rhs(const Side& side, double t, const double* u, double* du) const {
    const double phi = omega * t + beta;
    const double me_w2 = m * e * omega * omega;
    double fx = me_w2 * std::cos(phi) - c * u[2];
    double fy = me_w2 * std::sin(phi) - c * u[3];
    if (db <= 0.0) {
      fx -= k * u[0];
      fy -= k * u[1];
    } else if (side.outside) {
      const double s = k * (1.0 - db / std::sqrt(u[0] * u[0] + u[1] * u[1]));
      fx -= s * u[0];
      fy -= s * u[1];
    }
    if (side.contact) {
      const double n = Kc * (u[1] - d);
      fy -= n;
      fx -= mu * n * side.slip;
    }
    du[0] = u[2];
    du[1] = u[3];
    du[2] = fx / m;
    du[3] = fy / m;
  }

  // The side a state is on, by sign tests.
  Side SideOf(const double* u) const {
    Side s;
    s.contact = u[1] > d;
    s.outside = db <= 0.0 || std::hypot(u[0], u[1]) > db;
    s.slip = u[2] - omega * Rs > 0 ? 1 : -1;
    return s;
  }

  // Switching functions, each positive on the "true" side: y - d, |r| - db, x' - omega Rs.
  static constexpr int kSurfaces = 3;
  void Surfaces(const double* u, double* g) const {
    g[0] = u[1] - d;
    g[1] = db > 0.0 ? std::hypot(u[0], u[1]) - db : 1.0;
    g[2] = u[2] - omega * Rs;
  }
  // Whether surface i can switch anything on this side (slip matters only in contact).
  bool Active(int i, const Side& side) const {
    if (i == 1) return db > 0.0;
    if (i == 2) return side.contact && mu != 0.0;
    return true;
  }
  // The side after crossing surface i in the given direction (+1: g became positive).
  static void Cross(int i, int direction, Side* side) {
    if (i == 0) side->contact = direction > 0;
    if (i == 1) side->outside = direction > 0;
    if (i == 2) side->slip = direction > 0 ? 1 : -1;
  }
  // Whether the side holds surface i's function positive (contact, outside, slip > 0).
  static bool OnPositiveSide(int i, const Side& side) {
    return i == 0 ? side.contact : i == 1 ? side.outside : side.slip > 0;
  }
};

// Cubic Hermite interpolation of a position from its values and rates at both ends of a step of
// length h, at fraction w in [0, 1] (samples between fixed RK4 steps).
inline double CubicHermite(double p0, double v0, double p1, double v1, double h, double w) {
  const double w2 = w * w, w3 = w2 * w;
  return (2 * w3 - 3 * w2 + 1) * p0 + (w3 - 2 * w2 + w) * h * v0 + (-2 * w3 + 3 * w2) * p1 +
         (w3 - w2) * h * v1;
}

// Quintic Hermite (value, rate, acceleration at both ends): samples between high-order steps.
inline double QuinticHermite(double p0, double v0, double a0, double p1, double v1, double a1,
                             double h, double w) {
  const double w2 = w * w, w3 = w2 * w, w4 = w3 * w, w5 = w4 * w;
  return (1 - 10 * w3 + 15 * w4 - 6 * w5) * p0 + (w - 6 * w3 + 8 * w4 - 3 * w5) * h * v0 +
         (0.5 * w2 - 1.5 * w3 + 1.5 * w4 - 0.5 * w5) * h * h * a0 +
         (10 * w3 - 15 * w4 + 6 * w5) * p1 + (-4 * w3 + 7 * w4 - 3 * w5) * h * v1 +
         (0.5 * w3 - w4 + 0.5 * w5) * h * h * a1;
}

}  // namespace rubid::bench
