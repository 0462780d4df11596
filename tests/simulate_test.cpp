// The event-located simulator against analytic solutions, limits and conservation.
#include "rubid/simulate/simulate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "rubid/model/dynamics.h"
#include "rubid/simulate/events.h"
#include "test_support.h"

namespace rubid {
namespace {

using test::PkPk;
using test::RunConstant;

// Free rotor (no contact, db = 0): the steady pk-pk from rest is Jeffcott's
// 2 m e w^2 / |k - m w^2 + i c w|.
TEST(Simulate, FreeRotorMatchesJeffcott) {
  Model model;
  model.d = 0.5;  // never touched
  for (double rpm : {1000.0, 1597.0, 2200.0}) {
    const auto run = RunConstant(model, rpm, State{}, 300, 50, 1024);
    ASSERT_TRUE(run.status.ok) << run.status.message;
    const double expect = LinearSteadyPkPk(model, RpmToRadPerSec(rpm));
    EXPECT_NEAR(PkPk(run.x) / expect, 1.0, 1e-7) << rpm << " rpm";
    EXPECT_NEAR(PkPk(run.y) / expect, 1.0, 1e-7) << rpm << " rpm";
  }
}

// Inside contact the piecewise-linear rotor at constant speed is a linear ODE with harmonic
// forcing: augmented with (cos, sin, 1) it is z' = M z, solved exactly by exp(M t). Entry and
// exit times from that closed form are the independent truth for the located events.
struct ClosedForm {
  Eigen::Matrix<double, 7, 7> M;
  ClosedForm(const Model& p, double w, bool contact) {
    M.setZero();
    const double kc = contact ? p.Kc : 0.0;
    M(0, 2) = M(1, 3) = 1.0;
    M(2, 0) = -p.k / p.m;
    M(2, 2) = -p.c / p.m;
    M(2, 4) = p.e * w * w;
    M(2, 1) = p.mu * kc / p.m;  // friction +mu N in x while the slip x' - w Rs is negative
    M(2, 6) = -p.mu * kc * p.d / p.m;
    M(3, 1) = -(p.k + kc) / p.m;
    M(3, 3) = -p.c / p.m;
    M(3, 5) = p.e * w * w;
    M(3, 6) = kc * p.d / p.m;
    M(4, 5) = -w;  // (cos wt)' = -w sin wt
    M(5, 4) = w;
  }
  Eigen::Matrix<double, 7, 1> At(const Eigen::Matrix<double, 7, 1>& z0, double t) const {
    return (M * t).exp() * z0;
  }
  // First time in (0, tmax] where y - d changes sign, by bisection on the exact solution.
  double Crossing(const Eigen::Matrix<double, 7, 1>& z0, double d, double tmax, int sign) const {
    const int n = 2000;
    double a = 0, b = -1;
    for (int i = 1; i <= n; ++i) {
      const double t = tmax * i / n;
      if (sign * (At(z0, t)(1) - d) > 0) {
        b = t;
        a = tmax * (i - 1) / n;
        break;
      }
    }
    if (b < 0) return -1;
    for (int it = 0; it < 200 && b - a > 1e-16; ++it) {
      const double m = 0.5 * (a + b);
      (sign * (At(z0, m)(1) - d) > 0 ? b : a) = m;
    }
    return 0.5 * (a + b);
  }
};

TEST(Simulate, ContactEntryAndExitMatchClosedForm) {
  Model p;
  p.d = 50e-6;  // the 1300 rpm steady orbit (radius 70 um) reaches it
  const double rpm = 1300, w = RpmToRadPerSec(rpm);
  const State s0 = LinearSteadyState(p, w, 0.0);
  IntegratorOptions opt;
  opt.rtol = 1e-12;
  opt.record_events = true;
  const auto run = RunConstant(p, rpm, s0, 0, 1, 8, opt);
  ASSERT_TRUE(run.status.ok) << run.status.message;
  ASSERT_GE(run.stats.log.size(), 2u);
  const auto& entry = run.stats.log[0];
  const auto& exit = run.stats.log[1];
  ASSERT_TRUE(entry.mode_after.contact);
  ASSERT_FALSE(exit.mode_after.contact);

  Eigen::Matrix<double, 7, 1> z;
  z << s0.x, s0.y, s0.vx, s0.vy, 1.0, 0.0, 1.0;
  const ClosedForm free(p, w, false), touching(p, w, true);
  const double t_in = free.Crossing(z, p.d, 60.0 / rpm, +1);
  EXPECT_NEAR(entry.t, t_in, 1e-12);
  Eigen::Matrix<double, 7, 1> z_in = free.At(z, t_in);
  z_in(1) = p.d;
  const double t_out = t_in + touching.Crossing(z_in, p.d, 60.0 / rpm, -1);
  EXPECT_NEAR(exit.t, t_out, 1e-12);
  EXPECT_GT(t_out - t_in, 1e-5);  // a real contact, not a graze
}

// The closed form's free flight goes in one step where the stop is provably out of reach
// (LinearFlow::ProvenBelow). Two cases that such a step must not skip, each against the
// numerical path at rtol 1e-13 (and absolute tolerances below the default 1e-15 m, which alone
// leave pk-pk 4e-9 off): the same events (to 1e-9 of their time) and the same pk-pk to 1e-9.
struct EventRun {
  test::Run run;
  std::vector<SimulationStats::Event> log;
};
EventRun RunWithEvents(const Model& m, double rpm, const State& s0, int settle, int measure,
                       bool closed_form) {
  IntegratorOptions opt;
  opt.record_events = true;
  opt.closed_form = closed_form;
  opt.rtol = closed_form ? 1e-9 : 1e-13;
  if (!closed_form) {
    opt.atol_position = 1e-18;
    opt.atol_velocity = 1e-16;
  }
  EventRun r;
  r.run = RunConstant(m, rpm, s0, settle, measure, 128, opt);
  r.log = r.run.stats.log;
  return r;
}
void ExpectSameEvents(const EventRun& a, const EventRun& b) {
  ASSERT_EQ(a.log.size(), b.log.size());
  for (size_t i = 0; i < a.log.size(); ++i) {
    EXPECT_EQ(a.log[i].kind, b.log[i].kind) << i;
    EXPECT_NEAR(a.log[i].t, b.log[i].t, 1e-9 * b.log[i].t) << i;
  }
  EXPECT_NEAR(PkPk(a.run.x) / PkPk(b.run.x), 1.0, 1e-9);
  EXPECT_NEAR(PkPk(a.run.y) / PkPk(b.run.y), 1.0, 1e-9);
}
// The speed (below the critical one) at which the Jeffcott orbit's radius is `radius`.
double RpmForRadius(const Model& m, double radius) {
  double lo = 800, hi = 1590;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (LinearSteadyPkPk(m, RpmToRadPerSec(mid)) / 2 < radius ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// From rest at the damped natural frequency, where the steady orbit's radius is 1.05 d (a small
// eccentricity): the orbit grows without beating (forcing and free motion share the frequency)
// and first reaches the stop after ~24 revolutions of free flight, barely. That free flight
// must go in long steps, and the graze must still be found.
TEST(Simulate, GrazeAfterLongFreeFlightMatchesNumericalPath) {
  Model m;
  const double wn = std::sqrt(m.k / m.m), zeta = m.c / (2 * std::sqrt(m.k * m.m));
  const double w = wn * std::sqrt(1 - zeta * zeta), rpm = RadPerSecToRpm(w);
  m.e *= 1.05 * m.d / (LinearSteadyPkPk(m, w) / 2);
  const EventRun cf = RunWithEvents(m, rpm, State{}, 80, 10, true);
  const EventRun num = RunWithEvents(m, rpm, State{}, 80, 10, false);
  ASSERT_TRUE(cf.run.status.ok && num.run.status.ok);
  ASSERT_FALSE(num.log.empty());
  const double first_rev = num.log[0].t * rpm / 60;
  EXPECT_GT(first_rev, 10) << "the first contact should come after a long free flight";
  ExpectSameEvents(cf, num);
  // Up to the first contact: fewer steps than the 1/8-revolution ones of a fixed grid.
  Phase phase;
  phase.mode = ConsistentMode(m, SpeedProfile::Constant(rpm), 0.0, phase.s);
  SimulationStats stats;
  const std::vector<double> none;
  std::vector<SampleT<double>>* no_samples = nullptr;
  ASSERT_TRUE(Advance(m, SpeedProfile::Constant(rpm), IntegratorOptions{}, &phase,
                      0.999 * num.log[0].t, none, no_samples, &stats).ok);
  EXPECT_EQ(stats.events, 0);
  EXPECT_LT(stats.steps, 4 * first_rev);
}

// From the steady orbit whose radius is d (1 + 1e-4) the rotor touches the stop for about 0.3 ms
// a revolution, for ten revolutions (the touches take the energy that kept it there): in and
// out inside one of the closed form's 1/8-revolution chunks, both ends of it clear of the stop.
// Each touch must be found, as the numerical path finds it.
TEST(Simulate, TouchInsideOneChunkMatchesNumericalPath) {
  Model m;
  for (double above : {1e-4, 1e-2}) {
    const double rpm = RpmForRadius(m, (1 + above) * m.d);
    const State s0 = LinearSteadyState(m, RpmToRadPerSec(rpm), 0.0);
    const EventRun cf = RunWithEvents(m, rpm, s0, 20, 10, true);
    const EventRun num = RunWithEvents(m, rpm, s0, 20, 10, false);
    ASSERT_TRUE(cf.run.status.ok && num.run.status.ok);
    EXPECT_GE(num.log.size(), 2u * 10) << above;  // in and out, ten revolutions
    ExpectSameEvents(cf, num);
  }
}

// Elastic impacts (nu = 1) of an undamped, unforced rotor keep 0.5 m v^2 + 0.5 k r^2.
TEST(Simulate, ElasticReboundKeepsEnergy) {
  Model p;
  p.law = ContactLaw::kRebound;
  p.nu = 1.0;
  p.c = 0.0;
  p.e = 0.0;
  p.d = 40e-6;
  const State s0{0.0, 0.0, 0.01, 0.012};
  auto energy = [&](const State& s) {
    return 0.5 * p.m * (s.vx * s.vx + s.vy * s.vy) + 0.5 * p.k * (s.x * s.x + s.y * s.y);
  };
  IntegratorOptions opt;
  opt.rtol = 1e-13;  // the integrator's own drift is then ~5e-12 over these 40 revolutions
  opt.atol_position = 1e-22;
  opt.atol_velocity = 1e-20;
  const auto run = RunConstant(p, 1500, s0, 40, 0, 1, opt);
  ASSERT_TRUE(run.status.ok) << run.status.message;
  EXPECT_GT(run.stats.impacts, 20);
  EXPECT_NEAR(energy(run.end.s) / energy(s0), 1.0, 1e-10);
}

// nu = 0: the first impact sticks the shaft on the stop (y = d, y' = 0), and it leaves again
// when the unbalance turns the stop load negative. Sticking needs m e w^2 > k d: at 1300 rpm
// (0.83 N) a 10 um clearance (0.35 N) allows it.
TEST(Simulate, PlasticReboundSticksThenReleases) {
  Model p;
  p.law = ContactLaw::kRebound;
  p.nu = 0.0;
  p.d = 10e-6;
  const double rpm = 1300;
  IntegratorOptions opt;
  opt.record_events = true;
  const auto run = RunConstant(p, rpm, LinearSteadyState(p, RpmToRadPerSec(rpm), 0.0), 0, 3, 512,
                               opt);
  ASSERT_TRUE(run.status.ok) << run.status.message;
  int sticks = 0, releases = 0;
  for (const auto& ev : run.stats.log) {
    sticks += ev.kind == static_cast<int>(EventKind::kContact) && ev.mode_after.stuck;
    releases += ev.kind == static_cast<int>(EventKind::kRelease);
  }
  EXPECT_GE(sticks, 2);
  EXPECT_GE(releases, 2);
  long on_stop = 0;
  for (size_t i = 0; i < run.y.size(); ++i) {
    EXPECT_LE(run.y[i], p.d * (1 + 1e-12));
    on_stop += std::abs(run.y[i] - p.d) < 1e-18 && run.vy[i] == 0.0;
  }
  EXPECT_GT(on_stop, 10);                           // rests on the stop for a while ...
  EXPECT_LT(*std::min_element(run.y.begin(), run.y.end()), 0.0);  // ... and leaves it
}

// Impacts that accumulate (small nu, unbalance pressing up) end in sticking, not in an endless
// chain of ever smaller bounces: the event count stays small.
TEST(Simulate, AccumulatingImpactsEndInSticking) {
  Model p;
  p.law = ContactLaw::kRebound;
  p.nu = 0.5;
  p.d = 10e-6;
  const double rpm = 1300;
  const auto run = RunConstant(p, rpm, LinearSteadyState(p, RpmToRadPerSec(rpm), 0.0), 0, 20, 4);
  ASSERT_TRUE(run.status.ok) << run.status.message;
  EXPECT_GT(run.stats.impacts, 20);
  EXPECT_LT(run.stats.events, 20 * 40);
}

// As Kc grows, an undamped piecewise-linear contact becomes an elastic impact: the state after a
// few contacts approaches the rebound law with nu = 1 (contact time ~ pi sqrt(m / Kc)).
TEST(Simulate, StiffContactApproachesElasticRebound) {
  Model pw;
  pw.mu = 0.0;
  pw.d = 60e-6;
  Model rb = pw;
  rb.law = ContactLaw::kRebound;
  rb.nu = 1.0;
  const double rpm = 1300;
  const State s0 = LinearSteadyState(pw, RpmToRadPerSec(rpm), 0.0);
  IntegratorOptions opt;
  opt.rtol = 1e-11;
  const auto ref = RunConstant(rb, rpm, s0, 3, 0, 1, opt);
  ASSERT_TRUE(ref.status.ok) << ref.status.message;
  std::vector<double> err;
  for (double factor : {1e3, 1e5, 1e7}) {
    pw.Kc = factor * pw.k;
    const auto run = RunConstant(pw, rpm, s0, 3, 0, 1, opt);
    ASSERT_TRUE(run.status.ok) << run.status.message;
    err.push_back(std::hypot(run.end.s.x - ref.end.s.x, run.end.s.y - ref.end.s.y));
  }
  // Error shrinks at least like the contact time, sqrt(1/Kc): 10x per 100x of Kc. At 1e7 k the
  // contact lasts pi sqrt(m/Kc) = 6 us, i.e. 60 nm of travel at the 10 mm/s impact speed.
  EXPECT_LT(err[1], err[0] / 8);
  EXPECT_LT(err[2], err[1] / 8);
  EXPECT_LT(err[2], 2e-3 * pw.d);
}

// Halving the tolerance moves pk-pk by far less than the tolerance the fit works to (1e-6).
TEST(Simulate, HalvingToleranceChangesPkPkLittle) {
  Model p;
  p.d = 1e-4;
  p.db = 30e-6;
  for (double rpm : {1300.0, 1700.0}) {
    IntegratorOptions a, b;
    a.rtol = 1e-9;
    b.rtol = 0.5e-9;
    const State s0 = LinearSteadyState(p, RpmToRadPerSec(rpm), 0.0);
    const auto ra = RunConstant(p, rpm, s0, 20, 10, 512, a);
    const auto rb = RunConstant(p, rpm, s0, 20, 10, 512, b);
    ASSERT_TRUE(ra.status.ok && rb.status.ok);
    EXPECT_NEAR(PkPk(ra.x) / PkPk(rb.x), 1.0, 1e-6) << rpm;
    EXPECT_NEAR(PkPk(ra.y) / PkPk(rb.y), 1.0, 1e-6) << rpm;
  }
}

// Friction opposes the slip x' - w Rs; with rotation from +x to +y that slip is negative at the
// top, so friction pushes the shaft toward +x: the orbit centre moves to +x with mu.
TEST(Simulate, FrictionPushesTowardPlusX) {
  Model p;
  p.d = 1e-4;
  const double rpm = 1700;
  auto mean_x = [&](double mu) {
    p.mu = mu;
    const auto run = RunConstant(p, rpm, State{}, 200, 20, 64);
    EXPECT_TRUE(run.status.ok);
    double m = 0;
    for (double v : run.x) m += v;
    return m / run.x.size();
  };
  EXPECT_GT(mean_x(0.2), mean_x(0.0) + 1e-6);
}

// The Hunt-Crossley impact's restitution is 1 - alpha v_impact to first order in alpha v.
TEST(Simulate, HuntCrossleyRestitution) {
  Model p;
  p.law = ContactLaw::kHuntCrossley;
  p.c = 0.0;
  p.e = 0.0;
  p.mu = 0.0;
  p.k = 1.0;  // a soft shaft, so that the impact is nearly a free collision with the stop
  p.d = 20e-6;
  p.hc_alpha = 0.5;
  const double v_in = 0.05;
  const SpeedProfile profile = SpeedProfile::Constant(1500);
  IntegratorOptions opt;
  opt.record_events = true;
  Phase ph;
  ph.s = State{0.0, p.d, 0.0, v_in};
  ph.mode = ConsistentMode(p, profile, 0.0, ph.s);
  SimulationStats stats;
  const std::vector<double> none;
  std::vector<SampleT<double>>* no_samples = nullptr;
  // Run past the exit, then rerun to the exit time itself to read the separation speed.
  ASSERT_TRUE(Advance(p, profile, opt, &ph, 0.01, none, no_samples, &stats).ok);
  ASSERT_GE(stats.log.size(), 2u);
  const double t_exit = stats.log[1].t;
  ph = Phase{};
  ph.s = State{0.0, p.d, 0.0, v_in};
  ph.mode = ConsistentMode(p, profile, 0.0, ph.s);
  ASSERT_TRUE(Advance(p, profile, opt, &ph, t_exit, none, no_samples).ok);
  const double ratio = -ph.s.vy / v_in;
  EXPECT_NEAR(ratio, 1.0 - p.hc_alpha * v_in, 1e-3);  // (alpha v)^2 = 6e-4
  EXPECT_LT(ratio, 1.0);
}

TEST(Simulate, InvalidParametersNameTheParameter) {
  Model p;
  p.nu = 1.5;
  std::string why;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("nu"), std::string::npos);
  EXPECT_NE(why.find("1.5"), std::string::npos);
  p.nu = 0.5;
  p.d = -1e-4;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("parameter d"), std::string::npos);
  p.d = 1e-4;
  p.e = std::nan("");
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("parameter e"), std::string::npos);
  const auto run = RunConstant(p, 1500, State{}, 1, 0, 1);
  EXPECT_FALSE(run.status.ok);
  EXPECT_NE(run.status.message.find("parameter e"), std::string::npos);
}

// A budget that cannot be met ends in a clear error naming the speed, not in a hang.
TEST(Simulate, StepBudgetEndsInError) {
  Model p;
  p.d = 1e-5;  // deep in the stop every revolution (closed-form free flight is a step or two)
  for (bool closed_form : {true, false}) {
    IntegratorOptions opt;
    opt.max_steps_per_rev = 10;
    opt.closed_form = closed_form;
    const auto run = RunConstant(p, 1700, State{}, 50, 0, 1, opt);
    EXPECT_FALSE(run.status.ok);
    EXPECT_NE(run.status.message.find("budget"), std::string::npos);
    EXPECT_NE(run.status.message.find("1700 rpm"), std::string::npos);
  }
}

}  // namespace
}  // namespace rubid
