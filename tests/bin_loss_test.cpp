// The per-bin robust loss: the square-root residuals reproduce Ceres' own loss functions'
// cost and gradient exactly, and their Jacobian is the derivative of the residuals (central
// differences).
#include "rubid/fit/bin_loss.h"

#include <ceres/loss_function.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

namespace rubid {
namespace {

// A smooth nonlinear residual function of p = 2 parameters: 3 bins of 2 features, one bin far
// in the robust zone.
std::vector<double> Residuals(const double* x) {
  return {x[0] + x[1], 2.0 * x[0] - x[1] * x[1],         // small
          4.0 + x[0] * x[1], 7.0 * x[0] + std::sin(x[1]),  // an outlier bin (s ~ 100)
          0.5 * x[0], -0.3 * x[1] + x[0] * x[0]};
}
std::vector<double> JacobianRows(const double* x) {  // row-major 6 x 2
  return {1.0, 1.0, 2.0, -2.0 * x[1], x[1], x[0], 7.0, std::cos(x[1]),
          0.5, 0.0, 2.0 * x[0], -0.3};
}

ceres::LossFunction* CeresLoss(LossKind k, double a) {
  if (k == LossKind::kHuber) return new ceres::HuberLoss(a);
  return new ceres::CauchyLoss(a);
}

class BinLossKinds : public ::testing::TestWithParam<LossKind> {};

TEST_P(BinLossKinds, RhoMatchesCeres) {
  std::unique_ptr<ceres::LossFunction> ref(CeresLoss(GetParam(), 3.0));
  for (double s : {0.0, 1e-9, 0.5, 8.99, 9.01, 50.0, 1e4}) {
    double mine[2], theirs[3];
    EvaluateLoss(GetParam(), 3.0, s, mine);
    ref->Evaluate(s, theirs);
    EXPECT_NEAR(mine[0], theirs[0], 1e-12 * (1 + s)) << s;
    EXPECT_NEAR(mine[1], theirs[1], 1e-12) << s;
  }
}

TEST_P(BinLossKinds, CostIsHalfSumOfRhoOverBins) {
  const double x[2] = {0.7, -1.3};
  std::vector<double> r = Residuals(x);
  std::unique_ptr<ceres::LossFunction> ref(CeresLoss(GetParam(), 3.0));
  double expected = 0.0;
  for (size_t b = 0; b < r.size(); b += 2) {
    double rho[3];
    ref->Evaluate(r[b] * r[b] + r[b + 1] * r[b + 1], rho);
    expected += 0.5 * rho[0];
  }
  EXPECT_NEAR(BinLossCost(GetParam(), 3.0, r.data(), r.size(), 2), expected, 1e-12);
  ApplyBinLoss(GetParam(), 3.0, r.data(), nullptr, r.size(), 2, 2);
  double half = 0.0;
  for (double v : r) half += 0.5 * v * v;
  EXPECT_NEAR(half, expected, 1e-12);  // what Ceres computes from the residuals
  EXPECT_GT(0.5 * 100.0, expected);    // the outlier bin's pull is bounded (s ~ 100)
}

TEST_P(BinLossKinds, JacobianMatchesCentralDifferences) {
  const double x[2] = {0.7, -1.3};
  std::vector<double> r = Residuals(x), J = JacobianRows(x);
  ApplyBinLoss(GetParam(), 3.0, r.data(), J.data(), r.size(), 2, 2);
  const double h = 1e-6;
  for (int i = 0; i < 2; ++i) {
    double xp[2] = {x[0], x[1]}, xm[2] = {x[0], x[1]};
    xp[i] += h;
    xm[i] -= h;
    std::vector<double> rp = Residuals(xp), rm = Residuals(xm);
    ApplyBinLoss(GetParam(), 3.0, rp.data(), nullptr, rp.size(), 2, 2);
    ApplyBinLoss(GetParam(), 3.0, rm.data(), nullptr, rm.size(), 2, 2);
    for (size_t k = 0; k < r.size(); ++k) {
      EXPECT_NEAR(J[k * 2 + i], (rp[k] - rm[k]) / (2 * h), 1e-7) << "row " << k << " col " << i;
    }
  }
}

TEST_P(BinLossKinds, GradientIsRhoPrimeTimesRawGradient) {
  const double x[2] = {0.7, -1.3};
  const std::vector<double> r0 = Residuals(x), J0 = JacobianRows(x);
  std::vector<double> r = r0, J = J0;
  ApplyBinLoss(GetParam(), 3.0, r.data(), J.data(), r.size(), 2, 2);
  for (int i = 0; i < 2; ++i) {
    double g = 0.0, g_expected = 0.0;
    for (size_t b = 0; b < r.size(); b += 2) {
      double rho[2];
      EvaluateLoss(GetParam(), 3.0, r0[b] * r0[b] + r0[b + 1] * r0[b + 1], rho);
      for (size_t k = b; k < b + 2; ++k) {
        g += r[k] * J[k * 2 + i];
        g_expected += rho[1] * r0[k] * J0[k * 2 + i];
      }
    }
    EXPECT_NEAR(g, g_expected, 1e-10);
  }
}

// The extra rows are zero residuals (the cost and gradient stay exact) that bring the
// Gauss-Newton curvature along each bin's residual direction to rho' |r^T J / |r||^2, Ceres'.
TEST_P(BinLossKinds, ExtraRowsRestoreCeresCurvatureAndLeaveTheGradient) {
  const double x[2] = {0.7, -1.3};
  const std::vector<double> r0 = Residuals(x), J0 = JacobianRows(x);
  std::vector<double> r = r0, J = J0, er(3, 1.0), eJ(6, 0.0);
  ApplyBinLoss(GetParam(), 3.0, r.data(), J.data(), r.size(), 2, 2, er.data(), eJ.data());
  for (double v : er) EXPECT_EQ(v, 0.0);
  for (size_t b = 0; b < 3; ++b) {
    const size_t k0 = 2 * b;
    const double s = r0[k0] * r0[k0] + r0[k0 + 1] * r0[k0 + 1];
    double rho[2];
    EvaluateLoss(GetParam(), 3.0, s, rho);
    // Direction in parameter space: the gradient of |r_b| (r^T J / |r|).
    double d[2];
    for (int i = 0; i < 2; ++i) d[i] = (r0[k0] * J0[k0 * 2 + i] + r0[k0 + 1] * J0[(k0 + 1) * 2 + i]) / std::sqrt(s);
    const double n2 = d[0] * d[0] + d[1] * d[1];
    const double u[2] = {d[0] / std::sqrt(n2), d[1] / std::sqrt(n2)};
    // Curvature of the bin's rows (transformed, and r-direction part) along u, plus the extra row.
    double along_r = 0.0;
    for (size_t k = k0; k < k0 + 2; ++k) along_r += (r[k] / std::sqrt(rho[0])) * (J[k * 2] * u[0] + J[k * 2 + 1] * u[1]);
    const double extra = eJ[b * 2] * u[0] + eJ[b * 2 + 1] * u[1];
    EXPECT_NEAR(along_r * along_r + extra * extra, rho[1] * n2, 1e-9 * (1 + rho[1] * n2)) << "bin " << b;
  }
}

INSTANTIATE_TEST_SUITE_P(Losses, BinLossKinds,
                         ::testing::Values(LossKind::kHuber, LossKind::kCauchy));

TEST(BinLoss, TrivialLeavesResidualsAlone) {
  const double x[2] = {0.7, -1.3};
  std::vector<double> r = Residuals(x), J = JacobianRows(x);
  const std::vector<double> r0 = r, J0 = J;
  ApplyBinLoss(LossKind::kTrivial, 3.0, r.data(), J.data(), r.size(), 2, 2);
  EXPECT_EQ(r, r0);
  EXPECT_EQ(J, J0);
}

TEST(BinLoss, HuberInsideTheScaleIsQuadratic) {
  std::vector<double> r = {1.0, -2.0}, J = {1.0, 0.0, 0.0, 1.0};
  ApplyBinLoss(LossKind::kHuber, 3.0, r.data(), J.data(), 2, 2, 2);
  EXPECT_EQ(r, (std::vector<double>{1.0, -2.0}));
  EXPECT_EQ(J, (std::vector<double>{1.0, 0.0, 0.0, 1.0}));
}

}  // namespace
}  // namespace rubid
