#include "rubid/fit/bin_loss.h"

#include <cmath>
#include <vector>

namespace rubid {

void EvaluateLoss(LossKind kind, double a, double s, double rho[2]) {
  const double a2 = a * a;
  switch (kind) {
    case LossKind::kHuber:
      if (s > a2) {
        const double r = std::sqrt(s);
        rho[0] = 2.0 * a * r - a2;
        rho[1] = a / r;
      } else {
        rho[0] = s;
        rho[1] = 1.0;
      }
      return;
    case LossKind::kCauchy:
      rho[0] = a2 * std::log1p(s / a2);
      rho[1] = 1.0 / (1.0 + s / a2);
      return;
    case LossKind::kTrivial:
      break;
  }
  rho[0] = s;
  rho[1] = 1.0;
}

double BinLossCost(LossKind kind, double a, const double* r, std::size_t n, std::size_t per_bin) {
  double cost = 0.0;
  for (std::size_t b = 0; b < n; b += per_bin) {
    double s = 0.0;
    for (std::size_t k = b; k < b + per_bin && k < n; ++k) s += r[k] * r[k];
    double rho[2];
    EvaluateLoss(kind, a, s, rho);
    cost += 0.5 * rho[0];
  }
  return cost;
}

namespace {

// f = sqrt(rho / s) and df/ds; at s -> 0 both losses are s to first order (f = 1).
void ScaleAndSlope(LossKind kind, double a, double s, double* f, double* dfds) {
  double rho[2];
  EvaluateLoss(kind, a, s, rho);
  const double tiny = 1e-12 * a * a;
  if (kind == LossKind::kTrivial || s <= tiny || rho[0] == s) {
    *f = 1.0;
    *dfds = kind == LossKind::kCauchy && s <= tiny ? -0.25 / (a * a) : 0.0;
    return;
  }
  *f = std::sqrt(rho[0] / s);
  *dfds = (rho[1] * s - rho[0]) / (2.0 * s * s * *f);
}

}  // namespace

std::size_t BinLossExtraRows(LossKind kind, std::size_t n, std::size_t per_bin) {
  if (kind == LossKind::kTrivial || per_bin == 0) return 0;
  return (n + per_bin - 1) / per_bin;
}

void ApplyBinLoss(LossKind kind, double a, double* r, double* J, std::size_t n,
                  std::size_t per_bin, std::size_t p, double* extra_r, double* extra_J) {
  if (kind == LossKind::kTrivial || per_bin == 0) return;
  std::vector<double> g(p);  // d s / d x = 2 r^T J over the bin
  for (std::size_t b = 0, bin = 0; b < n; b += per_bin, ++bin) {
    const std::size_t e = b + per_bin < n ? b + per_bin : n;
    double s = 0.0;
    for (std::size_t k = b; k < e; ++k) s += r[k] * r[k];
    double f, dfds;
    ScaleAndSlope(kind, a, s, &f, &dfds);
    if (extra_r) extra_r[bin] = 0.0;
    if (J && extra_J) {
      double rho[2];
      EvaluateLoss(kind, a, s, rho);
      const double missing = rho[0] > 0 ? rho[1] - rho[1] * rho[1] * s / rho[0] : 0.0;
      const double c = missing > 0 && s > 0 ? std::sqrt(missing / s) : 0.0;  // over |r_b|
      for (std::size_t i = 0; i < p; ++i) {
        double rj = 0.0;
        for (std::size_t k = b; k < e; ++k) rj += r[k] * J[k * p + i];
        extra_J[bin * p + i] = c * rj;
      }
    }
    if (J) {
      for (std::size_t i = 0; i < p; ++i) {
        g[i] = 0.0;
        for (std::size_t k = b; k < e; ++k) g[i] += 2.0 * r[k] * J[k * p + i];
      }
      // d(f r_k) = f dr_k + r_k (df/ds) ds.
      for (std::size_t k = b; k < e; ++k) {
        for (std::size_t i = 0; i < p; ++i) J[k * p + i] = f * J[k * p + i] + r[k] * dfds * g[i];
      }
    }
    for (std::size_t k = b; k < e; ++k) r[k] *= f;
  }
}

}  // namespace rubid
