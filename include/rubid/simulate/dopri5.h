// One Dormand-Prince 5(4) step of the rotor equations in a fixed mode, with its error estimate,
// and quintic Hermite interpolation inside a step (y, y', y'' known at both ends).
#pragma once

#include <cmath>
#include <type_traits>

#include "rubid/model/dynamics.h"
#include "rubid/model/scalar.h"

namespace rubid {

template <typename T>
RUBID_FLATTEN StateT<T> Axpy(const StateT<T>& s, double a, const StateT<T>& d) {
  return {s.x + a * d.x, s.y + a * d.y, s.vx + a * d.vx, s.vy + a * d.vy};
}

template <typename T>
struct StepResult {
  StateT<T> s1;   // fifth-order solution at t + h
  StateT<T> f1;   // derivative there (first-same-as-last)
  double error;   // RMS of the local error over the tolerance; <= 1 accepts the step
  int rhs;        // derivative evaluations used
};

// The step from (t, s) with derivative f0, length h (s). Time may carry derivatives (Jet).
template <typename T>
RUBID_FLATTEN StepResult<T> DormandPrinceStep(const ModelT<T>& p, const Mode& mode, const SpeedProfile& profile,
                                const T& t, const StateT<T>& s, const StateT<T>& f0, double h,
                                double rtol, double atol_pos, double atol_vel) {
  // Advance's step times carry no derivatives (reset after each event): then the kinematics are
  // plain numbers, the same values with fewer Jet products.
  bool plain_time = true;
  if constexpr (!std::is_arithmetic_v<T>) plain_time = t.v.isZero(0.0);
  const double tv = ValueOf(t);
  auto f = [&](double c, const StateT<T>& y) {
    if (plain_time) return Derivative(p, mode, Kinematics(profile, tv + c * h), y);
    return Derivative(p, mode, Kinematics(profile, T(t + c * h)), y);
  };
  auto comb = [&](std::initializer_list<std::pair<double, const StateT<T>*>> terms) {
    StateT<T> y = s;
    for (const auto& [a, k] : terms) y = Axpy(y, h * a, *k);
    return y;
  };
  const StateT<T>& k1 = f0;
  const StateT<T> k2 = f(1.0 / 5, comb({{1.0 / 5, &k1}}));
  const StateT<T> k3 = f(3.0 / 10, comb({{3.0 / 40, &k1}, {9.0 / 40, &k2}}));
  const StateT<T> k4 = f(4.0 / 5, comb({{44.0 / 45, &k1}, {-56.0 / 15, &k2}, {32.0 / 9, &k3}}));
  const StateT<T> k5 = f(8.0 / 9, comb({{19372.0 / 6561, &k1}, {-25360.0 / 2187, &k2},
                                        {64448.0 / 6561, &k3}, {-212.0 / 729, &k4}}));
  const StateT<T> k6 = f(1.0, comb({{9017.0 / 3168, &k1}, {-355.0 / 33, &k2},
                                    {46732.0 / 5247, &k3}, {49.0 / 176, &k4},
                                    {-5103.0 / 18656, &k5}}));
  StepResult<T> r;
  r.s1 = comb({{35.0 / 384, &k1}, {500.0 / 1113, &k3}, {125.0 / 192, &k4},
               {-2187.0 / 6784, &k5}, {11.0 / 84, &k6}});
  r.f1 = f(1.0, r.s1);
  r.rhs = 6;
  // Error: fifth- minus fourth-order weights.
  constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                   e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
  auto err = [&](double v1, double v3, double v4, double v5, double v6, double v7, double y0,
                 double y1, double atol) {
    const double e = h * (e1 * v1 + e3 * v3 + e4 * v4 + e5 * v5 + e6 * v6 + e7 * v7);
    const double sc = atol + rtol * std::max(std::abs(y0), std::abs(y1));
    return (e / sc) * (e / sc);
  };
  using rubid::ValueOf;
  auto V = [](const T& v) { return ValueOf(v); };
  const double sum =
      err(V(k1.x), V(k3.x), V(k4.x), V(k5.x), V(k6.x), V(r.f1.x), V(s.x), V(r.s1.x), atol_pos) +
      err(V(k1.y), V(k3.y), V(k4.y), V(k5.y), V(k6.y), V(r.f1.y), V(s.y), V(r.s1.y), atol_pos) +
      err(V(k1.vx), V(k3.vx), V(k4.vx), V(k5.vx), V(k6.vx), V(r.f1.vx), V(s.vx), V(r.s1.vx),
          atol_vel) +
      err(V(k1.vy), V(k3.vy), V(k4.vy), V(k5.vy), V(k6.vy), V(r.f1.vy), V(s.vy), V(r.s1.vy),
          atol_vel);
  r.error = std::sqrt(sum / 4.0);
  return r;
}

// Quintic Hermite interpolation of a position from its value, rate and acceleration at both ends
// of a step of length h, at fraction u in [0, 1]; also returns the rate there.
template <typename T, typename U>
RUBID_FLATTEN void QuinticHermite(const T& p0, const T& v0, const T& a0, const T& p1, const T& v1, const T& a1,
                    const U& h, const U& u, T* p, T* v) {
  const U u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
  const U h00 = 1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5;
  const U h10 = u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5;
  const U h20 = 0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u5;
  const U h21 = 0.5 * u3 - u4 + 0.5 * u5;
  const U h11 = -4.0 * u3 + 7.0 * u4 - 3.0 * u5;
  const U h01 = 10.0 * u3 - 15.0 * u4 + 6.0 * u5;
  const U d00 = -30.0 * u2 + 60.0 * u3 - 30.0 * u4;
  const U d10 = 1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4;
  const U d20 = u - 4.5 * u2 + 6.0 * u3 - 2.5 * u4;
  const U d21 = 1.5 * u2 - 4.0 * u3 + 2.5 * u4;
  const U d11 = -12.0 * u2 + 28.0 * u3 - 15.0 * u4;
  const U d01 = 30.0 * u2 - 60.0 * u3 + 30.0 * u4;
  const U hh = h * h;
  *p = h00 * p0 + h10 * (v0 * h) + h20 * (a0 * hh) + h21 * (a1 * hh) + h11 * (v1 * h) + h01 * p1;
  *v = (d00 * p0 + d10 * (v0 * h) + d20 * (a0 * hh) + d21 * (a1 * hh) + d11 * (v1 * h) +
        d01 * p1) / h;
}

}  // namespace rubid
