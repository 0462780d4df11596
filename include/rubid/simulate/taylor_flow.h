// Taylor-series flow of a mode outside the bearing dead band at constant speed, where the shaft
// force k (1 - db/|r|) r (Eq. 1-2 with the clearance) is not linear:
//   z' = A z + b0 + e w^2 (cos phi, sin phi) + kappa r/|r|,  kappa = k db / m,
// with A, b0 those of the mode without the clearance (the contact of Eq. (3) or Kelvin-Voigt
// pushing). The series' coefficients follow from the equation by recurrences (automatic
// differentiation of the field: |r|^2 and |r|^-1 are Cauchy products and a power), so one
// expansion gives a long step, its error bound and the state anywhere on it (the samples and
// the event functions: no re-stepping).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <type_traits>
#include <vector>

#include "rubid/model/model.h"
#include "rubid/model/scalar.h"
#include "rubid/model/state.h"

namespace rubid {

template <typename T>
class TaylorFlow {
 public:
  // Whether the mode's field has the form above: outside a non-zero dead band, not stuck on
  // the rebound stop, no Hunt-Crossley force acting.
  static bool Applies(const Model& p, const Mode& mode) {
    if (!(p.db > 0.0) || !mode.outside_deadband) return false;
    if (p.law == ContactLaw::kRebound && mode.stuck) return false;
    if (p.law == ContactLaw::kHuntCrossley && mode.contact && !mode.separated) return false;
    return true;
  }

  // The series of the solution through s0 at shaft angle theta0 (rad), speed omega (rad/s),
  // to the given order (2 to kMaxOrder).
  static constexpr int kMaxOrder = 40;
  void Expand(const ModelT<T>& p, const Mode& mode, double theta0, double omega,
              const StateT<T>& s0, int order);

  // The longest step whose truncation error stays within the tolerances (per component:
  // atol + rtol times the state's size), from the last two coefficients, s.
  double StepFor(double rtol, double atol_position, double atol_velocity) const;

  // The state tau after the start, and its time derivative (the series differentiated).
  StateT<T> At(double tau, StateT<T>* rate = nullptr) const;

  // Upper bounds over [0, h] of an affine function a.z + a0 of the state and of db^2 - |r|^2,
  // from the coefficients' magnitudes (a crossing and return inside the step cannot hide).
  double AffineUpperBound(const double a[4], double a0, double h) const;
  double ClearanceUpperBound(double db, double h) const;

  // x and y only (a record's samples).
  void PositionAt(double tau, T* x, T* y) const;

  // At() in double, from the coefficients' values (the event search's: no derivatives).
  State ValueAt(double tau) const;

  int order() const { return order_; }

