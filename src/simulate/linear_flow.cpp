#include "rubid/simulate/linear_flow.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace rubid {

bool LinearFlow::Build(const Model& p, const Mode& mode) {
  const bool shaft = !(p.db > 0) || !mode.outside_deadband;
  if (!shaft) return false;  // F = k (1 - db/|r|) r is not linear
  if (p.law == ContactLaw::kRebound && mode.stuck) return false;
  if (p.law == ContactLaw::kHuntCrossley && mode.contact && !mode.separated) return false;
  const double k = p.db > 0 ? 0.0 : p.k;  // inside the dead band the shaft carries nothing
  A_.setZero();
  Eigen::Vector4d& b0 = b0_;
  b0.setZero();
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
  if (p.law == ContactLaw::kKelvinVoigt && mode.contact && !mode.separated) {
    // N = Kc (y - d) + Cc y' (linear while it pushes); friction -mu N slip_sign in x.
    const double fr = p.mu * mode.slip_sign;
    A_(3, 1) -= p.Kc / p.m;
    A_(3, 3) -= p.Cc / p.m;
    b0(3) += p.Kc * p.d / p.m;
    A_(2, 1) -= fr * p.Kc / p.m;
    A_(2, 3) -= fr * p.Cc / p.m;
    b0(2) += fr * p.Kc * p.d / p.m;
  }
  if (HasStaticLoad(p)) {
    // The static load: a constant particular solution W/k with the shaft spring; inside the
    // dead band (A singular) no bounded one, so Build fails below and the mode is numerical.
    b0(2) += p.W * std::cos(p.W_angle) / p.m;
    b0(3) += p.W * std::sin(p.W_angle) / p.m;
  }
  // Unbalance m e w^2 (cos phi, sin phi) = Re(m e w^2 (1, -i) e^{i phi}); w^2 applied in SetSpeed.
  F_ << 0.0, 0.0, std::complex<double>(p.e, 0.0), std::complex<double>(0.0, -p.e);
  beta_ = p.beta;
  mode_ = mode;
  for (Projection& pr : pb_proj_) pr.a.setConstant(NAN);
  pb_chunk_ = -1;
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
  n_terms_ = 0;
  for (int i = 0; i < 4; ++i) {
    if (conj_with_prev_[i]) continue;
    const double w = i < 3 && conj_with_prev_[i + 1] ? 2.0 : 1.0;
    for (int r = 0; r < 4; ++r) {
      wre_[n_terms_][r] = w * V_(r, i).real();
      wim_[n_terms_][r] = w * V_(r, i).imag();
    }
    terms_[n_terms_++] = i;
  }
  Eigen::FullPivLU<Eigen::Matrix4cd> vlu(V_);
  if (!vlu.isInvertible()) return false;
  Vinv_ = vlu.inverse();
  const double cond = V_.cwiseAbs().rowwise().sum().maxCoeff() *
                      Vinv_.cwiseAbs().rowwise().sum().maxCoeff();
  if (!(cond < 1e8)) return false;
  // ProvenBelow()'s terms: one per conjugate pair (counted twice) and per distinct eigenvalue
  // (x and y of the isotropic free flight share theirs: merged, the bound is tighter).
  pb_n_ = 0;
  for (int i = 0; i < 4; ++i) {
    if (conj_with_prev_[i]) continue;
    int j = 0;
    while (j < pb_n_ && pb_lam_[j] != lambda_(i)) ++j;
    if (j == pb_n_) {
      pb_lam_[pb_n_] = lambda_(i);
      for (int m = 0; m < 4; ++m) pb_index_[pb_n_][m] = -1;
      ++pb_n_;
    }
    int m = 0;
    while (pb_index_[j][m] >= 0) ++m;
    pb_index_[j][m] = i;
  }
  double fastest = 0;
  for (int i = 0; i < 4; ++i) fastest = std::max(fastest, std::abs(lambda_(i)));
  max_step_ = fastest > 0 ? 2.0 * 3.14159265358979323846 / fastest / 8.0 : HUGE_VAL;
  return true;
}

void LinearFlow::SetSpeed(double omega) {
  omega_ = omega;
  at_.tau = -1;
  for (Factors& f : step_f_) f.tau = -1;
  have_sample_ = false;
  last_delta_ = 0;
  for (Projection& pr : pb_proj_) pr.a.setConstant(NAN);
  pb_chunk_ = -1;
  Fw_ = F_ * (omega * omega);
  const Eigen::Matrix4cd M =
      std::complex<double>(0.0, omega) * Eigen::Matrix4cd::Identity() - A_.cast<std::complex<double>>();
  const auto lu = M.fullPivLu();
  Z_ = lu.solve(F_ * (omega * omega));
  for (int r = 0; r < 4; ++r) {
    zc_a_[r] = zc_(r);
    zre_a_[r] = Z_(r).real();
    zim_a_[r] = Z_(r).imag();
  }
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
  have_sample_ = false;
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
      // exp(sigma tau) (cos, sin)(nu tau): glibc's cexp costs about twice (rounding-mode
      // save and restore, special cases a finite lambda tau never reaches).
      const std::complex<double> z = lambda_(i) * tau;
      (*e)(i) = std::polar(std::exp(z.real()), z.imag());
    }
  }
}

