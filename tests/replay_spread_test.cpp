// The replay spread (ComputeReplaySpread): a model-error sigma per bin from replays whose e and
// beta differ by far less than a rig can measure. Regular motion does not amplify such a
// perturbation, so its bins keep the data's sigma; chaotic rubbing amplifies it to the size of
// the motion's own wandering, so those bins get a sigma of that size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fit_test_support.h"
#include "fit/cost.h"
#include "rubid/fit/problem.h"

namespace rubid {
namespace {

struct Spread {
  double max_ratio = 0.0;   // largest sigma_model / (sqrt(2) x the probe noise): pk-pk's noise
  int bins_above = 0;       // bins with a residual whose sigma_model exceeds that
  int bins = 0;
  SweepTarget target;
};

Spread SpreadOf(const Model& truth, double rpm0, double rpm1, double perturbation) {
  test::SynthSpec spec;
  spec.rpm0 = rpm0;
  spec.rpm1 = rpm1;
  spec.rate_rpm_per_s = 35;
  static FitSweep sweep;  // the target points into it
  sweep = test::Synthesize(truth, spec);
  FitConfig config = test::TestConfig({"e", "mu"});
  config.parameters["db"].value = truth.db;
  std::vector<FreeParameter> free;
  Spread s;
  std::string why;
  EXPECT_TRUE(FreeParameters(config, ContactLaw::kPiecewiseLinear, {sweep}, &free, &why)) << why;
  EXPECT_TRUE(MakeSweepTarget(config, ContactLaw::kPiecewiseLinear, sweep, &s.target, &why)) << why;
  std::vector<double> x;
  for (const FreeParameter& f : free) x.push_back(f.ToInternal(f.start));
  const std::vector<double> scale0 = s.target.scale, sigma0 = s.target.sigma;
  EXPECT_TRUE(ComputeReplaySpread(&s.target, free, x.data(), config.forward, 4, perturbation,
                                  &why)) << why;
  const size_t nf = s.target.features.size();
  s.bins = static_cast<int>(sweep.bins.size());
  for (size_t b = 0; b < sweep.bins.size(); ++b) {
    bool above = false;
    for (size_t i = b * nf; i < (b + 1) * nf; ++i) {
      const SweepTarget& t = s.target;
      const double noise = std::sqrt(2.0) * spec.noise_m;
      s.max_ratio = std::max(s.max_ratio, t.sigma_model[i] / noise);
      above = above || t.sigma_model[i] > noise;
      // sigma in quadrature; sqrt(weight) = scale x sigma kept.
      EXPECT_NEAR(t.sigma[i], std::hypot(t.sigma_data[i], t.sigma_model[i]), 1e-15 * t.sigma[i]);
      EXPECT_NEAR(t.scale[i] * t.sigma[i], scale0[i] * sigma0[i], 1e-12 * scale0[i] * sigma0[i]);
    }
    s.bins_above += above;
  }
  return s;
}

// The chaotic stretch of fit_cost_test (0.1 mm, db 10 um, 1500 -> 1640 rpm): some bins get a
// model-error sigma well above the probe noise's, not all of them (the measured scatter of such
// a bin is already in its data sigma; the replay's spread is the model's side of it).
TEST(ReplaySpread, ChaoticBinsGetASigmaOfTheirOwn) {
  Model truth;
  truth.db = 10e-6;
  const Spread s = SpreadOf(truth, 1500, 1640, 1e-6);
  EXPECT_GT(s.max_ratio, 3.0);
  EXPECT_GT(s.bins_above, 0);
  EXPECT_LT(s.bins_above, s.bins);
}

// A regular run (0.5 mm: no contact at all, 1300 -> 1500 rpm): the perturbation moves the
// features by ~1e-6 of themselves, far below the noise, and the sigmas stay the data's.
TEST(ReplaySpread, RegularBinsKeepTheDataSigma) {
  Model truth;
  truth.d = 0.5e-3;
  truth.db = 10e-6;
  const Spread s = SpreadOf(truth, 1300, 1500, 1e-6);
  EXPECT_EQ(s.bins_above, 0);
  EXPECT_LT(s.max_ratio, 0.05);
}

// Deterministic (fixed-seed draws): the same sigmas twice, and 0 draws turns it off.
TEST(ReplaySpread, IsDeterministicAndCanBeOff) {
  Model truth;
  truth.db = 10e-6;
  const Spread a = SpreadOf(truth, 1500, 1640, 1e-6);
  const Spread b = SpreadOf(truth, 1500, 1640, 1e-6);
  EXPECT_EQ(a.target.sigma_model, b.target.sigma_model);
  SweepTarget off = a.target;
  std::string why;
  EXPECT_TRUE(ComputeReplaySpread(&off, {}, nullptr, ForwardOptions{}, 0, 1e-6, &why));
  for (size_t i = 0; i < off.sigma.size(); ++i) {
    EXPECT_EQ(off.sigma_model[i], 0.0);
    EXPECT_NEAR(off.sigma[i], off.sigma_data[i], 1e-15 * off.sigma[i]);
  }
}

}  // namespace
}  // namespace rubid