 private:
  // 1/n and -1/(2n), n <= kMaxOrder (no division in the recurrences).
  static constexpr auto kInverse = [] {
    std::array<double, kMaxOrder + 1> a{};
    for (int n = 1; n <= kMaxOrder; ++n) a[n] = 1.0 / n;
    return a;
  }();
  static constexpr auto kMinusHalfOver = [] {
    std::array<double, kMaxOrder + 1> a{};
    for (int n = 1; n <= kMaxOrder; ++n) a[n] = -0.5 / n;
    return a;
  }();
  // Expand()'s recurrences for double with x and y (and x', y') as the two lanes of one packed
  // operation: the same sums, half the instructions.
  // kOrder > 0: the order fixed at compile time, so that the loops unroll (kOrder 0: order_).
  template <int kOrder>
  void ExpandPacked(double axx, double axy, double axv, double axw, double ayy, double ayv,
                    double bx, double by, double kappa, double qr, double qi, double omega,
                    const StateT<T>& s0);
#if defined(__GNUC__)
  typedef double V2 __attribute__((vector_size(16)));
  // double: the coefficients of (x, y) and (x', y') as the lanes of packed operations.
  V2 pos_[kMaxOrder + 1], vel_[kMaxOrder + 1];
#endif
  int order_ = 0;
  std::vector<T> c_[4];  // x, y, x', y': c_[i][n] is the coefficient of tau^n
  std::vector<T> s_, w_;  // |r|^2 and |r|^-1 (the packed path: |r|)
};

template <typename T>
void TaylorFlow<T>::Expand(const ModelT<T>& p, const Mode& mode, double theta0, double omega,
                           const StateT<T>& s0, int order) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  order_ = order;
  for (auto& c : c_) c.resize(order + 1);
  s_.resize(order + 1);
  w_.resize(order + 1);
  // The affine part: damping, shaft spring, static load and the mode's contact force.
  const T inv_m = 1.0 / p.m;
  T axx = -p.k * inv_m, axv = -p.c * inv_m, axy = T(0.0), axw = T(0.0);
  T ayy = -p.k * inv_m, ayv = -p.c * inv_m;
  T bx = T(0.0), by = T(0.0);
  if (HasStaticLoad(p)) {
    bx += p.W * cos(p.W_angle) * inv_m;
    by += p.W * sin(p.W_angle) * inv_m;
  }
  const bool piecewise = p.law == ContactLaw::kPiecewiseLinear && mode.contact;
  const bool kelvin = p.law == ContactLaw::kKelvinVoigt && mode.contact && !mode.separated;
  if (piecewise || kelvin) {
    // N = Kc (y - d) [+ Cc y']: -N in y, friction -mu N slip_sign in x.
    const T fr = p.mu * double(mode.slip_sign);
    ayy -= p.Kc * inv_m;
    by += p.Kc * p.d * inv_m;
    axy -= fr * p.Kc * inv_m;
    bx += fr * p.Kc * p.d * inv_m;
    if (kelvin) {
      ayv -= p.Cc * inv_m;
      axw -= fr * p.Cc * inv_m;
    }
  }
  const T kappa = p.k * p.db * inv_m;
  // Unbalance e w^2 e^{i phi}, phi = theta0 + beta + omega tau: coefficient n is
  // e w^2 e^{i phi0} (i omega)^n / n!.
  const T phi0 = theta0 + p.beta;
  T qr = p.e * (omega * omega) * cos(phi0), qi = p.e * (omega * omega) * sin(phi0);
  if constexpr (std::is_same_v<T, double>) {
#if defined(__GNUC__)
    // The usual orders unrolled; others by the same loops.
    switch (order) {
      case 8:
        ExpandPacked<8>(axx, axy, axv, axw, ayy, ayv, bx, by, kappa, qr, qi, omega, s0);
        return;
      case 10:
        ExpandPacked<10>(axx, axy, axv, axw, ayy, ayv, bx, by, kappa, qr, qi, omega, s0);
        return;
      case 12:
        ExpandPacked<12>(axx, axy, axv, axw, ayy, ayv, bx, by, kappa, qr, qi, omega, s0);
        return;
      case 14:
        ExpandPacked<14>(axx, axy, axv, axw, ayy, ayv, bx, by, kappa, qr, qi, omega, s0);
        return;
      case 16:
        ExpandPacked<16>(axx, axy, axv, axw, ayy, ayv, bx, by, kappa, qr, qi, omega, s0);
        return;
      default:
        ExpandPacked<0>(axx, axy, axv, axw, ayy, ayv, bx, by, kappa, qr, qi, omega, s0);
        return;
    }
#endif
  }
  T* x = c_[0].data();
  T* y = c_[1].data();
  T* vx = c_[2].data();
  T* vy = c_[3].data();
  T* sq = s_.data();
  T* w = w_.data();
  x[0] = s0.x;
  y[0] = s0.y;
  vx[0] = s0.vx;
  vy[0] = s0.vy;
  T inv_s0 = T(0.0);
  for (int n = 0; n < order; ++n) {
    // |r|^2 = x x + y y (a Cauchy product, symmetric: the pairs j, n - j twice, the middle once).
    T s = T(0.0);
    for (int j = 0; j < (n + 1) / 2; ++j) s += x[j] * x[n - j] + y[j] * y[n - j];
    s = 2.0 * s;
    if (n % 2 == 0) s += x[n / 2] * x[n / 2] + y[n / 2] * y[n / 2];
    sq[n] = s;
    // w = (|r|^2)^(-1/2): from w' s = -s' w / 2, n s_0 w_n = -1/2 sum_{j<n} (n + j) s_{n-j} w_j.
    if (n == 0) {
      w[0] = 1.0 / sqrt(s);
      inv_s0 = w[0] * w[0];
    } else {
      T acc = T(0.0);
      for (int j = 0; j < n; ++j) acc += double(n + j) * (sq[n - j] * w[j]);
      w[n] = acc * (kMinusHalfOver[n] * inv_s0);
    }
    T rx = T(0.0), ry = T(0.0);  // r/|r|
    for (int j = 0; j <= n; ++j) {
      rx += x[j] * w[n - j];
      ry += y[j] * w[n - j];
    }
    T fx = axx * x[n] + axy * y[n] + axv * vx[n] + axw * vy[n] + kappa * rx + qr;
    T fy = ayy * y[n] + ayv * vy[n] + kappa * ry + qi;
    if (n == 0) {
      fx += bx;
      fy += by;
    }
    const double inv = kInverse[n + 1];
    x[n + 1] = vx[n] * inv;
    y[n + 1] = vy[n] * inv;
    vx[n + 1] = fx * inv;
    vy[n + 1] = fy * inv;
    // (i omega)/(n + 1) times the unbalance's coefficient.
    const T qr_next = -qi * (omega * inv);
    qi = qr * (omega * inv);
    qr = qr_next;
  }
  T s = T(0.0);  // |r|^2 to the full order (the clearance bound)
  for (int j = 0; j <= order; ++j) s += x[j] * x[order - j] + y[j] * y[order - j];
  sq[order] = s;
}

