// The closed-form flow of linear modes against the numerical integrator (two independent paths).
#include "rubid/simulate/linear_flow.h"

#include <gtest/gtest.h>

#include "rubid/simulate/dopri5.h"
#include "rubid/simulate/sweep.h"
#include "test_support.h"

namespace rubid {
namespace {

// Free flight, piecewise-linear contact (both slip signs) and the inside of the dead band: the
// closed form and Dormand-Prince at rtol 1e-13 agree to 1e-9 relative after a revolution.
TEST(LinearFlow, AgreesWithNumericalIntegration) {
  struct Case {
    Model model;
    Mode mode;
    State s0;
  };
  std::vector<Case> cases;
  Model pw;
  pw.d = 1e-4;
  cases.push_back({pw, Mode{}, State{1e-4, -5e-5, 0.01, 0.02}});
  Mode touching;
  touching.contact = true;
  cases.push_back({pw, touching, State{1e-5, 1.0001e-4, 0.01, 0.0}});
  touching.slip_sign = 1;
  cases.push_back({pw, touching, State{1e-5, 1.0001e-4, 0.01, 0.0}});
  Model db = pw;
  db.db = 30e-6;
  Mode inside;
  inside.outside_deadband = false;
  cases.push_back({db, inside, State{1e-6, 2e-6, 0.01, -0.02}});
  for (const auto& c : cases) {
    const double rpm = 1600, w = RpmToRadPerSec(rpm), tau = 60.0 / rpm;
    LinearFlow flow;
    ASSERT_TRUE(flow.Build(c.model, c.mode));
    flow.SetSpeed(w);
    flow.Start(c.s0, 0.3);
    const State exact = flow.At(tau);
    // Numerically, in the same mode, with events switched off by a profile that starts at 0.3 rad.
    IntegratorOptions opt;
    opt.rtol = 1e-13;
    opt.atol_position = 1e-22;
    opt.atol_velocity = 1e-20;
    opt.closed_form = false;
    const SpeedProfile profile = SpeedProfile::Constant(rpm);
    const double t0 = 0.3 / w;
    StateT<double> s = c.s0;
    StateT<double> f = Derivative(c.model, c.mode, Kinematics(profile, t0), s);
    double t = t0;
    const int n = 32000;
    for (int i = 0; i < n; ++i) {  // fixed small steps: no event logic, no mode changes
      const auto r = DormandPrinceStep(c.model, c.mode, profile, t, s, f, tau / n, opt.rtol,
                                       opt.atol_position, opt.atol_velocity);
      s = r.s1;
      f = r.f1;
      t += tau / n;
    }
    const double scale = std::abs(exact.x) + std::abs(exact.y);
    const double vscale = std::abs(exact.vx) + std::abs(exact.vy);
    EXPECT_NEAR(exact.x, s.x, 1e-9 * scale);
    EXPECT_NEAR(exact.y, s.y, 1e-9 * scale);
    EXPECT_NEAR(exact.vx, s.vx, 1e-9 * vscale);
    EXPECT_NEAR(exact.vy, s.vy, 1e-9 * vscale);
  }
}

TEST(LinearFlow, RefusesNonlinearModes) {
  Model db;
  db.db = 30e-6;
  LinearFlow flow;
  EXPECT_FALSE(flow.Build(db, Mode{}));  // outside a non-zero dead band
  Model hc;
  hc.law = ContactLaw::kHuntCrossley;
  Mode c;
  c.contact = true;
  EXPECT_FALSE(flow.Build(hc, c));
  Model rb;
  rb.law = ContactLaw::kRebound;
  Mode stuck;
  stuck.stuck = true;
  EXPECT_FALSE(flow.Build(rb, stuck));
}

// Whole sweeps through both paths: closed form and numerical agree on every periodic speed.
TEST(LinearFlow, SweepAgreesWithNumericalPath) {
  Model m;
  m.d = 1e-4;
  for (double rpm : {1300.0, 1700.0, 1900.0}) {
    IntegratorOptions a, b;
    b.closed_form = false;
    b.rtol = 1e-12;
    const auto ra = test::RunConstant(m, rpm, State{}, 200, 12, 256, a);
    const auto rb = test::RunConstant(m, rpm, State{}, 200, 12, 256, b);
    ASSERT_TRUE(ra.status.ok && rb.status.ok);
    EXPECT_GT(ra.stats.closed_form_steps, ra.stats.steps / 2);
    EXPECT_EQ(rb.stats.closed_form_steps, 0);
    EXPECT_NEAR(test::PkPk(ra.x) / test::PkPk(rb.x), 1.0, 1e-8) << rpm;
    EXPECT_NEAR(test::PkPk(ra.y) / test::PkPk(rb.y), 1.0, 1e-8) << rpm;
  }
}

// Sample() steps the last sample by cached exponentials, and keeps the spacing's across Start()
// (the next segment) but not SetSpeed(): every sample must still be the exact flow At(tau),
// and At(0) the start.
TEST(LinearFlow, SamplesAreTheExactFlowAcrossSegments) {
  Model pw;
  Mode touching;
  touching.contact = true;
  for (const Mode& mode : {Mode{}, touching}) {
    LinearFlow flow, ref;
    ASSERT_TRUE(flow.Build(pw, mode));
    ASSERT_TRUE(ref.Build(pw, mode));
    const double dt = 2 * kPi / RpmToRadPerSec(1700) / 128;  // kept when the speed changes
    State s{8e-5, 1.0001e-4, 0.02, -0.01};
    double theta = 0.3, w = 0;
    for (int segment = 0; segment < 4; ++segment) {
      if (segment % 2 == 0) {  // a new speed every other segment: SetSpeed forgets the spacing
        w = RpmToRadPerSec(segment == 0 ? 1700 : 1900);
        flow.SetSpeed(w);
        ref.SetSpeed(w);
      }
      flow.Start(s, theta);
      ref.Start(s, theta);
      const State z0 = ref.At(0.0);
      EXPECT_NEAR(z0.x, s.x, 1e-15 * std::abs(s.x) + 1e-20);
      EXPECT_NEAR(z0.vy, s.vy, 1e-13 * std::abs(s.vx) + 1e-18);
      const double offset = 0.37 * dt * (segment + 1);  // samples off the segment's start
      for (int j = 0; j < 16; ++j) {
        const double tau = offset + j * dt;
        const State a = flow.Sample(tau), b = ref.At(tau);
        const double scale = std::hypot(b.x, b.y), vscale = std::hypot(b.vx, b.vy);
        EXPECT_NEAR(a.x, b.x, 1e-12 * scale) << segment << " " << j;
        EXPECT_NEAR(a.y, b.y, 1e-12 * scale) << segment << " " << j;
        EXPECT_NEAR(a.vx, b.vx, 1e-12 * vscale) << segment << " " << j;
      }
      s = ref.At(offset + 16 * dt);
      theta += w * (offset + 16 * dt);
    }
  }
}

// A stepped sweep at db = 0 (all closed form, the benchmark's case) against the numerical path
// at rtol 1e-12: pk-pk agrees to 1e-9 at every hold, up and down, away from the non-periodic
// band (1370-1580 rpm, where rounding picks the attractor: docs/performance.md).
TEST(LinearFlow, SteppedSweepAgreesWithNumericalPath) {
  Model m;
  const std::vector<double> speeds = {1000, 1200, 1700, 2000, 2200, 2000, 1700, 1650, 1200, 1000};
  std::vector<SweepPoint> got[2];
  SimulationStats stats[2];
  for (int k = 0; k < 2; ++k) {
    SweepOptions o;
    o.settle_revs = 100;
    o.measure_revs = 20;
    o.integrator.closed_form = k == 0;
    o.integrator.rtol = k == 0 ? 1e-9 : 1e-12;  // the closed form's accuracy needs no rtol
    Phase phase;
    phase.s = LinearSteadyState(m, RpmToRadPerSec(speeds[0]), 0.0);
    phase.mode = ConsistentMode(m, SpeedProfile::Constant(speeds[0]), 0.0, phase.s);
    const SimulationStatus st = SteppedSweep(m, speeds, o, &phase, &got[k], &stats[k]);
    ASSERT_TRUE(st.ok) << st.message;
  }
  EXPECT_EQ(stats[0].closed_form_steps, stats[0].steps);
  EXPECT_GT(stats[0].events, 0);
  for (size_t i = 0; i < speeds.size(); ++i) {
    EXPECT_NEAR(got[0][i].features.pp_x / got[1][i].features.pp_x, 1.0, 1e-9) << speeds[i];
    EXPECT_NEAR(got[0][i].features.pp_y / got[1][i].features.pp_y, 1.0, 1e-9) << speeds[i];
  }
}

}  // namespace
}  // namespace rubid
