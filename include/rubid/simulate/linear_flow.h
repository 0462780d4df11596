// Exact flow of a mode whose dynamics are linear at constant speed — the free flight of every
// law, the piecewise-linear contact (Eq. 3) and the inside of the bearing dead band:
//   z' = A z + b0 + Re(F e^{i (theta + beta)}),  theta = theta0 + omega tau,
// solved in closed form: the particular solution z_c + Re(Z e^{i(theta+beta)}) plus the
// homogeneous part V e^{Lambda tau} V^-1 z_h(0). Only the switching times remain to be found.
#pragma once

#include <Eigen/Dense>
#include <complex>

#include "rubid/model/model.h"
#include "rubid/simulate/state.h"

namespace rubid {

class LinearFlow {
 public:
  // Prepares the flow of a mode. Returns false when the mode is not linear (outside a non-zero
  // dead band, Hunt-Crossley contact, stuck on the stop) or its eigenvectors are ill-conditioned;
  // the caller then integrates numerically.
  bool Build(const Model& p, const Mode& mode);
  // The forcing frequency, rad/s: recomputes the harmonic particular solution.
  void SetSpeed(double omega);
  // Longest step that still resolves the mode's fastest oscillation for event detection, s.
  double max_step() const { return max_step_; }

  // Starts a segment at state s0 and shaft angle theta0; At(tau) is the exact state tau later.
  void Start(const State& s0, double theta0);
  State At(double tau) const;
  // The same for increasing sample times at a steady spacing: advances the last sample by the
  // cached e^{lambda d} instead of calling exp again (rounding drift ~1e-16 per sample).
  State Sample(double tau) const;

  // Whether the flow's matrix A (m, c, k and, in contact, Kc, mu) is constant in the model's
  // scalar: only then can a state carrying derivatives (ceres::Jet) propagate in closed form.
  template <typename T>
  static bool MatrixIsConstant(const ModelT<T>& p, const Mode& mode);
  // The exact state tau after (s0, theta0), in the model's scalar: the homogeneous part by the
  // double matrix Phi(tau) = Re(V e^{Lambda tau} V^-1), the particular part with e, beta, d (and
  // Kc, mu only as constants) carrying their derivatives. Needs MatrixIsConstant(p, mode).
  template <typename T>
  StateT<T> AtT(const ModelT<T>& p, const StateT<T>& s0, double theta0, double tau) const;

 private:
  void ExpLambda(double tau, Eigen::Vector4cd* e) const;  // e^{lambda_i tau}
  Eigen::Vector4d Homogeneous(const Eigen::Vector4cd& e) const;  // Re(V e), pairs counted once
  bool conj_with_prev_[4] = {false, false, false, false};
  Eigen::Matrix4d A_;
  Eigen::Vector4d zc_;        // constant particular solution -A^-1 b0
  Eigen::Vector4cd F_;        // complex forcing amplitude, per unit e^{i(theta+beta)}
  Eigen::Vector4cd Z_;        // harmonic particular solution (i omega - A)^-1 F
  Eigen::Matrix4cd V_, Vinv_;
  Eigen::Matrix4d Vre_, Vim_;  // V's real and imaginary parts
  Eigen::Vector4cd lambda_;
  Eigen::Vector4cd c_;        // V^-1 z_h(0) of the current segment
  template <typename T>
  Eigen::Matrix<T, 4, 1> ParticularT(const ModelT<T>& p, double theta) const;
  Eigen::Matrix4d Phi(double tau) const;
  Mode mode_;
  Eigen::Vector4cd Zu_;       // Z_ per unit eccentricity
  Eigen::Matrix4d Ainv_neg_;  // -A^-1 (zero when A is singular: then b0 = 0)
  double beta_ = 0, omega_ = 0, theta0_ = 0, max_step_ = 0;
  std::complex<double> rot0_;  // e^{i(theta0 + beta)} of the current segment
  // At()'s last tau and its e^{lambda tau}, e^{i omega tau}: a closed-form step of the usual
  // length (1/8 revolution) then costs no exp or sincos.
  mutable double at_tau_ = -1;
  mutable Eigen::Vector4cd at_e_;
  mutable std::complex<double> at_rot_;
  // Sample()'s state: the last sample time, spacing, e^{lambda tau} c and rotation.
  mutable double last_tau_ = -1, last_delta_ = 0;
  mutable Eigen::Vector4cd last_e_, step_e_;
  mutable std::complex<double> last_rot_, step_rot_;
};

template <typename T>
bool LinearFlow::MatrixIsConstant(const ModelT<T>& p, const Mode& mode) {
  if constexpr (std::is_arithmetic_v<T>) {
    return true;
  } else {
    auto fixed = [](const T& v) { return v.v.isZero(); };
    const bool contact = p.law == ContactLaw::kPiecewiseLinear && mode.contact;
    return fixed(p.m) && fixed(p.c) && (p.db > 0.0 || fixed(p.k)) &&
           (!contact || (fixed(p.Kc) && fixed(p.mu)));
  }
}

template <typename T>
Eigen::Matrix<T, 4, 1> LinearFlow::ParticularT(const ModelT<T>& p, double theta) const {
  using std::cos;
  using std::sin;
  // Eq. (3)'s constant load b0 (contact) through -A^-1, and the unbalance e Re(Zu e^{i(th+b)}).
  Eigen::Matrix<T, 4, 1> b0 = Eigen::Matrix<T, 4, 1>::Constant(T(0.0));
  if (p.law == ContactLaw::kPiecewiseLinear && mode_.contact) {
    b0(3) = p.Kc * p.d / p.m;
    b0(2) = p.mu * double(mode_.slip_sign) * p.Kc * p.d / p.m;
  }
  Eigen::Matrix<T, 4, 1> z = Ainv_neg_.cast<T>() * b0;
  const T c = cos(theta + p.beta), s = sin(theta + p.beta);
  for (int i = 0; i < 4; ++i) z(i) += p.e * (Zu_(i).real() * c - Zu_(i).imag() * s);
  return z;
}

template <typename T>
StateT<T> LinearFlow::AtT(const ModelT<T>& p, const StateT<T>& s0, double theta0,
                          double tau) const {
  const Eigen::Matrix<T, 4, 1> z0(s0.x, s0.y, s0.vx, s0.vy);
  const Eigen::Matrix<T, 4, 1> z = Phi(tau).cast<T>() * (z0 - ParticularT(p, theta0)) +
                                   ParticularT(p, theta0 + omega_ * tau);
  return StateT<T>{z(0), z(1), z(2), z(3)};
}

}  // namespace rubid
