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

}  // namespace rubid
