#include "rubid/measurements/shaft_angle.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_bspline.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_multifit.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <numeric>
#include <sstream>

namespace rubid {
namespace {

struct MatrixFree {
  void operator()(gsl_matrix* p) const { gsl_matrix_free(p); }
};
struct VectorFree {
  void operator()(gsl_vector* p) const { gsl_vector_free(p); }
};
struct BsplineFree {
  void operator()(gsl_bspline_workspace* p) const { gsl_bspline_free(p); }
};
struct LinearFree {
  void operator()(gsl_multifit_linear_workspace* p) const { gsl_multifit_linear_free(p); }
};
using Matrix = std::unique_ptr<gsl_matrix, MatrixFree>;
using Vector = std::unique_ptr<gsl_vector, VectorFree>;
Matrix NewMatrix(size_t r, size_t c) { return Matrix(gsl_matrix_calloc(r, c)); }
Vector NewVector(size_t n) { return Vector(gsl_vector_calloc(n)); }

// GSL aborts on an error unless told otherwise; statuses are checked here instead.
class GslErrorsOff {
 public:
  GslErrorsOff() : old_(gsl_set_error_handler_off()) {}
  ~GslErrorsOff() { gsl_set_error_handler(old_); }

 private:
  gsl_error_handler_t* old_;
};

// The detected marks as the fit sees them: times, weights, and the revolution number minus
// the straight line through the first and last detected mark (small numbers keep it well
// conditioned). Time is measured from the first mark, in units of the record's duration.
struct Problem {
  std::vector<double> x, y, w;  // scaled time, revolution number - line, weight (period^2)
  double t0 = 0.0, span = 1.0;  // x = (t - t0) / span
  double slope = 0.0;           // revolutions per unit x of the line
  double period_rms = 1.0;      // rms local period, s: a weighted residual is ~ timing error / it
  // Uniform cubic B-splines (P-splines): the breakpoints extend three intervals past each end
  // and only the splines that reach the record are used, so that every one has equally spaced
  // knots and third differences of the coefficients vanish exactly for a quadratic n(t) (GSL's
  // clamped end knots would not).
  std::unique_ptr<gsl_bspline_workspace, BsplineFree> bspline;
  size_t coefficients = 0;  // splines used: GSL's numbers kSkip .. kSkip + coefficients - 1
  static constexpr size_t kSkip = 3;
  Vector all;               // GSL's values of every spline at one point
  Matrix deriv;             // and their derivatives
  double Line(double x) const { return slope * x; }
  const double* Eval(double x) const {
    gsl_bspline_eval(x, all.get(), bspline.get());
    return all->data + kSkip;
  }
};

// A break's column: C1 at the break, its second derivative jumps there.
double BreakTerm(double x, double b) {
  const double u = std::max(0.0, x - b);
  return u * u;
}

// Design matrix: the cubic B-splines at the marks, then one column per break.
Matrix Design(const Problem& pr, const std::vector<double>& breaks) {
  const size_t N = pr.x.size(), nc = pr.coefficients;
  Matrix X = NewMatrix(N, nc + breaks.size());
  for (size_t i = 0; i < N; ++i) {
    const double* B = pr.Eval(pr.x[i]);
    for (size_t j = 0; j < nc; ++j) gsl_matrix_set(X.get(), i, j, B[j]);
    for (size_t b = 0; b < breaks.size(); ++b)
      gsl_matrix_set(X.get(), i, nc + b, BreakTerm(pr.x[i], breaks[b]));
  }
  return X;
}

struct Fit {
  std::vector<double> breaks;  // scaled time
  Vector c;                    // B-spline coefficients, then the break terms
  std::vector<double> r;       // weighted residuals of the detected marks, rev
  double lambda = 0.0;
  double sigma = 0.0;          // weighted residual rms per degree of freedom, rev
};

// Penalised weighted least squares ||W^1/2 (y - X c)||^2 + lambda^2 ||L c||^2, L the third
// differences of the B-spline coefficients (break terms unpenalised), lambda by generalised
// cross-validation.
bool Solve(const Problem& pr, const std::vector<double>& breaks, Fit* fit, std::string* error) {
  const size_t N = pr.x.size(), nc = pr.coefficients, p = nc + breaks.size();
  constexpr size_t kOrder = 3;
  const size_t m = nc - kOrder;
  Matrix X = Design(pr, breaks);
  Matrix Lk = NewMatrix(m, nc), LQR = NewMatrix(m, p);
  gsl_multifit_linear_Lk(nc, kOrder, Lk.get());
  gsl_matrix_view left = gsl_matrix_submatrix(LQR.get(), 0, 0, m, nc);
  gsl_matrix_memcpy(&left.matrix, Lk.get());
  Vector y = NewVector(N), w = NewVector(N), tau = NewVector(m);
  for (size_t i = 0; i < N; ++i) gsl_vector_set(y.get(), i, pr.y[i]), gsl_vector_set(w.get(), i, pr.w[i]);
  const size_t ns = N - p + m;
  Matrix Xs = NewMatrix(ns, m), M = NewMatrix(N, p);
  Vector ys = NewVector(ns), cs = NewVector(m);
  std::unique_ptr<gsl_multifit_linear_workspace, LinearFree> work(gsl_multifit_linear_alloc(N, p));
  constexpr size_t kGrid = 100;
  Vector reg = NewVector(kGrid), G = NewVector(kGrid);
  double lambda = 0.0, g = 0.0, rnorm = 0.0, snorm = 0.0;
  fit->c = NewVector(p);
  int st = gsl_multifit_linear_L_decomp(LQR.get(), tau.get());
  if (!st) st = gsl_multifit_linear_wstdform2(LQR.get(), tau.get(), X.get(), w.get(), y.get(), Xs.get(), ys.get(), M.get(), work.get());
  if (!st) st = gsl_multifit_linear_svd(Xs.get(), work.get());
  if (!st) st = gsl_multifit_linear_gcv(ys.get(), reg.get(), G.get(), &lambda, &g, work.get());
  if (!st) st = gsl_multifit_linear_solve(lambda, Xs.get(), ys.get(), cs.get(), &rnorm, &snorm, work.get());
  if (!st) st = gsl_multifit_linear_wgenform2(LQR.get(), tau.get(), X.get(), w.get(), y.get(), cs.get(), M.get(), fit->c.get(), work.get());
  if (st) {
    *error = std::string("shaft angle: the penalised spline fit failed (GSL: ") +
             gsl_strerror(st) + ")";
    return false;
  }
  // Degrees of freedom left: N minus the unpenalised directions and the filter factors.
  double edf = static_cast<double>(p - m);
  for (size_t i = 0; i < work->S->size; ++i) {
    const double s2 = std::pow(gsl_vector_get(work->S, i), 2);
    edf += s2 / (s2 + lambda * lambda);
  }
  fit->breaks = breaks;
  fit->lambda = lambda;
  fit->r.assign(N, 0.0);
  Vector fitted = NewVector(N);
  gsl_blas_dgemv(CblasNoTrans, 1.0, X.get(), fit->c.get(), 0.0, fitted.get());
  double rss = 0.0;
  for (size_t i = 0; i < N; ++i) {
    fit->r[i] = std::sqrt(pr.w[i]) * (pr.y[i] - gsl_vector_get(fitted.get(), i));
    rss += fit->r[i] * fit->r[i];
  }
  fit->sigma = std::sqrt(rss / std::max(1.0, static_cast<double>(N) - edf));
  return true;
}

// The stiff limit of the spline (lambda -> infinity): a quadratic n(t) plus the break terms, the
// piecewise constant-acceleration profile a motor controller runs. Breaks are searched for here:
// a flexible spline would bend around a kink and hide it.
class SegmentedQuadratic {
 public:
  SegmentedQuadratic(const Problem& pr, const std::vector<double>& breaks) : pr_(pr) {
    const size_t N = pr.x.size(), p = 3 + breaks.size();
    A_ = NewMatrix(N, p);
    Vector y = NewVector(N);
    for (size_t i = 0; i < N; ++i) {
      const double sw = std::sqrt(pr.w[i]), x = pr.x[i];
      gsl_matrix_set(A_.get(), i, 0, sw);
      gsl_matrix_set(A_.get(), i, 1, sw * x);
      gsl_matrix_set(A_.get(), i, 2, sw * x * x);
      for (size_t k = 0; k < breaks.size(); ++k)
        gsl_matrix_set(A_.get(), i, 3 + k, sw * BreakTerm(x, breaks[k]));
      gsl_vector_set(y.get(), i, sw * pr.y[i]);
    }
    tau_ = NewVector(p);
    ok_ = gsl_linalg_QR_decomp(A_.get(), tau_.get()) == 0 &&
          gsl_linalg_QR_QTvec(A_.get(), tau_.get(), y.get()) == 0;
    qty_ = std::move(y);
    v_ = NewVector(N);
  }
  bool ok() const { return ok_; }
  // How much a break at b lowers the weighted rss: (r . z)^2 / |z off the range of A|^2, both
  // from the components of Q^T z beyond the range (no cancellation: the location is sharp).
  double Gain(double b) {
    const size_t N = pr_.x.size(), p = tau_->size;
    for (size_t i = 0; i < N; ++i)
      gsl_vector_set(v_.get(), i, std::sqrt(pr_.w[i]) * BreakTerm(pr_.x[i], b));
    gsl_linalg_QR_QTvec(A_.get(), tau_.get(), v_.get());
    double rz = 0.0, zz = 0.0;
    for (size_t i = p; i < N; ++i) {
      const double z = gsl_vector_get(v_.get(), i);
      rz += gsl_vector_get(qty_.get(), i) * z;
      zz += z * z;
    }
    return zz > 1e-300 ? rz * rz / zz : 0.0;
  }

