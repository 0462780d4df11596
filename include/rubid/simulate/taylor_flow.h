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

#include "rubid/model/dynamics.h"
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
  // The unbalance's sine and cosine of the last Expand(), kept (FreeForce's), so that the field
  // at the step's end (the next start's angle) reuses them.
  UnbalanceAngle* angle() { return &angle_; }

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
  // PositionAt at n times (double: four Horner chains side by side, which a chain's latency
  // leaves room for; each sample's operations are PositionAt's, so the same values).
  void PositionsAt(const double* tau, int n, T* x, T* y) const;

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
  // Dispatches ExpandPacked<order> (the usual orders unrolled) and, for Jets, ExpandTangents.
  template <int kOrder>
  void ExpandWith(const T& axx, const T& axy, const T& axv, const T& axw, const T& ayy,
                  const T& ayv, const T& bx, const T& by, const T& kappa, const T& qr,
                  const T& qi, double omega, const StateT<T>& s0);
  // Jets: the derivative parts as tangents of the value recurrences (linear in the tangent:
  // cheaper than Jet products), each direction's (x, y) as the lanes of packed operations.
  template <int kOrder>
  void ExpandTangents(const T& axx, const T& axy, const T& axv, const T& axw, const T& ayy,
                      const T& ayv, const T& bx, const T& by, const T& kappa, const T& qr,
                      const T& qi, double omega, const StateT<T>& s0);
  // The value of coefficient n of component i (x, y, x', y') and of |r|^2.
  double Coef(int i, int n) const;
  double SqCoef(int n) const;
  // Number of derivative directions of T (1 for double: the tangent arrays' unused size).
  static constexpr int Tangents() {
    if constexpr (std::is_arithmetic_v<T>) {
      return 1;
    } else {
      return T::DIMENSION;
    }
  }
  static constexpr int kN = Tangents();
  // Jets by the tangent recurrences where that is faster than Jet arithmetic (measured,
  // Fit/advance in bench_fit.cpp): odd sizes, which Eigen does not pack (Jet<5>: 11.2 -> 8.1 ms;
  // Jet<4> stays on Jet products: 5.9 ms against 8.0).
  static constexpr bool kPackedTangents = std::is_arithmetic_v<T> || kN % 2 != 0;
  bool packed_ = false;  // the coefficients are in pos_, vel_ (and the tangents' arrays)
#if defined(__GNUC__)
  typedef double V2 __attribute__((vector_size(16)));
  // The coefficients' values of (x, y) and (x', y') as the lanes of packed operations.
  V2 pos_[kMaxOrder + 1], vel_[kMaxOrder + 1];
  // Jets: u = r/|r| and |r| (values), |r|^2's values; the tangents of (x, y), (x', y'), |r|.
  // Jets whose series take the tangent recurrences (the others: no tangent arrays, so that
  // their reads compile away).
  static constexpr bool kJetTangents = kPackedTangents && !std::is_arithmetic_v<T>;
  static constexpr int kRows = kJetTangents ? kMaxOrder + 1 : 1;
  V2 unit_[kRows];
  double sqv_[kRows];
  double qv_[kRows];
  V2 dpos_[kRows][kN];
  V2 dvel_[kRows][kN];
#endif
  int order_ = 0;
  UnbalanceAngle angle_;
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
  T sin_phi0, cos_phi0;
  if constexpr (std::is_arithmetic_v<T>) {
    angle_.At(phi0, &sin_phi0, &cos_phi0);
  } else {
    angle_.AtJet(phi0, &sin_phi0, &cos_phi0);
  }
  T qr = p.e * (omega * omega) * cos_phi0, qi = p.e * (omega * omega) * sin_phi0;
#if defined(__GNUC__)
  // The usual orders unrolled; others by the same loops.
  if constexpr (kPackedTangents) {
    packed_ = true;
    auto with = [&](auto k) {
      ExpandWith<decltype(k)::value>(axx, axy, axv, axw, ayy, ayv, bx, by, kappa, qr, qi, omega,
                                     s0);
    };
    switch (order) {
      case 8: return with(std::integral_constant<int, 8>{});
      case 10: return with(std::integral_constant<int, 10>{});
      case 12: return with(std::integral_constant<int, 12>{});
      case 14: return with(std::integral_constant<int, 14>{});
      case 16: return with(std::integral_constant<int, 16>{});
      default: return with(std::integral_constant<int, 0>{});
    }
  }
