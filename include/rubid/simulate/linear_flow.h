// Exact flow of a mode whose dynamics are linear at constant speed — the free flight of every
// law, the piecewise-linear (Eq. 3) and Kelvin-Voigt contacts and the inside of the bearing
// dead band (without a static load there):
//   z' = A z + b0 + Re(F e^{i (theta + beta)}),  theta = theta0 + omega tau,
// solved in closed form: the particular solution z_c + Re(Z e^{i(theta+beta)}) plus the
// homogeneous part V e^{Lambda tau} V^-1 z_h(0). Only the switching times remain to be found.
#pragma once

#include <Eigen/Dense>
#include <complex>

#include "rubid/model/model.h"
#include "rubid/model/state.h"

namespace rubid {

class LinearFlow {
 public:
  // Prepares the flow of a mode. Returns false when the mode is not linear (outside a non-zero
  // dead band, Hunt-Crossley contact, stuck on the stop), has no bounded particular solution (a
  // static load inside the dead band) or its eigenvectors are ill-conditioned;
  // the caller then integrates numerically.
  bool Build(const Model& p, const Mode& mode);
  // The forcing frequency, rad/s: recomputes the harmonic particular solution.
  void SetSpeed(double omega);
  // Longest step that still resolves the mode's fastest oscillation for event detection, s.
  double max_step() const { return max_step_; }

  // Starts a segment at state s0 and shaft angle theta0; At(tau) is the exact state tau later.
  void Start(const State& s0, double theta0);
  State At(double tau) const;
  // At(tau) and the state's time derivative there, A z + b0 + Re(F w^2 e^{i(theta+beta)}),
  // from the same rotation (no sincos: what Derivative() costs at every step end).
  State AtWithRate(double tau, State* rate) const;
  // Moves the segment's start tau later, onto At(tau) exactly (the modal amplitudes times
  // e^{lambda tau}, the rotation by omega tau): the next step continues without Start()'s V^-1 z
  // and sincos, and its At(0) is the last step's At(tau) bit for bit.
  void Continue(double tau);
  // The same for increasing sample times at a steady spacing: advances the last sample by the
  // cached e^{lambda d} instead of calling exp again (rounding drift ~1e-16 per sample).
  State Sample(double tau) const;
  // Sample(t[j] - t0) for j < n, bit for bit, handed to out(j, z) with z = (x, y, vx, vy); with
  // kRows = 2 only x and y are computed (a record needs no more). The recurrence stays in
  // registers between anchors: a step's samples in one call (per-sample calls cost 3x).
  template <int kRows, typename Out>
  void SampleRun(const double* t, int n, double t0, Out&& out) const;

  // How long the affine function g(tau) = a.z(tau) + a0 of the current segment provably stays
  // below -margin: the longest multiple of `chunk` (or tau_max) such that on every chunk an upper
  // bound of g is. The bound is the sum of each modal term's maximum over the chunk (a damped
  // sinusoid: its extreme phase if the chunk reaches it, else an end, times the decay's extreme),
  // so a crossing and return inside a chunk cannot hide; past the point where the constant, the
  // forcing's amplitude and the decaying terms' amplitudes sum below -margin, g stays there for
  // good. 0 if the first chunk is not proven.
  double ProvenBelow(const Eigen::Vector4d& a, double a0, double margin, double chunk,
                     double tau_max) const;

  // Whether the flow's matrix A (m, c, k and, in contact, Kc, mu, Cc) is constant in the model's
  // scalar: only then can a state carrying derivatives (ceres::Jet) propagate in closed form.
  template <typename T>
  static bool MatrixIsConstant(const ModelT<T>& p, const Mode& mode);
  // The exact state tau after (s0, theta0), in the model's scalar: the homogeneous part by the
  // double matrix Phi(tau) = Re(V e^{Lambda tau} V^-1), the particular part with e, beta, d (and
  // Kc, mu only as constants) carrying their derivatives. Needs MatrixIsConstant(p, mode).
  template <typename T>
  StateT<T> AtT(const ModelT<T>& p, const StateT<T>& s0, double theta0, double tau) const;