 private:
  const Problem& pr_;
  Matrix A_;
  Vector tau_, qty_, v_;  // qty_: Q^T W^1/2 y
  bool ok_ = false;
};

// The best break between marks lo and hi, given the others: at the marks, then a golden-section
// search between the best one's neighbours (the kink is anywhere between marks). Returns the
// gain; *where the scaled time.
double BestBreak(const Problem& pr, const std::vector<double>& others, const ShaftAngleOptions& o,
                 int lo, int hi, double* where) {
  SegmentedQuadratic model(pr, others);
  if (!model.ok()) return 0.0;
  const int N = static_cast<int>(pr.x.size());
  const double gap = o.min_break_spacing_revs / pr.slope;  // scaled time of that many revolutions
  auto gain = [&](double b) {
    if (b < gap || b > 1.0 - gap) return 0.0;
    for (double x : others)
      if (std::fabs(b - x) < gap) return 0.0;
    return model.Gain(b);
  };
  double best = 0.0;
  int at = -1;
  auto scan = [&](int from, int to, int stride) {
    for (int i = std::max(0, from); i <= std::min(N - 1, to); i += stride) {
      const double g = gain(pr.x[i]);
      if (g > best) best = g, at = i;
    }
  };
  // Long records: every few marks first (a scan costs N^2), then every mark near the best.
  const int stride = std::max(1, (hi - lo) / 1000);
  scan(lo, hi, stride);
  if (at < 0) return 0.0;
  if (stride > 1) scan(at - stride + 1, at + stride - 1, 1);
  const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = pr.x[std::max(0, at - 1)], c = pr.x[std::min(N - 1, at + 1)];
  double x1 = c - gr * (c - a), x2 = a + gr * (c - a), f1 = gain(x1), f2 = gain(x2);
  for (int it = 0; it < 80 && c - a > 1e-13; ++it) {
    if (f1 > f2) {
      c = x2, x2 = x1, f2 = f1, x1 = c - gr * (c - a), f1 = gain(x1);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + gr * (c - a), f2 = gain(x2);
    }
  }
  *where = pr.x[at];
  if (std::max(f1, f2) > best) best = std::max(f1, f2), *where = f1 > f2 ? x1 : x2;
  return best;
}

// Breaks one at a time where the segmented quadratic gains most, while the gain is significant
// against the noise (sigma_rev, from the spline fit); after each, every break is placed again
// given the others.
std::vector<double> FindBreaks(const Problem& pr, const ShaftAngleOptions& o,
                               const std::function<double(const std::vector<double>&)>& sigma) {
  std::vector<double> breaks;
  const int N = static_cast<int>(pr.x.size());
  const int room = N - static_cast<int>(pr.coefficients) - 2;
  double s = sigma(breaks);
  while (static_cast<int>(breaks.size()) < std::min(o.max_breaks, room)) {
    double b = 0.0;
    const double g = BestBreak(pr, breaks, o, 0, N - 1, &b);
    if (!(g > o.break_threshold * s * s)) break;
    breaks.push_back(b);
    // Each placed again given the others, until none moves (a break placed while another kink
    // was unmodelled sits off its own).
    for (int sweep = 0; sweep < 20 && breaks.size() > 1; ++sweep) {
      double moved = 0.0;
      for (size_t k = 0; k < breaks.size(); ++k) {
        std::vector<double> others = breaks;
        others.erase(others.begin() + k);
        const int near = static_cast<int>(
            std::lower_bound(pr.x.begin(), pr.x.end(), breaks[k]) - pr.x.begin());
        const int reach = static_cast<int>(o.min_break_spacing_revs);
        double at = breaks[k];
        if (BestBreak(pr, others, o, near - reach, near + reach, &at) > 0.0) {
          moved = std::max(moved, std::fabs(at - breaks[k]));
          breaks[k] = at;
        }
      }
      if (moved < 1e-12) break;
    }
    s = sigma(breaks);
  }
  return breaks;
}

// Knots, the line, weights and the detected marks; the knot count leaves the fit overdetermined.
bool MakeProblem(const std::vector<double>& t, const std::vector<std::uint8_t>& detected,
                 const ShaftAngleOptions& o, Problem* pr, std::string* error) {
  const int R = static_cast<int>(t.size()) - 1;
  std::vector<double> n;
  for (int j = 0; j <= R; ++j) {
    if (!std::isfinite(t[j]) || (j > 0 && !(t[j] > t[j - 1]))) {
      *error = "shaft angle: the keyphasor marks do not increase (mark " + std::to_string(j) + ")";
      return false;
    }
    if (!detected.empty() && !detected[j]) continue;
    n.push_back(j);
    pr->x.push_back(t[j]);
    // An angle error is the timing error over the local period: weight period^2.
    const int lo = std::max(0, j - 4), hi = std::min(R, j + 4);
    pr->w.push_back(std::pow((t[hi] - t[lo]) / (hi - lo), 2));
  }
  const size_t N = n.size();
  if (N < 5) {
    *error = "shaft angle: " + std::to_string(N) + " detected keyphasor marks; at least 5 are needed";
    return false;
  }
  pr->t0 = pr->x.front();
  pr->span = pr->x.back() - pr->x.front();
  pr->slope = (n.back() - n.front());
  const double wmean = std::accumulate(pr->w.begin(), pr->w.end(), 0.0) / N;
  pr->period_rms = std::sqrt(wmean);
  for (size_t i = 0; i < N; ++i) {
    pr->x[i] = (pr->x[i] - pr->t0) / pr->span;
    pr->y.push_back(n[i] - n.front() - pr->Line(pr->x[i]));
    pr->w[i] /= wmean;
  }
  const double want = std::round(R / o.knot_spacing_revs);
  const double room = static_cast<double>(N) - 3.0 - o.max_breaks - 2.0;  // rows to spare
  const size_t intervals = static_cast<size_t>(
      std::max(1.0, std::min({want, o.max_coefficients - 3.0, room})));
  const double h = 1.0 / static_cast<double>(intervals);
  pr->bspline.reset(gsl_bspline_alloc(4, intervals + 7));
  gsl_bspline_knots_uniform(-3.0 * h, 1.0 + 3.0 * h, pr->bspline.get());
  const size_t all = gsl_bspline_ncoeffs(pr->bspline.get());
  pr->all = NewVector(all);
  pr->deriv = NewMatrix(all, 2);
  pr->coefficients = all - 2 * Problem::kSkip;
  return true;
}

// The fitted angle (revolutions since the first detected mark) and its rate at scaled time x.
void Angle(const Problem& pr, const Fit& fit, double x, double* n, double* dn) {
  gsl_bspline_deriv_eval(x, 1, pr.deriv.get(), pr.bspline.get());
  *n = pr.Line(x);
  *dn = pr.slope;
  for (size_t i = 0; i < pr.coefficients; ++i) {
    const double c = gsl_vector_get(fit.c.get(), i);
    *n += c * gsl_matrix_get(pr.deriv.get(), Problem::kSkip + i, 0);
    *dn += c * gsl_matrix_get(pr.deriv.get(), Problem::kSkip + i, 1);
  }
  for (size_t k = 0; k < fit.breaks.size(); ++k) {
    const double c = gsl_vector_get(fit.c.get(), pr.coefficients + k);
    *n += c * BreakTerm(x, fit.breaks[k]);
    *dn += c * 2.0 * std::max(0.0, x - fit.breaks[k]);
  }
}

// The time (scaled) at which the fitted angle reaches `target` revolutions: Newton's method
// from a nearby guess (the angle is monotonic and nearly linear over a revolution).
double TimeAtAngle(const Problem& pr, const Fit& fit, double target, double x) {
  for (int it = 0; it < 20; ++it) {
    double n, dn;
    Angle(pr, fit, x, &n, &dn);
    if (!(dn > 0.0)) break;
    const double step = (n - target) / dn;
    x -= step;
    if (std::fabs(step) < 1e-15) break;
  }
  return x;
}

}  // namespace

bool ShaftAngleOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) { *why = "shaft angle: " + m; return false; };
  if (!(sample_interval_s >= 0.0)) return fail("sample_interval_s must be >= 0 (0: unknown)");
  if (!(knot_spacing_revs >= 1.0)) return fail("knot_spacing_revs must be >= 1");
  if (max_coefficients < 4) return fail("max_coefficients must be at least 4");
  if (max_breaks < 0) return fail("max_breaks must be >= 0");
  if (!(break_threshold > 0.0)) return fail("break_threshold must be > 0");
  if (!(min_break_spacing_revs >= 2.0)) return fail("min_break_spacing_revs must be >= 2");
  if (!(noise_floor_s >= 0.0)) return fail("noise_floor_s must be >= 0");
  return true;
}