#endif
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
  constexpr bool kDouble = std::is_same_v<T, double>;
  V2 unit_local[kMaxOrder + 1];
  V2* unit = kDouble ? unit_local : unit_;  // Jets keep it for the tangents
  double* sq;
  double* q;  // here |r|, not its inverse
  if constexpr (kDouble) {
    sq = s_.data();
    q = w_.data();
  } else {
    sq = sqv_;
    q = qv_;
  }
  pos[0] = V2{ValueOf(s0.x), ValueOf(s0.y)};
  vel[0] = V2{ValueOf(s0.vx), ValueOf(s0.vy)};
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
  if constexpr (kDouble) {
    for (int n = 0; n <= order; ++n) {
      c_[0][n] = pos[n][0];
      c_[1][n] = pos[n][1];
      c_[2][n] = vel[n][0];
      c_[3][n] = vel[n][1];
    }
  }
#endif
}

template <typename T>
template <int kOrder>
void TaylorFlow<T>::ExpandWith(const T& axx, const T& axy, const T& axv, const T& axw,
                               const T& ayy, const T& ayv, const T& bx, const T& by,
                               const T& kappa, const T& qr, const T& qi, double omega,
                               const StateT<T>& s0) {
  ExpandPacked<kOrder>(ValueOf(axx), ValueOf(axy), ValueOf(axv), ValueOf(axw), ValueOf(ayy),
                       ValueOf(ayv), ValueOf(bx), ValueOf(by), ValueOf(kappa), ValueOf(qr),
                       ValueOf(qi), omega, s0);
  if constexpr (!std::is_arithmetic_v<T>) {
    ExpandTangents<kOrder>(axx, axy, axv, axw, ayy, ayv, bx, by, kappa, qr, qi, omega, s0);
  }
}

// The recurrences of ExpandPacked differentiated: with d the tangent of one direction,
//   d|r|^2_n = 2 sum_j r_j . dr_{n-j},  q_0 dq_n = d|r|^2_n / 2 - sum_{j>=1} q_j dq_{n-j},
//   q_0 du_n = dr_n - sum_{j>=1} du_{n-j} q_j - sum_j u_{n-j} dq_j,
// and the field's coefficients with the parameters' tangents (dA z + A dz + ...).
template <typename T>
template <int kOrder>
void TaylorFlow<T>::ExpandTangents(const T& axx, const T& axy, const T& axv, const T& axw,
                                   const T& ayy, const T& ayv, const T& bx, const T& by,
                                   const T& kappa, const T& qr, const T& qi, double omega,
                                   const StateT<T>& s0) {
#if defined(__GNUC__)
  const int order = kOrder > 0 ? kOrder : order_;
  const double inv_q0 = 1.0 / qv_[0];
  const double a_xx = ValueOf(axx), a_xy = ValueOf(axy), a_xv = ValueOf(axv);
  const double a_xw = ValueOf(axw), a_yy = ValueOf(ayy), a_yv = ValueOf(ayv);
  const double kap = ValueOf(kappa);
  double dq[kMaxOrder + 1][kN];
  V2 du[kMaxOrder + 1][kN];
  V2 dqu[kN];  // the unbalance's tangent (real, imaginary) at order n
  for (int k = 0; k < kN; ++k) {
    dpos_[0][k] = V2{s0.x.v[k], s0.y.v[k]};
    dvel_[0][k] = V2{s0.vx.v[k], s0.vy.v[k]};
    dqu[k] = V2{qr.v[k], qi.v[k]};
  }
#pragma GCC unroll 24
  for (int n = 0; n < order; ++n) {
    const V2 p = pos_[n], v = vel_[n], u = unit_[n];
    const double inv = kInverse[n + 1];
    for (int k = 0; k < kN; ++k) {
      V2 acc = pos_[0] * dpos_[n][k];
      for (int j = 1; j <= n; ++j) acc += pos_[j] * dpos_[n - j][k];
      double dqn = acc[0] + acc[1];  // half of d|r|^2_n
      for (int j = 1; j <= n; ++j) dqn -= qv_[j] * dq[n - j][k];
      dqn *= inv_q0;
      dq[n][k] = dqn;
      V2 acc_u = dpos_[n][k];
      for (int j = 1; j <= n; ++j) acc_u -= du[n - j][k] * qv_[j] + unit_[n - j] * dq[j][k];
      acc_u -= unit_[n] * dq[0][k];
      const V2 dun = acc_u * inv_q0;
      du[n][k] = dun;
      const V2 dp = dpos_[n][k], dv = dvel_[n][k];
      double fx = axx.v[k] * p[0] + axy.v[k] * p[1] + axv.v[k] * v[0] + axw.v[k] * v[1] +
                  a_xx * dp[0] + a_xy * dp[1] + a_xv * dv[0] + a_xw * dv[1] +
                  kappa.v[k] * u[0] + kap * dun[0] + dqu[k][0];
      double fy = ayy.v[k] * p[1] + ayv.v[k] * v[1] + a_yy * dp[1] + a_yv * dv[1] +
                  kappa.v[k] * u[1] + kap * dun[1] + dqu[k][1];
      if (n == 0) {
        fx += bx.v[k];
        fy += by.v[k];
      }
      dpos_[n + 1][k] = dv * inv;
      dvel_[n + 1][k] = V2{fx, fy} * inv;
      // (i omega)/(n + 1) times the unbalance's tangent, as for its value.
      dqu[k] = V2{-dqu[k][1], dqu[k][0]} * (omega * inv);
    }
  }
#endif
}

