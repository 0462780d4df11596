// The residual block's Jacobian (Jets through the simulator) against central finite differences
// of the double path, for the fit tests: the regular run-down they use and the check itself.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "fit/cost.h"
#include "fit_test_support.h"
#include "rubid/fit/problem.h"

namespace rubid::test {

// Integrator tolerances tight enough that central differences resolve the derivatives.
inline ForwardOptions TightForward() {
  ForwardOptions tight = TestForward();
  tight.integrator.rtol = 1e-11;
  tight.integrator.atol_position = 1e-16;
  tight.integrator.atol_velocity = 1e-14;
  return tight;
}

// A run-down from above the jump: the motion stays regular (no chaos), so the exact derivatives
// are the derivatives of the whole record.
inline SynthSpec RegularRunDown() {
  SynthSpec spec;
  spec.rpm0 = 1850;
  spec.rpm1 = 1600;
  spec.rate_rpm_per_s = 50;
  return spec;
}

// Checks every Jacobian column at x against (r(x + h) - r(x - h)) / 2h, h in internal units,
// each entry within rel_tol of the column's largest finite difference.
inline void CheckJacobian(const SweepTarget& target, const std::vector<FreeParameter>& free,
                          const ForwardOptions& forward, const std::vector<double>& x,
                          double rel_tol, double h = 1e-5) {
  const int p = static_cast<int>(free.size()), m = target.num_residuals();
  EvaluationCounters counters;
  std::unique_ptr<ceres::CostFunction> cost(
      NewSweepCost(&target, &free, forward, Derivatives::kAutomatic, &counters, nullptr));
  std::vector<double> r(m), J(m * p);
  const double* params[] = {x.data()};
  double* jac[] = {J.data()};
  ASSERT_TRUE(cost->Evaluate(params, r.data(), jac)) << counters.last_failure;
  EXPECT_EQ(counters.jacobian_evaluations, 1);
  EXPECT_EQ(counters.dropped_bins, 0) << "regular motion: no derivative may be dropped";
  for (int i = 0; i < p; ++i) {
    std::vector<double> xp = x, xm = x, rp, rm;
    xp[i] += h;
    xm[i] -= h;
    std::string why;
    ASSERT_TRUE(EvaluateSweep(target, free, xp.data(), forward, &rp, nullptr, &why)) << why;
    ASSERT_TRUE(EvaluateSweep(target, free, xm.data(), forward, &rm, nullptr, &why)) << why;
    double scale = 0.0;
    for (int k = 0; k < m; ++k) scale = std::max(scale, std::abs((rp[k] - rm[k]) / (2 * h)));
    ASSERT_GT(scale, 0.0) << free[i].name << " has no effect on the residuals";
    int bad = 0;
    for (int k = 0; k < m; ++k) {
      const double fd = (rp[k] - rm[k]) / (2 * h);
      if (std::abs(J[k * p + i] - fd) > rel_tol * scale) {
        if (++bad <= 3) {
          ADD_FAILURE() << "d r[" << k << "] / d " << free[i].name << ": jet " << J[k * p + i]
                        << ", fd " << fd << " (column scale " << scale << ")";
        }
      }
    }
    EXPECT_EQ(bad, 0) << free[i].name;
  }
}

}  // namespace rubid::test
