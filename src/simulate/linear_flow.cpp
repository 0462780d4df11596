#include "rubid/simulate/linear_flow.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace rubid {

bool LinearFlow::Build(const Model& p, const Mode& mode) {
  const bool shaft = !(p.db > 0) || !mode.outside_deadband;
  if (!shaft) return false;  // F = k (1 - db/|r|) r is not linear
  if (p.law == ContactLaw::kRebound && mode.stuck) return false;
  if (p.law == ContactLaw::kHuntCrossley && mode.contact && !mode.hc_separated) return false;
  const double k = p.db > 0 ? 0.0 : p.k;  // inside the dead band the shaft carries nothing
  A_.setZero();
  Eigen::Vector4d b0 = Eigen::Vector4d::Zero();
  A_(0, 2) = A_(1, 3) = 1.0;
  A_(2, 0) = A_(3, 1) = -k / p.m;
  A_(2, 2) = A_(3, 3) = -p.c / p.m;
  if (p.law == ContactLaw::kPiecewiseLinear && mode.contact) {
    // Eq. (3): N = Kc (y - d); friction -mu N slip_sign in x.
    A_(3, 1) -= p.Kc / p.m;
    b0(3) += p.Kc * p.d / p.m;
    A_(2, 1) -= p.mu * mode.slip_sign * p.Kc / p.m;
    b0(2) += p.mu * mode.slip_sign * p.Kc * p.d / p.m;
  }
  // Unbalance m e w^2 (cos phi, sin phi) = Re(m e w^2 (1, -i) e^{i phi}); w^2 applied in SetSpeed.
  F_ << 0.0, 0.0, std::complex<double>(p.e, 0.0), std::complex<double>(0.0, -p.e);
  beta_ = p.beta;
  mode_ = mode;
  Eigen::FullPivLU<Eigen::Matrix4d> lu(A_);
  Ainv_neg_.setZero();
  if (lu.isInvertible()) {
    Ainv_neg_ = -lu.inverse();
    zc_ = -lu.solve(b0);
  } else if (b0.isZero()) {
    zc_.setZero();  // inside the dead band: no spring, no constant load
  } else {
    return false;
  }
  Eigen::EigenSolver<Eigen::Matrix4d> es(A_);
  if (es.info() != Eigen::Success) return false;
  V_ = es.eigenvectors();
  lambda_ = es.eigenvalues();
  for (int i = 0; i < 4; ++i) {
    conj_with_prev_[i] = i > 0 && !conj_with_prev_[i - 1] && lambda_(i).imag() != 0 &&
                         lambda_(i) == std::conj(lambda_(i - 1));
    // The conjugate eigenvalue's eigenvector is the conjugate one, exactly: then V^-1 z is a
    // conjugate pair for a real z too, and Homogeneous() needs one of the pair's terms.
    if (conj_with_prev_[i]) V_.col(i) = V_.col(i - 1).conjugate();
  }
  Vre_ = V_.real();
  Vim_ = V_.imag();
  Eigen::FullPivLU<Eigen::Matrix4cd> vlu(V_);
  if (!vlu.isInvertible()) return false;
  Vinv_ = vlu.inverse();
  const double cond = V_.cwiseAbs().rowwise().sum().maxCoeff() *
                      Vinv_.cwiseAbs().rowwise().sum().maxCoeff();
  if (!(cond < 1e8)) return false;
  double fastest = 0;
  for (int i = 0; i < 4; ++i) fastest = std::max(fastest, std::abs(lambda_(i)));
  max_step_ = fastest > 0 ? 2.0 * 3.14159265358979323846 / fastest / 8.0 : HUGE_VAL;
  return true;
}

