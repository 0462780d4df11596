// The closed-form flow of linear modes against the numerical integrator (two independent paths).
#include "rubid/simulate/linear_flow.h"

#include <gtest/gtest.h>

#include "rubid/simulate/dopri5.h"
#include "rubid/simulate/events.h"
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

// SampleRun() is Sample() with the recurrence in registers: the same numbers bit for bit, over
// more samples than an anchor holds (128) and across a change of spacing; with two rows the same
// x and y. Two flows, one sampled per call and one in runs, from the same start.
TEST(LinearFlow, SampleRunIsSampleBitForBit) {
  Model pw;
  Mode touching;
  touching.contact = true;
  for (const Mode& mode : {Mode{}, touching}) {
    LinearFlow single, run4, run2;
    for (LinearFlow* f : {&single, &run4, &run2}) {
      ASSERT_TRUE(f->Build(pw, mode));
      f->SetSpeed(RpmToRadPerSec(1600));
      f->Start(State{8e-5, 1.0001e-4, 0.02, -0.01}, 0.3);
    }
    const double dt = 2 * kPi / RpmToRadPerSec(1600) / 128;
    std::vector<double> t;
    for (int j = 0; j < 300; ++j) t.push_back(1.0 + j * dt);        // past two anchors
    for (int j = 0; j < 40; ++j) t.push_back(t.back() + 0.5 * dt);  // a new spacing
    std::vector<State> a(t.size()), b(t.size()), c(t.size());
    for (size_t j = 0; j < t.size(); ++j) a[j] = single.Sample(t[j] - 1.0);
    const int half = 170;  // two calls, the second continuing the first's recurrence
    auto put4 = [&](int j, const double* z) { b[j] = State{z[0], z[1], z[2], z[3]}; };
    run4.SampleRun<4>(t.data(), half, 1.0, put4);
    run4.SampleRun<4>(t.data() + half, static_cast<int>(t.size()) - half, 1.0,
                      [&](int j, const double* z) { put4(j + half, z); });
    run2.SampleRun<2>(t.data(), static_cast<int>(t.size()), 1.0,
                      [&](int j, const double* z) { c[j] = State{z[0], z[1], 0, 0}; });
    for (size_t j = 0; j < t.size(); ++j) {
      EXPECT_EQ(a[j].x, b[j].x) << j;
      EXPECT_EQ(a[j].y, b[j].y) << j;
      EXPECT_EQ(a[j].vx, b[j].vx) << j;
      EXPECT_EQ(a[j].vy, b[j].vy) << j;
      EXPECT_EQ(a[j].x, c[j].x) << j;
      EXPECT_EQ(a[j].y, c[j].y) << j;
    }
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

// ProvenBelow certifies that y - d (free flight) or d - y and the slip (contact) stay below
// -margin: checked densely over every certified interval, from states near and far from the
// stop. It must certify something where the stop is far (else it is useless), and never past a
// crossing.
TEST(LinearFlow, ProvenBelowHoldsOverItsWholeInterval) {
  Model m;
  const double rpm = 1450, w = RpmToRadPerSec(rpm), rev = 2 * kPi / w;
  Mode touching;
  touching.contact = true;
  long certified = 0;
  for (const Mode& mode : {Mode{}, touching}) {
    LinearFlow flow;
    ASSERT_TRUE(flow.Build(m, mode));
    flow.SetSpeed(w);
    const double chunk = std::min(flow.max_step(), rev / 8);
    for (int n = 0; n < 40; ++n) {
      // A spread of states: radius 20-180 um at eight angles, velocities from the free orbit.
      const double r = (20 + 4 * n) * 1e-6, phi = 0.7 * n;
      State s{r * std::cos(phi), r * std::sin(phi), -w * r * std::sin(phi + 0.3),
              w * r * std::cos(phi + 0.3)};
      if (mode.contact) s.y = m.d + 1e-6 * (1 + n % 5);  // in contact: inside the stop
      const double theta0 = 0.1 * n;
      flow.Start(s, theta0);
      struct Fn {
        Eigen::Vector4d a;
        double a0;
        EventKind kind;
      };
      std::vector<Fn> fns;
      for (EventKind kind : {EventKind::kContact, EventKind::kSlip}) {
        if (!EventActive(kind, m, mode)) continue;
        Fn f{Eigen::Vector4d::Zero(), 0.0, kind};
        ASSERT_TRUE(EventAffine(kind, m, mode, w, &f.a, &f.a0));
        fns.push_back(f);
      }
      for (const Fn& f : fns) {
        const double margin = 1e-13;
        const double safe = flow.ProvenBelow(f.a, f.a0, margin, chunk, 20 * rev);
        if (!(safe > 0)) continue;
        ++certified;
        const KinematicsT<double> kin{0.0, w, 0.0};
        for (int j = 0; j <= 4000; ++j) {
          const double tau = safe * j / 4000.0;
          const double g = EventFunction(f.kind, m, mode, kin, flow.At(tau));
          ASSERT_LT(g, -margin) << "n " << n << " tau " << tau << " of " << safe;
        }
      }
    }
  }
  EXPECT_GT(certified, 20);
}

// A crossing and return inside one chunk, with both ends below the stop (a test of the ends
// alone, or of their values and rates, could miss it): ProvenBelow must not certify that chunk.
// The orbit is a free one with a transient; the stop is put just below one of its peaks.
TEST(LinearFlow, ProvenBelowStopsAtACrossingAndReturnInsideAChunk) {
  Model m;
  const double w = RpmToRadPerSec(1450), rev = 2 * kPi / w;
  LinearFlow flow;
  ASSERT_TRUE(flow.Build(m, Mode{}));
  flow.SetSpeed(w);
  const double chunk = std::min(flow.max_step(), rev / 8);
  const State s0{2e-5, -6e-5, 0.03, 0.01};
  const double theta0 = 0.4;
  flow.Start(s0, theta0);
  // The highest peak of y in the first two revolutions, refined by golden section.
  double best = 0;
  for (int j = 1; j < 4000; ++j) {
    if (flow.At(j * 2 * rev / 4000).y > flow.At(best).y) best = j * 2 * rev / 4000;
  }
  double lo = best - 2 * rev / 4000, hi = best + 2 * rev / 4000;
  for (int it = 0; it < 200; ++it) {
    const double a = lo + 0.382 * (hi - lo), b = lo + 0.618 * (hi - lo);
    if (flow.At(a).y > flow.At(b).y) {
      hi = b;
    } else {
      lo = a;
    }
  }
  const double tau_p = 0.5 * (lo + hi), y_peak = flow.At(tau_p).y;
  const Eigen::Vector4d a(0, 1, 0, 0);
  for (double above : {1e-7, 1e-9, 1e-12}) {  // how far the peak reaches past the stop, m
    const double d = y_peak - above;
    for (double where : {0.5, 0.1, 0.9}) {  // the peak's place in the chunk
      const double start = tau_p - where * chunk;
      flow.Start(s0, theta0);
      LinearFlow f2 = flow;
      f2.Start(flow.At(start), theta0 + w * start);
      ASSERT_LT(f2.At(0).y, d);
      ASSERT_LT(f2.At(chunk).y, d);
      ASSERT_GT(f2.At(where * chunk).y, d);
      EXPECT_EQ(f2.ProvenBelow(a, -d, 1e-13, chunk, 10 * rev), 0.0) << above << " " << where;
      // Started three chunks earlier, it stops before the peak's chunk.
      f2.Start(flow.At(start - 3 * chunk), theta0 + w * (start - 3 * chunk));
      EXPECT_LE(f2.ProvenBelow(a, -d, 1e-13, chunk, 10 * rev), 3 * chunk) << above;
    }
  }
}

// Continue(tau) moves the segment's start onto At(tau) bit for bit, samples carry on across it
// (still the exact flow), and AtWithRate's rate is the model's derivative.
TEST(LinearFlow, ContinueAndRateAreTheSameFlow) {
  Model m;
  Mode touching;
  touching.contact = true;
  const double rpm = 1700, w = RpmToRadPerSec(rpm);
  const SpeedProfile profile = SpeedProfile::Constant(rpm);
  for (const Mode& mode : {Mode{}, touching}) {
    LinearFlow flow, ref;
    ASSERT_TRUE(flow.Build(m, mode));
    ASSERT_TRUE(ref.Build(m, mode));
    flow.SetSpeed(w);
    ref.SetSpeed(w);
    const State s{8e-5, 1.0001e-4, 0.02, -0.01};
    const double theta0 = 0.3, t0 = theta0 / w, h = 0.8 * flow.max_step();
    const double dt = 2 * kPi / w / 128;
    flow.Start(s, theta0);
    ref.Start(s, theta0);
    double t = 0;  // segment start, relative to t0
    int j = 0;
    const int steps = static_cast<int>(std::ceil(16 * dt / h));  // about 16 samples
    for (int step = 0; step < steps; ++step) {
      State rate;
      const State end = flow.AtWithRate(h, &rate);
      const State f = Derivative(m, mode, Kinematics(profile, t0 + t + h), end);
      const double vs = std::hypot(f.vx, f.vy);
      EXPECT_NEAR(rate.x, f.x, 1e-13 * std::hypot(f.x, f.y));
      EXPECT_NEAR(rate.vx, f.vx, 1e-10 * vs);
      EXPECT_NEAR(rate.vy, f.vy, 1e-10 * vs);
      for (; (j + 0.5) * dt <= t + h; ++j) {  // samples of this segment, on the global grid
        const State a = flow.Sample((j + 0.5) * dt - t), b = ref.At((j + 0.5) * dt);
        const double scale = std::hypot(b.x, b.y), vscale = std::hypot(b.vx, b.vy);
        EXPECT_NEAR(a.x, b.x, 1e-12 * scale) << step << " " << j;
        EXPECT_NEAR(a.y, b.y, 1e-12 * scale) << step << " " << j;
        EXPECT_NEAR(a.vy, b.vy, 1e-12 * vscale) << step << " " << j;
      }
      flow.Continue(h);
      t += h;
      const State z0 = flow.At(0.0);
      EXPECT_EQ(z0.x, end.x);
      EXPECT_EQ(z0.y, end.y);
      EXPECT_EQ(z0.vx, end.vx);
      EXPECT_EQ(z0.vy, end.vy);
    }
    EXPECT_GT(j, 10);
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
