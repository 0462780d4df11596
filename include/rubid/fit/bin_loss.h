// A robust loss per speed bin. Ceres applies a LossFunction to a whole residual block, and a
// block here is a sweep (one simulation gives all its bins), so Ceres' own loss would bound the
// pull of a badly fitted sweep, not of one bad bin. Instead each bin's residuals r_b (its
// features) are replaced by the square-root residuals
//
//     r~_b = sqrt(rho(s_b) / s_b) r_b,   s_b = |r_b|^2,
//
// so that Ceres' cost 0.5 |r~|^2 is exactly 0.5 sum_b rho(s_b) and its gradient J~^T r~ is
// exactly sum_b rho'(s_b) J_b^T r_b (the Jacobian is transformed with the chain rule). Only the
// Gauss-Newton matrix differs from Ceres' Triggs correction, and only in bins beyond the scale.
#pragma once

#include <cstddef>

namespace rubid {

enum class LossKind { kTrivial, kHuber, kCauchy };

// rho(s), rho'(s) of Ceres' HuberLoss(a) / CauchyLoss(a) at s = |r|^2 (a in units of sigma).
void EvaluateLoss(LossKind kind, double a, double s, double rho[2]);

// 0.5 sum over bins of rho(|r_b|^2); bins are consecutive groups of `per_bin` residuals.
double BinLossCost(LossKind kind, double a, const double* residuals, std::size_t n,
                   std::size_t per_bin);

// Replaces residuals (n of them, bins of per_bin) by the square-root residuals above and, when
// jacobian is not null, its rows (row-major, n x p) by their exact derivative.
//
// The square root is concave beyond the scale, so its Gauss-Newton model has only
// rho'^2 s / rho of the curvature Ceres gives a bin there (rho', the reweighting of IRLS):
// about half for an outlier, whose step then overshoots to the mirror point and is rejected
// until the trust region collapses. extra_residuals / extra_jacobian (one row per bin; both
// null: none) restore it: a residual that is always 0, so the cost and the gradient stay
// exact, with the row sqrt(rho' - rho'^2 s / rho) r_b^T J_b / |r_b|.
void ApplyBinLoss(LossKind kind, double a, double* residuals, double* jacobian, std::size_t n,
                  std::size_t per_bin, std::size_t p, double* extra_residuals = nullptr,
                  double* extra_jacobian = nullptr);
// Bins (extra rows) for n residuals of per_bin: 0 for the trivial loss.
std::size_t BinLossExtraRows(LossKind kind, std::size_t n, std::size_t per_bin);

}  // namespace rubid