bool EstimateShaftAngle(const std::vector<double>& t, const std::vector<std::uint8_t>& detected,
                        const ShaftAngleOptions& o, ShaftAngle* out, std::string* error) {
  *out = ShaftAngle();
  if (!o.IsValid(error)) return false;
  if (!detected.empty() && detected.size() != t.size()) {
    *error = "shaft angle: " + std::to_string(detected.size()) + " detected flags for " +
             std::to_string(t.size()) + " marks";
    return false;
  }
  GslErrorsOff quiet;
  Problem pr;
  if (!MakeProblem(t, detected, o, &pr, error)) return false;
  // The noise, from the spline fit with the breaks so far, sets the significance of the next.
  const double floor_rev = o.noise_floor_s / pr.period_rms;
  bool failed = false;
  auto sigma = [&](const std::vector<double>& breaks) {
    Fit f;
    if (!Solve(pr, breaks, &f, error)) failed = true;
    return std::max(f.sigma, floor_rev);
  };
  const std::vector<double> breaks = FindBreaks(pr, o, sigma);
  Fit fit;
  if (failed || !Solve(pr, breaks, &fit, error)) return false;

  out->start_s.resize(t.size());
  out->detected.assign(t.size(), 1);
  out->residual_s.assign(t.size(), 0.0);
  const double first = detected.empty() ? 0.0 : static_cast<double>(
      std::find(detected.begin(), detected.end(), 1) - detected.begin());
  double ss = 0.0;
  for (size_t j = 0; j < t.size(); ++j) {
    const double x = TimeAtAngle(pr, fit, static_cast<double>(j) - first, (t[j] - pr.t0) / pr.span);
    out->start_s[j] = pr.t0 + pr.span * x;
    if (!detected.empty() && !detected[j]) {
      out->detected[j] = 0;
      continue;
    }
    out->residual_s[j] = t[j] - out->start_s[j];
    ss += out->residual_s[j] * out->residual_s[j];
  }
  out->residual_rms_s = std::sqrt(ss / pr.x.size());
  out->expected_rms_s = o.sample_interval_s / std::sqrt(12.0);
  for (double b : fit.breaks) {
    double n, dn;
    Angle(pr, fit, b, &n, &dn);
    out->breaks_rev.push_back(first + n);
  }
  std::sort(out->breaks_rev.begin(), out->breaks_rev.end());
  out->lambda = fit.lambda;
  out->coefficients = static_cast<int>(pr.coefficients);
  for (size_t j = 1; j < t.size(); ++j) {
    if (!(out->start_s[j] > out->start_s[j - 1])) {
      *error = "shaft angle: the estimated marks do not increase near revolution " +
               std::to_string(j) + " (marks too irregular for a smooth speed)";
      return false;
    }
  }
  return true;
}

std::vector<std::uint8_t> DetectedMarks(const std::vector<double>& t,
                                        const std::vector<std::uint8_t>& used) {
  std::vector<std::uint8_t> d(t.size(), 1);
  if (used.size() + 1 != t.size()) return d;
  for (size_t j = 1; j + 1 < t.size(); ++j) {
    if (used[j - 1] || used[j]) continue;
    const double a = t[j] - t[j - 1], b = t[j + 1] - t[j];
    if (std::fabs(a - b) <= 1e-9 * (a + b)) d[j] = 0;
  }
  return d;
}

}  // namespace rubid