template <typename T>
template <int kOrder>
void TaylorFlow<T>::ExpandPacked(double axx, double axy, double axv, double axw, double ayy,
                                 double ayv, double bx, double by, double kappa, double qr,
                                 double qi, double omega, const StateT<T>& s0) {
#if defined(__GNUC__)
  V2* pos = pos_;
  V2* vel = vel_;
  V2 unit[kMaxOrder + 1];
  double* sq = s_.data();
  double* q = w_.data();  // here |r|, not its inverse
  pos[0] = V2{s0.x, s0.y};
  vel[0] = V2{s0.vx, s0.vy};
  double inv_q0 = 0.0;
  const int order = kOrder > 0 ? kOrder : order_;
#pragma GCC unroll 24
  for (int n = 0; n < order; ++n) {
    V2 acc = V2{0.0, 0.0};
    for (int j = 0; j < (n + 1) / 2; ++j) acc += pos[j] * pos[n - j];
    acc = 2.0 * acc;
    if (n % 2 == 0) acc += pos[n / 2] * pos[n / 2];
    const double s = acc[0] + acc[1];
    sq[n] = s;
    // q = |r| (q^2 = |r|^2, symmetric) and u = r/q (u q = r): the packed path's form of r/|r|,
    // fewer products than the power recurrence.
    V2 u;
    if (n == 0) {
      q[0] = std::sqrt(s);
      inv_q0 = 1.0 / q[0];
      u = pos[0] * inv_q0;
    } else {
      double sum = 0.0;
      for (int j = 1; j <= (n - 1) / 2; ++j) sum += q[j] * q[n - j];
      sum = 2.0 * sum;
      if (n % 2 == 0) sum += q[n / 2] * q[n / 2];
      q[n] = (s - sum) * (0.5 * inv_q0);
      V2 acc_u = pos[n];
      for (int j = 1; j <= n; ++j) acc_u -= unit[n - j] * q[j];
      u = acc_u * inv_q0;
    }
    unit[n] = u;
    const V2 r = u;
    double fx = axx * pos[n][0] + axy * pos[n][1] + axv * vel[n][0] + axw * vel[n][1] +
                kappa * r[0] + qr;
    double fy = ayy * pos[n][1] + ayv * vel[n][1] + kappa * r[1] + qi;
    if (n == 0) {
      fx += bx;
      fy += by;
    }
    const double inv = kInverse[n + 1];
    pos[n + 1] = vel[n] * inv;
    vel[n + 1] = V2{fx, fy} * inv;
    const double qr_next = -qi * (omega * inv);
    qi = qr * (omega * inv);
    qr = qr_next;
  }
  V2 acc = V2{0.0, 0.0};
  for (int j = 0; j <= order; ++j) acc += pos[j] * pos[order - j];
  sq[order] = acc[0] + acc[1];
  for (int n = 0; n <= order; ++n) {
    c_[0][n] = pos[n][0];
    c_[1][n] = pos[n][1];
    c_[2][n] = vel[n][0];
    c_[3][n] = vel[n][1];
  }
#endif
}