template <typename T>
double TaylorFlow<T>::StepFor(double rtol, double atol_position, double atol_velocity) const {
  auto V = [this](int i, int n) { return std::abs(Coef(i, n)); };
  const double pos = atol_position + rtol * std::max(V(0, 0), V(1, 0));
  const double vel = atol_velocity + rtol * std::max(V(2, 0), V(3, 0));
  double log_h = HUGE_VAL;  // min over the last two orders of (1 / a_n)^(1/n), by one exp
  for (int n = order_ - 1; n <= order_; ++n) {
    const double a = std::max(std::max(V(0, n), V(1, n)) / pos,
                              std::max(V(2, n), V(3, n)) / vel);
    if (a > 0) log_h = std::min(log_h, -std::log(a) / n);
  }
  return log_h == HUGE_VAL ? HUGE_VAL : std::exp(log_h);
}

template <typename T>
double TaylorFlow<T>::Coef(int i, int n) const {
#if defined(__GNUC__)
  if (packed_) return i < 2 ? pos_[n][i] : vel_[n][i - 2];
#endif
  return ValueOf(c_[i][n]);
}

template <typename T>
double TaylorFlow<T>::SqCoef(int n) const {
#if defined(__GNUC__)
  if constexpr (kJetTangents) {
    if (packed_) return sqv_[n];
  }
#endif
  return ValueOf(s_[n]);
}