inline State LinearFlow::Combine(const std::complex<double>* p, std::complex<double> rot) const {
  // zc + Re(Z rot) + sum_k Re(W_k p_k), W_k the k-th non-conjugate column of V (a pair's
  // counted twice), in plain real arithmetic: the sample loop's hot spot.
  double z[4];
  for (int r = 0; r < 4; ++r) z[r] = zc_a_[r] + (zre_a_[r] * rot.real() - zim_a_[r] * rot.imag());
  if (n_terms_ == 2) {  // two conjugate pairs, every mode of the piecewise law: unrolled
    const double p0r = p[0].real(), p0i = p[0].imag(), p1r = p[1].real(), p1i = p[1].imag();
    for (int r = 0; r < 4; ++r) {
      z[r] += p0r * wre_[0][r] - p0i * wim_[0][r];
      z[r] += p1r * wre_[1][r] - p1i * wim_[1][r];
    }
  } else {
    for (int k = 0; k < n_terms_; ++k) {
      const double pr = p[k].real(), pi = p[k].imag();
      for (int r = 0; r < 4; ++r) z[r] += pr * wre_[k][r] - pi * wim_[k][r];
    }
  }
  return State{z[0], z[1], z[2], z[3]};
}

const LinearFlow::Factors& LinearFlow::StepFactors(double tau) const {
  for (const Factors& f : step_f_) {
    if (f.tau == tau) return f;
  }
  Factors& f = step_f_[step_next_];
  step_next_ ^= 1;
  ExpLambda(tau, &f.e);
  f.rot = std::polar(1.0, omega_ * tau);
  f.tau = tau;
  return f;
}

State LinearFlow::Evaluate(const Factors& f, State* rate) const {
  std::complex<double> p[4];
  for (int k = 0; k < n_terms_; ++k) p[k] = Mul(f.e(terms_[k]), c_(terms_[k]));
  const std::complex<double> rot = Mul(rot0_, f.rot);
  const State z = Combine(p, rot);
  if (rate) {
    const Eigen::Vector4d zv(z.x, z.y, z.vx, z.vy);
    const Eigen::Vector4d dz = A_ * zv + b0_ + (Fw_ * rot).real();
    *rate = State{dz(0), dz(1), dz(2), dz(3)};
  }
  return z;
}

State LinearFlow::At(double tau) const {
  if (tau != at_.tau) {
    ExpLambda(tau, &at_.e);
    at_.rot = std::polar(1.0, omega_ * tau);
    at_.tau = tau;
  }
  return Evaluate(at_, nullptr);
}

State LinearFlow::AtWithRate(double tau, State* rate) const {
  return Evaluate(StepFactors(tau), rate);
}

void LinearFlow::Continue(double tau) {
  const Factors& f = StepFactors(tau);
  for (int k = 0; k < n_terms_; ++k) c_(terms_[k]) = Mul(f.e(terms_[k]), c_(terms_[k]));
  rot0_ = Mul(rot0_, f.rot);  // (c_'s conjugate entries go unused from here)
  theta0_ += omega_ * tau;
  // The samples' recurrence carries on in the new segment's time.
  last_tau_ -= tau;
}

State LinearFlow::Sample(double tau) const {
  // Sample times carry rounding of ~1e-15 s (absolute times of seconds): spacings within 1e-14 s
  // of the last one count as equal; the phase error that admits is below 1e-10 even in contact.
  const double delta = tau - last_tau_;
  const bool same_spacing = have_sample_ && delta > 1e-9 && std::abs(delta - last_delta_) <= 1e-14;
  if (same_spacing && since_anchor_ < kSampleAnchor) {  // the usual case: one product a term
    if (n_terms_ == 2) {
      last_e_[0] = Mul(last_e_[0], step_e_[0]);
      last_e_[1] = Mul(last_e_[1], step_e_[1]);
    } else {
      for (int k = 0; k < n_terms_; ++k) last_e_[k] = Mul(last_e_[k], step_e_[k]);
    }
    last_rot_ = Mul(last_rot_, step_rot_);
    ++since_anchor_;
  } else {
    // Remember this spacing for the next sample; it outlives Start() (the next segment's
    // samples have the same spacing), only SetSpeed() forgets it.
    if (have_sample_ && delta > 1e-9 && !same_spacing) {
      Eigen::Vector4cd e;
      ExpLambda(delta, &e);
      for (int k = 0; k < n_terms_; ++k) step_e_[k] = e(terms_[k]);
      step_rot_ = std::polar(1.0, omega_ * delta);
      last_delta_ = delta;
    }
    Eigen::Vector4cd e;
    ExpLambda(tau, &e);
    for (int k = 0; k < n_terms_; ++k) last_e_[k] = Mul(e(terms_[k]), c_(terms_[k]));
    last_rot_ = Mul(rot0_, std::polar(1.0, omega_ * tau));
    since_anchor_ = 0;
  }
  last_tau_ = tau;
  have_sample_ = true;
  return Combine(last_e_, last_rot_);
}