 private:
  // Complex product without the NaN recovery of operator* (the same rounding otherwise).
  static std::complex<double> Mul(std::complex<double> a, std::complex<double> b) {
    return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
  }
  void ExpLambda(double tau, Eigen::Vector4cd* e) const;  // e^{lambda_i tau}
  // e^{lambda_i tau} and e^{i omega tau} for one tau, and the state they give from c_, rot0_.
  struct Factors {
    double tau = -1;
    Eigen::Vector4cd e;
    std::complex<double> rot;
  };
  const Factors& StepFactors(double tau) const;  // from a two-entry cache (step lengths)
  State Evaluate(const Factors& f, State* rate) const;
  // zc + Re(Z rot) + Re(V e), from the modal terms p_k = e_{terms_[k]} (pairs counted once).
  State Combine(const std::complex<double>* p, std::complex<double> rot) const;
  bool conj_with_prev_[4] = {false, false, false, false};
  Eigen::Matrix4d A_;
  Eigen::Vector4d zc_;        // constant particular solution -A^-1 b0
  Eigen::Vector4cd F_;        // complex forcing amplitude, per unit e^{i(theta+beta)} and w^2
  Eigen::Vector4cd Fw_;       // F_ w^2
  Eigen::Vector4d b0_;        // constant load (contact)
  Eigen::Vector4cd Z_;        // harmonic particular solution (i omega - A)^-1 F
  Eigen::Matrix4cd V_, Vinv_;
  // The non-conjugate columns of V (terms_), each pair's counted twice, and zc, Z: Re(V e) and
  // the particular part from these alone, as plain arrays.
  int terms_[4] = {0, 1, 2, 3}, n_terms_ = 0;
  double wre_[4][4] = {}, wim_[4][4] = {};
  double zc_a_[4] = {}, zre_a_[4] = {}, zim_a_[4] = {};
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
  // At()'s last factors (the event search's), and those of the last two step lengths
  // (AtWithRate, Continue): a closed-form step of the usual length costs no exp or sincos.
  mutable Factors at_, step_f_[2];
  mutable int step_next_ = 0;
  // Sample() starts its recurrence afresh every kSampleAnchor samples, so its rounding cannot drift.
  static constexpr int kSampleAnchor = 128;
  // Sample()'s state: the last sample time, spacing, e^{lambda tau} c and rotation.
  mutable bool have_sample_ = false;
  mutable int since_anchor_ = 0;
  mutable double last_tau_ = -1, last_delta_ = 0;
  mutable std::complex<double> last_e_[4], step_e_[4];  // per term (terms_)
  mutable std::complex<double> last_rot_, step_rot_;
  // ProvenBelow()'s modal terms (eigenvalues merged, from Build), the projections of its last
  // functional and the factors over its last chunk: a closed-form step asks again with the same.
  int pb_n_ = 0;
  std::complex<double> pb_lam_[4];
  int pb_index_[4][4];  // the eigenvalues merged into each term (-1 ends)
  struct Projection {
    Eigen::Vector4d a = Eigen::Vector4d::Constant(NAN);
    std::complex<double> P, u[4];  // a.Z; a.V_i (pairs twice)
  };
  mutable Projection pb_proj_[2];
  mutable int pb_next_ = 0;
  mutable double pb_chunk_ = -1, pb_decay_[4], pb_inv_decay_[4];
  mutable std::complex<double> pb_eP_, pb_e_[4];
  mutable bool pb_short_ = false, pb_decaying_ = true;
};

template <int kRows, typename Out>
void LinearFlow::SampleRun(const double* t, int n, double t0, Out&& out) const {
  static_assert(kRows == 2 || kRows == 4, "x, y or the whole state");
  int j = 0;
  while (j < n) {
    {
      const State z0 = Sample(t[j] - t0);  // anchors, or a new spacing
      const double z[4] = {z0.x, z0.y, z0.vx, z0.vy};
      out(j, z);
      ++j;
    }
    if (n_terms_ != 2) continue;
    // Sample()'s usual case and Combine() for two conjugate pairs, the same operations in the
    // same order, on locals (members and out would otherwise be reloaded per sample: aliasing).
    std::complex<double> e0 = last_e_[0], e1 = last_e_[1], rot = last_rot_;
    const std::complex<double> s0 = step_e_[0], s1 = step_e_[1], sr = step_rot_;
    const double spacing = last_delta_;
    double last = last_tau_;
    int since = since_anchor_;
    double zc[4], zre[4], zim[4], w0r[4], w0i[4], w1r[4], w1i[4];
    for (int r = 0; r < 4; ++r) {
      zc[r] = zc_a_[r];
      zre[r] = zre_a_[r];
      zim[r] = zim_a_[r];
      w0r[r] = wre_[0][r];
      w0i[r] = wim_[0][r];
      w1r[r] = wre_[1][r];
      w1i[r] = wim_[1][r];
    }
#if defined(__GNUC__)
    typedef double V2 __attribute__((vector_size(16)));
    V2 pzc[2], pzre[2], pzim[2], pw0r[2], pw0i[2], pw1r[2], pw1i[2];
    for (int h = 0; h < 2; ++h) {
      pzc[h] = V2{zc[2 * h], zc[2 * h + 1]};
      pzre[h] = V2{zre[2 * h], zre[2 * h + 1]};
      pzim[h] = V2{zim[2 * h], zim[2 * h + 1]};
      pw0r[h] = V2{w0r[2 * h], w0r[2 * h + 1]};
      pw0i[h] = V2{w0i[2 * h], w0i[2 * h + 1]};
      pw1r[h] = V2{w1r[2 * h], w1r[2 * h + 1]};
      pw1i[h] = V2{w1i[2 * h], w1i[2 * h + 1]};
    }
#endif
    for (; j < n && since < kSampleAnchor; ++j) {
      const double tau = t[j] - t0;
      const double delta = tau - last;
      if (!(delta > 1e-9 && std::abs(delta - spacing) <= 1e-14)) break;
      e0 = Mul(e0, s0);
      e1 = Mul(e1, s1);
      rot = Mul(rot, sr);
      ++since;
      last = tau;
      double z[4] = {0, 0, 0, 0};
#if defined(__GNUC__)
      // Two rows a packed operation (x with y, vx with vy): each lane the scalar operations
      // below, in their order, so the same numbers; half the instructions of the scalar code.
      for (int h = 0; h < kRows / 2; ++h) {
        V2 v = pzc[h] + (pzre[h] * rot.real() - pzim[h] * rot.imag());
        v += e0.real() * pw0r[h] - e0.imag() * pw0i[h];
        v += e1.real() * pw1r[h] - e1.imag() * pw1i[h];
        z[2 * h] = v[0];
        z[2 * h + 1] = v[1];
      }
#else
      for (int r = 0; r < kRows; ++r) {
        z[r] = zc[r] + (zre[r] * rot.real() - zim[r] * rot.imag());
        z[r] += e0.real() * w0r[r] - e0.imag() * w0i[r];
        z[r] += e1.real() * w1r[r] - e1.imag() * w1i[r];
      }
#endif
      out(j, z);
    }
    last_e_[0] = e0;
    last_e_[1] = e1;
    last_rot_ = rot;
    last_tau_ = last;
    since_anchor_ = since;
  }
}

template <typename T>
bool LinearFlow::MatrixIsConstant(const ModelT<T>& p, const Mode& mode) {
  if constexpr (std::is_arithmetic_v<T>) {
    return true;
  } else {
    auto fixed = [](const T& v) { return v.v.isZero(); };
    const bool contact = p.law == ContactLaw::kPiecewiseLinear && mode.contact;
    const bool kv = p.law == ContactLaw::kKelvinVoigt && mode.contact && !mode.separated;
    return fixed(p.m) && fixed(p.c) && (p.db > 0.0 || fixed(p.k)) &&
           (!contact || (fixed(p.Kc) && fixed(p.mu))) &&
           (!kv || (fixed(p.Kc) && fixed(p.Cc) && fixed(p.mu))) &&
           // A static load inside the dead band has no bounded particular solution (Build
           // refuses W != 0 there); a W = 0 carrying a derivative must not pass either.
           !(p.db > 0.0 && !mode.outside_deadband && HasStaticLoad(p));
  }
}

template <typename T>
Eigen::Matrix<T, 4, 1> LinearFlow::ParticularT(const ModelT<T>& p, double theta) const {
  using std::cos;
  using std::sin;
  // Eq. (3)'s constant load b0 (contact) through -A^-1, and the unbalance e Re(Zu e^{i(th+b)}).
  Eigen::Matrix<T, 4, 1> b0 = Eigen::Matrix<T, 4, 1>::Constant(T(0.0));
  if ((p.law == ContactLaw::kPiecewiseLinear && mode_.contact) ||
      (p.law == ContactLaw::kKelvinVoigt && mode_.contact && !mode_.separated)) {
    b0(3) = p.Kc * p.d / p.m;
    b0(2) = p.mu * double(mode_.slip_sign) * p.Kc * p.d / p.m;
  }
  if (HasStaticLoad(p)) {  // the static load W (A is invertible: MatrixIsConstant)
    b0(2) += p.W * cos(p.W_angle) / p.m;
    b0(3) += p.W * sin(p.W_angle) / p.m;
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