template <typename T>
StateT<T> TaylorFlow<T>::At(double tau, StateT<T>* rate) const {
#if defined(__GNUC__)
  if constexpr (kJetTangents) {
    if (packed_) {
      // The values as the double path's (the same operations), then each direction's tangent.
      V2 p = pos_[order_], v = vel_[order_];
      for (int n = order_ - 1; n >= 0; --n) {
        p = p * tau + pos_[n];
        v = v * tau + vel_[n];
      }
      StateT<T> z;
      z.x.a = p[0], z.y.a = p[1], z.vx.a = v[0], z.vy.a = v[1];
      for (int k = 0; k < kN; ++k) {
        V2 dp = dpos_[order_][k], dv = dvel_[order_][k];
        for (int n = order_ - 1; n >= 0; --n) {
          dp = dp * tau + dpos_[n][k];
          dv = dv * tau + dvel_[n][k];
        }
        z.x.v[k] = dp[0], z.y.v[k] = dp[1], z.vx.v[k] = dv[0], z.vy.v[k] = dv[1];
      }
      if (rate) {
        V2 rp = pos_[order_] * double(order_), rv = vel_[order_] * double(order_);
        for (int n = order_ - 1; n >= 1; --n) {
          rp = rp * tau + pos_[n] * double(n);
          rv = rv * tau + vel_[n] * double(n);
        }
        StateT<T>& r = *rate;
        r = StateT<T>{};
        r.x.a = rp[0], r.y.a = rp[1], r.vx.a = rv[0], r.vy.a = rv[1];
        for (int k = 0; k < kN; ++k) {
          V2 dp = dpos_[order_][k] * double(order_), dv = dvel_[order_][k] * double(order_);
          for (int n = order_ - 1; n >= 1; --n) {
            dp = dp * tau + dpos_[n][k] * double(n);
            dv = dv * tau + dvel_[n][k] * double(n);
          }
          r.x.v[k] = dp[0], r.y.v[k] = dp[1], r.vx.v[k] = dv[0], r.vy.v[k] = dv[1];
        }
      }
      return z;
    }
  }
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
#if defined(__GNUC__)
  if (packed_ && k == 1) {
    // One component (the contact's y, the slip's x'): its coefficients in place, every second
    // double of pos_ or vel_; the same sums as below.
    const int i = nz[0];
    const double* c = reinterpret_cast<const double*>(i < 2 ? pos_ : vel_) + (i & 1);
    const double ai = a[i];
    double bound = 0.0;
    for (int n = order_; n >= 1; --n) bound = (bound + std::abs(0.0 + ai * c[2 * n])) * h;
    return a0 + (0.0 + ai * c[0]) + bound;
  }
#endif
  auto g = [&](int n) {
    double v = 0.0;
    for (int i = 0; i < k; ++i) v += a[nz[i]] * Coef(nz[i], n);
    return v;
  };
  double bound = 0.0;
  for (int n = order_; n >= 1; --n) bound = (bound + std::abs(g(n))) * h;
  return a0 + g(0) + bound;
}

template <typename T>
double TaylorFlow<T>::ClearanceUpperBound(double db, double h) const {
  double bound = 0.0;
  for (int n = order_; n >= 1; --n) bound = (bound + std::abs(SqCoef(n))) * h;
  return db * db - SqCoef(0) + bound;
}

template <typename T>
void TaylorFlow<T>::PositionAt(double tau, T* x, T* y) const {
#if defined(__GNUC__)
  if constexpr (kJetTangents) {
    if (packed_) {
      V2 p = pos_[order_];
      for (int n = order_ - 1; n >= 0; --n) p = p * tau + pos_[n];
      x->a = p[0];
      y->a = p[1];
      for (int k = 0; k < kN; ++k) {
        V2 dp = dpos_[order_][k];
        for (int n = order_ - 1; n >= 0; --n) dp = dp * tau + dpos_[n][k];
        x->v[k] = dp[0];
        y->v[k] = dp[1];
      }
      return;
    }
  }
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
void TaylorFlow<T>::PositionsAt(const double* tau, int n, T* x, T* y) const {
  int i = 0;
#if defined(__GNUC__)
  if constexpr (std::is_same_v<T, double>) {
    for (; i + 4 <= n; i += 4) {
      const double t0 = tau[i], t1 = tau[i + 1], t2 = tau[i + 2], t3 = tau[i + 3];
      V2 p0 = pos_[order_], p1 = p0, p2 = p0, p3 = p0;
      for (int k = order_ - 1; k >= 0; --k) {
        const V2 c = pos_[k];
        p0 = p0 * t0 + c;
        p1 = p1 * t1 + c;
        p2 = p2 * t2 + c;
        p3 = p3 * t3 + c;
      }
      x[i] = p0[0], y[i] = p0[1];
      x[i + 1] = p1[0], y[i + 1] = p1[1];
      x[i + 2] = p2[0], y[i + 2] = p2[1];
      x[i + 3] = p3[0], y[i + 3] = p3[1];
    }
  }
#endif
  for (; i < n; ++i) PositionAt(tau[i], &x[i], &y[i]);
}

template <typename T>
State TaylorFlow<T>::ValueAt(double tau) const {
  if constexpr (std::is_same_v<T, double>) {
    return At(tau);
  } else {
#if defined(__GNUC__)
    if (packed_) {
      V2 p = pos_[order_], v = vel_[order_];
      for (int n = order_ - 1; n >= 0; --n) {
        p = p * tau + pos_[n];
        v = v * tau + vel_[n];
      }
      return State{p[0], p[1], v[0], v[1]};
    }
#endif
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