template <typename T>
double TaylorFlow<T>::StepFor(double rtol, double atol_position, double atol_velocity) const {
  auto V = [](const T& v) { return std::abs(ValueOf(v)); };
  const double pos = atol_position + rtol * std::max(V(c_[0][0]), V(c_[1][0]));
  const double vel = atol_velocity + rtol * std::max(V(c_[2][0]), V(c_[3][0]));
  double log_h = HUGE_VAL;  // min over the last two orders of (1 / a_n)^(1/n), by one exp
  for (int n = order_ - 1; n <= order_; ++n) {
    const double a = std::max(std::max(V(c_[0][n]), V(c_[1][n])) / pos,
                              std::max(V(c_[2][n]), V(c_[3][n])) / vel);
    if (a > 0) log_h = std::min(log_h, -std::log(a) / n);
  }
  return log_h == HUGE_VAL ? HUGE_VAL : std::exp(log_h);
}

template <typename T>
StateT<T> TaylorFlow<T>::At(double tau, StateT<T>* rate) const {
#if defined(__GNUC__)
  if constexpr (std::is_same_v<T, double>) {
    V2 p = pos_[order_], v = vel_[order_];
    for (int n = order_ - 1; n >= 0; --n) {
      p = p * tau + pos_[n];
      v = v * tau + vel_[n];
    }
    if (rate) {
      V2 dp = pos_[order_] * double(order_), dv = vel_[order_] * double(order_);
      for (int n = order_ - 1; n >= 1; --n) {
        dp = dp * tau + pos_[n] * double(n);
        dv = dv * tau + vel_[n] * double(n);
      }
      *rate = StateT<T>{dp[0], dp[1], dv[0], dv[1]};
    }
    return StateT<T>{p[0], p[1], v[0], v[1]};
  }
#endif
  T z[4];
  for (int i = 0; i < 4; ++i) {
    const T* c = c_[i].data();
    T v = c[order_];
    for (int n = order_ - 1; n >= 0; --n) v = v * tau + c[n];
    z[i] = v;
  }
  if (rate) {
    T dz[4];
    for (int i = 0; i < 4; ++i) {
      const T* c = c_[i].data();
      T d = c[order_] * double(order_);
      for (int n = order_ - 1; n >= 1; --n) d = d * tau + c[n] * double(n);
      dz[i] = d;
    }
    *rate = StateT<T>{dz[0], dz[1], dz[2], dz[3]};
  }
  return StateT<T>{z[0], z[1], z[2], z[3]};
}

template <typename T>
double TaylorFlow<T>::AffineUpperBound(const double a[4], double a0, double h) const {
  int nz[4], k = 0;  // the components in the function (usually one)
  for (int i = 0; i < 4; ++i) {
    if (a[i] != 0.0) nz[k++] = i;
  }
  auto g = [&](int n) {
    double v = 0.0;
    for (int i = 0; i < k; ++i) v += a[nz[i]] * ValueOf(c_[nz[i]][n]);
    return v;
  };
  double bound = 0.0;
  for (int n = order_; n >= 1; --n) bound = (bound + std::abs(g(n))) * h;
  return a0 + g(0) + bound;
}

template <typename T>
double TaylorFlow<T>::ClearanceUpperBound(double db, double h) const {
  double bound = 0.0;
  for (int n = order_; n >= 1; --n) bound = (bound + std::abs(ValueOf(s_[n]))) * h;
  return db * db - ValueOf(s_[0]) + bound;
}

template <typename T>
void TaylorFlow<T>::PositionAt(double tau, T* x, T* y) const {
#if defined(__GNUC__)
  if constexpr (std::is_same_v<T, double>) {
    V2 p = pos_[order_];
    for (int n = order_ - 1; n >= 0; --n) p = p * tau + pos_[n];
    *x = p[0];
    *y = p[1];
    return;
  }
#endif
  const T* cx = c_[0].data();
  const T* cy = c_[1].data();
  T vx = cx[order_], vy = cy[order_];
  for (int n = order_ - 1; n >= 0; --n) {
    vx = vx * tau + cx[n];
    vy = vy * tau + cy[n];
  }
  *x = vx;
  *y = vy;
}

template <typename T>
State TaylorFlow<T>::ValueAt(double tau) const {
  if constexpr (std::is_same_v<T, double>) {
    return At(tau);
  } else {
    double z[4];
    for (int i = 0; i < 4; ++i) {
      const auto& c = c_[i];
      double v = ValueOf(c[order_]);
      for (int n = order_ - 1; n >= 0; --n) v = v * tau + ValueOf(c[n]);
      z[i] = v;
    }
    return State{z[0], z[1], z[2], z[3]};
  }
}

extern template class TaylorFlow<double>;  // src/simulate/taylor_flow.cpp

}  // namespace rubid
