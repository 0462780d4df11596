// Sweeps against the paper's findings as the model gives them (independent simulator figures in
// the issue): the jump and its hysteresis, the effects of friction and contact stiffness, the
// period-2 subharmonic, flattened orbits, and run-ups against stepped sweeps.
#include "rubid/simulate/sweep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rubid/util/units.h"

namespace rubid {
namespace {

std::vector<double> Speeds(double from, double to, double step) {
  std::vector<double> v;
  const int n = static_cast<int>(std::lround(std::abs(to - from) / step));
  for (int i = 0; i <= n; ++i) v.push_back(from + (to > from ? 1 : -1) * step * i);
  return v;
}

std::vector<SweepPoint> FromRest(const Model& m, const std::vector<double>& speeds,
                                 const SweepOptions& o) {
  Phase ph;
  EXPECT_TRUE(Settle(m, speeds.front(), StartState::kRest, 0, o.integrator, &ph).ok);
  std::vector<SweepPoint> pts;
  const auto st = SteppedSweep(m, speeds, o, &ph, &pts);
  EXPECT_TRUE(st.ok) << st.message;
  return pts;
}

// d = 0.5 mm: the up-sweep from rest at 1400 rpm stays on the high (rubbing) branch up to 2000
// rpm, the down-sweep from rest at 2000 rpm on the low one down to ~1650 rpm — the jump.
// Independent simulator: band ~1650-2000 rpm, pp_y 1000-1170 um up, 200-590 um down.
TEST(Sweep, JumpAndHysteresisAtHalfMillimetre) {
  Model m;
  m.d = 0.5e-3;
  SweepOptions o;
  o.settle_revs = 100;
  o.measure_revs = 24;
  o.samples_per_rev = 128;
  const auto up = FromRest(m, Speeds(1400, 2000, 20), o);
  auto down = FromRest(m, Speeds(2000, 1400, 20), o);
  std::reverse(down.begin(), down.end());
  ASSERT_EQ(up.size(), down.size());
  for (size_t i = 0; i < up.size(); ++i) {
    const auto &u = up[i].features, &d = down[i].features;
    ASSERT_EQ(u.speed_rpm, d.speed_rpm);
    if (u.speed_rpm < 1550) {
      EXPECT_NEAR(u.pp_y / d.pp_y, 1.0, 1e-3) << u.speed_rpm;
      EXPECT_NEAR(u.pp_x / d.pp_x, 1.0, 1e-3) << u.speed_rpm;
    }
    if (u.speed_rpm >= 1700) {  // inside the band: two branches
      EXPECT_GT(u.pp_y * 1e6, 1000) << u.speed_rpm;
      EXPECT_LT(u.pp_y * 1e6, 1175) << u.speed_rpm;
      EXPECT_GT(d.pp_y * 1e6, 195) << u.speed_rpm;
      EXPECT_LT(d.pp_y * 1e6, 595) << u.speed_rpm;
      EXPECT_GT(u.pp_y, 1.5 * d.pp_y) << u.speed_rpm;
    }
  }
}

// Conclusion 4 as the model gives it (d = 0.1 mm, each speed from rest, 1600-1900 rpm):
// friction mostly moves x, contact stiffness mostly y — small effects the fit must resolve.
TEST(Sweep, FrictionMovesXStiffnessMovesY) {
  SweepOptions o;
  o.settle_revs = 300;
  o.measure_revs = 48;
  for (double rpm : {1600.0, 1700.0, 1800.0, 1900.0}) {
    auto run = [&](double mu, double kc) {
      Model m;
      m.d = 1e-4;
      m.mu = mu;
      m.Kc = kc * m.k;
      return FromRest(m, {rpm}, o)[0].features;
    };
    const Features mu0 = run(0.0, 2000), mu2 = run(0.2, 2000);
    const Features k1 = run(0.1, 1000), k4 = run(0.1, 4000);
    // Measured: pp_x +0.9 % to +5.2 %, pp_y within 0.01 %.
    EXPECT_GT(mu2.pp_x / mu0.pp_x - 1, 0.005) << rpm;
    EXPECT_LT(mu2.pp_x / mu0.pp_x - 1, 0.06) << rpm;
    EXPECT_LT(std::abs(mu2.pp_y / mu0.pp_y - 1), 0.02) << rpm;
    // Measured: pp_x within 0.04 %, pp_y -1.2 % to -2.4 %.
    EXPECT_LT(std::abs(k4.pp_x / k1.pp_x - 1), 0.002) << rpm;
    EXPECT_LT(k4.pp_y / k1.pp_y - 1, -0.01) << rpm;
    EXPECT_GT(k4.pp_y / k1.pp_y - 1, -0.025) << rpm;
  }
}

// e = 0.06 mm: one contact every two revolutions (period 2, Choi 2000) from 1400 to 1525 rpm,
// not periodic at 1550-1575, period 1 from 1600 (independent simulator: period 2 up to ~1525,
// then period 4 and non-periodic, period 1 above ~1600).
TEST(Sweep, PeriodTwoSubharmonicWithLargerUnbalance) {
  Model m;
  m.d = 1e-4;
  m.e = 0.06e-3;
  SweepOptions o;
  o.settle_revs = 152;
  o.measure_revs = 48;
  const auto pts = FromRest(m, Speeds(1300, 1700, 25), o);
  for (const auto& p : pts) {
    const auto& f = p.features;
    const long rpm = std::lround(f.speed_rpm);
    if (rpm >= 1400 && rpm <= 1525) {
      EXPECT_EQ(f.period, 2) << f.speed_rpm;
      EXPECT_GT(f.amp_half_y, 0.1 * f.amp_1x_y) << f.speed_rpm;  // a strong 1/2X
    } else if (rpm > 1525 && rpm < 1600) {
      EXPECT_NE(f.period, 1) << f.speed_rpm;
      EXPECT_NE(f.period, 2) << f.speed_rpm;
    } else if (rpm >= 1600) {
      EXPECT_EQ(f.period, 1) << f.speed_rpm;
      EXPECT_LT(f.amp_half_y, 1e-9) << f.speed_rpm;
    }
  }
}

// Orbits at contact speeds are flattened at y = d: y exceeds d by no more than the penetration
// Kc allows — a mass m arriving at speed v on a spring Kc preloaded by F goes v sqrt(m/Kc) + F/Kc
// deep — while the free orbit at that speed would reach well beyond d.
TEST(Sweep, OrbitsFlattenAtTheProtrusion) {
  Model m;
  m.d = 1e-4;
  SweepOptions o;
  o.settle_revs = 100;
  o.measure_revs = 6;
  o.keep_records = true;
  for (double rpm : {1600.0, 1800.0}) {
    const auto pts = FromRest(m, {rpm}, o);
    const auto& rec = pts[0].record;
    const double ymax = *std::max_element(rec.y.begin(), rec.y.end());
    const double w = RpmToRadPerSec(rpm);
    double rmax = 0;
    for (size_t i = 0; i < rec.x.size(); ++i) rmax = std::max(rmax, std::hypot(rec.x[i], rec.y[i]));
    const double v = w * rmax;  // fastest the shaft can arrive
    const double preload = m.k * rmax + m.m * m.e * w * w;
    EXPECT_GT(ymax, m.d) << rpm;  // it does touch
    EXPECT_LT(ymax - m.d, v * std::sqrt(m.m / m.Kc) + preload / m.Kc) << rpm;
    EXPECT_GT(0.5 * LinearSteadyPkPk(m, w), 1.4 * ymax) << rpm;  // the free orbit is cut
  }
}

// A slow run-up passes through the same responses as the stepped sweep away from the jump. The
// 1X amplitude averages a bin (pk-pk would take its largest revolution: +2.6 % over a 10 rpm bin
// at 1300 rpm, where the response grows 0.5 %/rpm).
TEST(Sweep, SlowRunUpApproachesSteppedSweep) {
  Model m;
  m.d = 0.5e-3;
  SweepOptions o;
  o.bin_rpm = 10;
  o.samples_per_rev = 64;
  const double rate = 5.0;  // rpm/s
  const SpeedProfile ramp = SpeedProfile::Ramp(1300, rate, 300.0 / rate);
  std::vector<SweepPoint> run;
  const auto st = ContinuousSweep(m, ramp, 300.0 / rate, StartState::kLinear, 100, o, &run);
  ASSERT_TRUE(st.ok) << st.message;
  ASSERT_GT(run.size(), 20u);
  SweepOptions so;
  so.settle_revs = 300;
  so.measure_revs = 12;
  int compared = 0;
  for (const auto& p : run) {
    const double rpm = p.features.speed_rpm;
    if (rpm > 1450) continue;  // below the resonance, away from the jump
    const auto step = FromRest(m, {rpm}, so);
    EXPECT_NEAR(p.features.amp_1x_y / step[0].features.amp_1x_y, 1.0, 0.01) << rpm;
    ++compared;
  }
  EXPECT_GE(compared, 5);
}

TEST(Sweep, BinsGroupRevolutionsBySpeed) {
  std::vector<double> marks{0.0};
  for (int i = 0; i < 100; ++i) marks.push_back(marks.back() + 60.0 / (1000.0 + 2.0 * i));
  const RevolutionBins bins = BinRevolutions(marks, 10.0, 3);
  ASSERT_FALSE(bins.first.empty());
  int total = 0;
  for (size_t b = 0; b < bins.first.size(); ++b) {
    EXPECT_GE(bins.count[b], 3);
    if (b > 0) EXPECT_EQ(bins.first[b], bins.first[b - 1] + bins.count[b - 1]);
    total += bins.count[b];
  }
  EXPECT_LE(total, 100);
  EXPECT_GE(total, 90);
}

}  // namespace
}  // namespace rubid