void LinearFlow::SetSpeed(double omega) {
  omega_ = omega;
  at_tau_ = -1;
  last_delta_ = 0;
  const Eigen::Matrix4cd M =
      std::complex<double>(0.0, omega) * Eigen::Matrix4cd::Identity() - A_.cast<std::complex<double>>();
  const auto lu = M.fullPivLu();
  Z_ = lu.solve(F_ * (omega * omega));
  Zu_ = lu.solve(Eigen::Vector4cd(0.0, 0.0, 1.0, std::complex<double>(0.0, -1.0)) *
                 (omega * omega));
}

Eigen::Matrix4d LinearFlow::Phi(double tau) const {
  Eigen::Vector4cd e;
  ExpLambda(tau, &e);
  return (V_ * e.asDiagonal() * Vinv_).real();
}

void LinearFlow::Start(const State& s0, double theta0) {
  theta0_ = theta0;
  last_tau_ = -1;
  const Eigen::Vector4d z0(s0.x, s0.y, s0.vx, s0.vy);
  rot0_ = std::polar(1.0, theta0 + beta_);
  c_ = Vinv_ * (z0 - zc_ - (Z_ * rot0_).real()).cast<std::complex<double>>();
}

void LinearFlow::ExpLambda(double tau, Eigen::Vector4cd* e) const {
  // Eigenvalues of a real matrix come in conjugate pairs: one exp serves both.
  for (int i = 0; i < 4; ++i) {
    if (i > 0 && conj_with_prev_[i]) {
      (*e)(i) = std::conj((*e)(i - 1));
    } else {
      (*e)(i) = std::exp(lambda_(i) * tau);
    }
  }
}

Eigen::Vector4d LinearFlow::Homogeneous(const Eigen::Vector4cd& e) const {
  // Re(V_i e_i) = Re V_i Re e_i - Im V_i Im e_i, in real arithmetic (the sample loop's hot spot).
  Eigen::Vector4d z = Eigen::Vector4d::Zero();
  for (int i = 0; i < 4; ++i) {
    if (conj_with_prev_[i]) continue;  // the conjugate of the previous term
    const double w = i < 3 && conj_with_prev_[i + 1] ? 2.0 : 1.0;
    z += (w * e(i).real()) * Vre_.col(i) - (w * e(i).imag()) * Vim_.col(i);
  }
  return z;
}

State LinearFlow::At(double tau) const {
  if (tau != at_tau_) {
    ExpLambda(tau, &at_e_);
    at_rot_ = std::polar(1.0, omega_ * tau);
    at_tau_ = tau;
  }
  const Eigen::Vector4cd e = at_e_.cwiseProduct(c_);
  const std::complex<double> rot = rot0_ * at_rot_;
  const Eigen::Vector4d z = zc_ + (Z_ * rot).real() + Homogeneous(e);
  return State{z(0), z(1), z(2), z(3)};
}

State LinearFlow::Sample(double tau) const {
  const double delta = tau - last_tau_;
  // Sample times carry rounding of ~1e-15 s (absolute times of seconds): spacings within 1e-14 s
  // of the last one count as equal; the phase error that admits is below 1e-10 even in contact.
  if (!(last_tau_ >= 0 && delta > 1e-9 && std::abs(delta - last_delta_) <= 1e-14)) {
    // Remember this spacing for the next sample; it outlives Start() (the next segment's
    // samples have the same spacing), only SetSpeed() forgets it.
    if (last_tau_ >= 0 && delta > 1e-9) {
      ExpLambda(delta, &step_e_);
      step_rot_ = std::polar(1.0, omega_ * delta);
      last_delta_ = delta;
    }
    ExpLambda(tau, &last_e_);
    last_e_ = last_e_.cwiseProduct(c_);
    last_rot_ = rot0_ * std::polar(1.0, omega_ * tau);
  } else {
    last_e_ = last_e_.cwiseProduct(step_e_);
    last_rot_ *= step_rot_;
  }
  last_tau_ = tau;
  const Eigen::Vector4d z = zc_ + (Z_ * last_rot_).real() + Homogeneous(last_e_);
  return State{z(0), z(1), z(2), z(3)};
}

}  // namespace rubid