namespace {

// Upper bound of Re(p e^{(sigma + i nu) s}) over s in [0, L], given p, its value q = p e^{lambda L}
// at the chunk's end, rp = |p| and the decay e^{sigma L} (and its inverse). The arc of angles, shorter
// than pi (the caller's chunk), holds angle 0 iff it crosses the positive real axis in its
// direction of turning; otherwise cos is largest at an end.
double TermMax(std::complex<double> p, std::complex<double> q, double rp, double nu, double decay,
               double inv_decay) {
  if (!(rp > 0)) return 0.0;
  const bool peak = nu > 0 ? (p.imag() < 0 && q.imag() >= 0) : (nu < 0 && p.imag() > 0 && q.imag() <= 0);
  // rp cos at the end = Re q rp / |q| = Re q / decay (|q| = rp decay, to rounding).
  const double m = peak ? rp : std::max(p.real(), q.real() * inv_decay);
  // r e^{sigma s} cos(..) <= r cmax times the decay's largest (cmax >= 0) or smallest factor.
  return m * (m >= 0 ? std::max(1.0, decay) : std::min(1.0, decay));
}

}  // namespace

double LinearFlow::ProvenBelow(const Eigen::Vector4d& a, double a0, double margin, double chunk,
                               double tau_max) const {
  if (!(chunk > 0) || !(tau_max > 0)) return 0.0;
  // g = gc + Re(P e^{i omega tau}) + sum_k Re(u_k e^{lambda_k tau}), the terms as Build() merged
  // them. The projections on a and the chunk's factors depend on the mode and speed only: kept.
  // Two functionals kept (in contact: the exit and the slip, asked in turn).
  Projection* proj = nullptr;
  for (Projection& pr : pb_proj_) {
    if (pr.a == a) proj = &pr;
  }
  if (!proj) {
    proj = &pb_proj_[pb_next_];
    pb_next_ ^= 1;
    proj->a = a;
    proj->P = 0.0;
    for (int r = 0; r < 4; ++r) proj->P += a(r) * Z_(r);
    for (int i = 0; i < 4; ++i) {
      std::complex<double> av = 0.0;
      for (int r = 0; r < 4; ++r) av += a(r) * V_(r, i);
      proj->u[i] = av * (i < 3 && conj_with_prev_[i + 1] ? 2.0 : 1.0);
    }
  }
  const int n = pb_n_;
  if (chunk != pb_chunk_) {
    pb_chunk_ = chunk;
    // Each chunk's arc must be shorter than pi for TermMax; longer chunks take cos's maximum 1.
    double nu_max = std::abs(omega_);
    for (int k = 0; k < n; ++k) nu_max = std::max(nu_max, std::abs(pb_lam_[k].imag()));
    pb_short_ = nu_max * chunk < 3.0;
    pb_eP_ = std::polar(1.0, omega_ * chunk);
    pb_decaying_ = true;
    for (int k = 0; k < n; ++k) {
      pb_e_[k] = std::exp(pb_lam_[k] * chunk);
      pb_decay_[k] = std::exp(pb_lam_[k].real() * chunk);
      pb_inv_decay_[k] = 1.0 / pb_decay_[k];
      pb_decaying_ = pb_decaying_ && pb_lam_[k].real() <= 0;
    }
  }
  const double gc = a.dot(zc_) + a0;
  std::complex<double> P = proj->P * rot0_, u[4];
  double r[4];
  for (int k = 0; k < n; ++k) {
    u[k] = 0.0;
    for (int m = 0; m < 4 && pb_index_[k][m] >= 0; ++m) {
      const int i = pb_index_[k][m];
      u[k] += proj->u[i] * c_(i);
    }
    r[k] = std::sqrt(std::norm(u[k]));
  }
  const double rP = std::sqrt(std::norm(P));
  double tau = 0;
  for (long it = 0; tau < tau_max && it < 100000; ++it) {
    // For good: the constant, the forcing's amplitude and every term's amplitude now (they
    // only decay from here).
    double amp = rP;
    for (int k = 0; k < n; ++k) amp += r[k];
    const double slack = 1e-12 * (std::abs(gc) + amp);  // the bound's own rounding, generously
    if (pb_decaying_ && gc + amp + slack < -margin) return tau_max;
    const std::complex<double> Pq = P * pb_eP_;
    double sum = gc + (pb_short_ ? TermMax(P, Pq, rP, omega_, 1.0, 1.0) : rP);
    std::complex<double> q[4];
    double rq[4];
    for (int k = 0; k < n; ++k) {
      q[k] = u[k] * pb_e_[k];
      rq[k] = std::sqrt(std::norm(q[k]));
      sum += pb_short_ ? TermMax(u[k], q[k], r[k], pb_lam_[k].imag(), pb_decay_[k],
                                 pb_inv_decay_[k])
                       : r[k] * std::max(1.0, pb_decay_[k]);
    }
    if (!(sum + slack < -margin)) break;
    tau += chunk;
    P = Pq;
    for (int k = 0; k < n; ++k) {
      u[k] = q[k];
      r[k] = rq[k];
    }
  }
  return std::min(tau, tau_max);
}

}  // namespace rubid
