// A simulated sweep's pk-pk from the trajectory's true extremes: against the analytic Jeffcott
// amplitude, the rigid stop of the rebound law, a tight-tolerance reference, the numerical path
// against the closed form, and independent of how densely the revolutions are sampled.
#include "rubid/simulate/extrema.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "rubid/simulate/sweep.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

Features OneHold(const Model& m, double rpm, int spr, const IntegratorOptions& integrator = {},
                 bool exact = true) {
  SweepOptions o;
  o.settle_revs = 100;
  o.measure_revs = 12;
  o.samples_per_rev = spr;
  o.integrator = integrator;
  o.exact_peaks = exact;
  Phase ph;
  EXPECT_TRUE(Settle(m, rpm, StartState::kRest, 0, o.integrator, &ph).ok);
  std::vector<SweepPoint> pts;
  const SimulationStatus st = SteppedSweep(m, {rpm}, o, &ph, &pts);
  EXPECT_TRUE(st.ok) << st.message;
  return pts.empty() ? Features{} : pts.front().features;
}

// No contact, started on the steady state: the extremes are the Jeffcott orbit's, whatever the
// sampling, even at 8 samples a revolution (where the sampled pk-pk is up to 8 % low).
TEST(Extrema, LinearRotorGivesTheJeffcottAmplitudeAtAnySampling) {
  Model m;
  m.d = 5e-3;
  m.beta = 0.3;  // extremes between the samples
  int off = 0;    // speeds where the samples alone miss the amplitude by over 0.1 %
  for (double rpm : {900.0, 1500.0, 1650.0, 2400.0}) {
    SweepOptions o;
    o.settle_revs = 0;
    o.measure_revs = 6;
    o.samples_per_rev = 8;
    Phase ph;
    ASSERT_TRUE(Settle(m, rpm, StartState::kLinear, 0, o.integrator, &ph).ok);
    std::vector<SweepPoint> pts;
    ASSERT_TRUE(SteppedSweep(m, {rpm}, o, &ph, &pts).ok);
    const double truth = LinearSteadyPkPk(m, RpmToRadPerSec(rpm));
    EXPECT_NEAR(pts[0].features.pp_x / truth, 1.0, 1e-9) << rpm;
    EXPECT_NEAR(pts[0].features.pp_y / truth, 1.0, 1e-9) << rpm;
    o.exact_peaks = false;
    ASSERT_TRUE(Settle(m, rpm, StartState::kLinear, 0, o.integrator, &ph).ok);
    pts.clear();
    ASSERT_TRUE(SteppedSweep(m, {rpm}, o, &ph, &pts).ok);
    EXPECT_LE(pts[0].features.pp_x, (1 + 1e-12) * truth) << rpm;
    if (pts[0].features.pp_x < (1 - 1e-3) * truth) ++off;
  }
  EXPECT_GE(off, 2);
}

// The paper's case (d = 0.1 mm) in its rubbing band: the contact peak is sharp, so sampled
// pk-pk rises with the sampling toward the true one, which does not move.
TEST(Extrema, RubbingPkPkDoesNotDependOnSamplesPerRev) {
  const Model m;
  const Features f128 = OneHold(m, 1440, 128);
  const Features f4096 = OneHold(m, 1440, 4096);
  const Features s128 = OneHold(m, 1440, 128, {}, false);
  const Features s4096 = OneHold(m, 1440, 4096, {}, false);
  EXPECT_NEAR(f128.pp_y / f4096.pp_y, 1.0, 1e-9);
  EXPECT_NEAR(f128.pp_x / f4096.pp_x, 1.0, 1e-9);
  EXPECT_LT(s128.pp_y, s4096.pp_y);
  EXPECT_LE(s4096.pp_y, f4096.pp_y * (1 + 1e-12));
  EXPECT_LT(f4096.pp_y - s4096.pp_y, 0.01 * (f4096.pp_y - s128.pp_y));
  EXPECT_GT((f128.pp_y - s128.pp_y) / f128.pp_y, 1e-3);  // the 0.27 % the issue measured
}

// Two independent paths to the same extremes: closed-form steps with their exact flow, against
// Dormand-Prince steps with their Hermite interpolant; and a looser tolerance against 1e-13.
TEST(Extrema, ClosedFormAndNumericalStepsAgree) {
  const Model m;
  IntegratorOptions numeric;
  numeric.closed_form = false;
  IntegratorOptions tight = numeric;
  tight.rtol = 1e-13;
  const Features closed = OneHold(m, 1440, 64);
  const Features dp = OneHold(m, 1440, 64, numeric);
  const Features ref = OneHold(m, 1440, 64, tight);
  EXPECT_NEAR(closed.pp_y / ref.pp_y, 1.0, 1e-8);
  EXPECT_NEAR(closed.pp_x / ref.pp_x, 1.0, 1e-8);
  EXPECT_NEAR(dp.pp_y / ref.pp_y, 1.0, 1e-8);
  EXPECT_NEAR(dp.pp_x / ref.pp_x, 1.0, 1e-8);
}

// Eq. (4): the stop is rigid, so an impacting orbit's highest point is the clearance itself.
TEST(Extrema, ReboundOrbitReachesTheStopExactly) {
  Model m;
  m.law = ContactLaw::kRebound;
  const double rpm = 1500;
  Phase ph;
  IntegratorOptions opt;
  ASSERT_TRUE(Settle(m, rpm, StartState::kRest, 100, opt, &ph).ok);
  SynchronousRecord rec;
  SimulationStats stats;
  Extrema e;
  ASSERT_TRUE(SampleRevolutions(m, SpeedProfile::Constant(rpm), opt, &ph, 0, 6, 128, &rec,
                                &stats, &e).ok);
  ASSERT_GT(stats.impacts, 0);
  EXPECT_NEAR(e.max_y / m.d, 1.0, 1e-12);
  double sampled = -HUGE_VAL;
  for (double y : rec.y) sampled = std::max(sampled, y);
  EXPECT_LT(sampled, e.max_y);
}

// With a bearing clearance the outer region integrates numerically: still independent of the
// sampling.
TEST(Extrema, DeadBandPkPkDoesNotDependOnSamplesPerRev) {
  Model m;
  m.db = 20e-6;
  m.d = 0.2e-3;
  m.mu = 0.2;
  const Features a = OneHold(m, 1600, 32);
  const Features b = OneHold(m, 1600, 1024);
  EXPECT_NEAR(a.pp_y / b.pp_y, 1.0, 1e-9);
  EXPECT_NEAR(a.pp_x / b.pp_x, 1.0, 1e-9);
}

}  // namespace
}  // namespace rubid
