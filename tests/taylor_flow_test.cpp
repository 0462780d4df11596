// The Taylor-series flow outside the bearing dead band (taylor_flow.h) and the integrator's use
// of it: the series against the field it expands, the synchronous circular whirl (an exact
// solution of the nonlinear equations), Dormand-Prince at a tight tolerance through contacts and
// dead-band crossings, and Jet derivatives against central differences.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <complex>

#include "rubid/simulate/simulate_impl.h"
#include "rubid/simulate/sweep.h"
#include "rubid/simulate/taylor_flow.h"
#include "simulate_test_support.h"
#include "test_support.h"

namespace rubid {
namespace {

Model RubbingDeadBand() {
  Model m;
  m.db = 50e-6;
  m.d = 2e-4;
  m.mu = 0.2;
  return m;
}

// The series' derivative is the field along the series: exactly at the start (c_1 is the field),
// to the truncation error at the end of the step the series chooses.
TEST(TaylorFlow, SeriesDerivativeIsTheField) {
  const Model m = RubbingDeadBand();
  const double omega = RpmToRadPerSec(1500);
  Mode free_flight, contact;
  contact.contact = true;
  contact.slip_sign = -1;
  const State start[2] = {{-80e-6, 120e-6, 0.02, -0.015}, {10e-6, 2.01e-4, -0.03, 0.004}};
  const Mode modes[2] = {free_flight, contact};
  for (int c = 0; c < 2; ++c) {
    ASSERT_TRUE(TaylorFlow<double>::Applies(m, modes[c]));
    TaylorFlow<double> series;
    series.Expand(m, modes[c], 0.7, omega, start[c], 12);
    const double h = series.StepFor(1e-10, 1e-15, 1e-13);
    ASSERT_GT(h, 0.0);
    for (double u : {0.0, 0.5, 1.0}) {
      State rate;
      const State z = series.At(u * h, &rate);
      const State f = Derivative(m, modes[c], KinematicsT<double>{0.7 + omega * u * h, omega, 0.0}, z);
      const double scale = std::hypot(f.vx, f.vy);
      const double tol = u == 0.0 ? 1e-14 : 1e-6;
      EXPECT_NEAR(rate.vx, f.vx, tol * scale) << "mode " << c << " u " << u;
      EXPECT_NEAR(rate.vy, f.vy, tol * scale) << "mode " << c << " u " << u;
      EXPECT_NEAR(rate.x, f.x, tol * std::hypot(f.x, f.y));
    }
  }
}

// Without contact the synchronous whirl r = Z e^{i theta} of radius R > db is exact:
// Z (k (1 - db/R) - m w^2 + i c w) = m e w^2 with |Z| = R (Eq. 1-2 with the clearance).
struct Whirl {
  Model m;
  double rpm, R;
  State s0;  // at theta = 0
};
Whirl CircularWhirl(double rpm) {
  Whirl c{Model{}, rpm, 0, State{}};
  Model& m = c.m;
  m.db = 20e-6;
  m.d = 5e-4;
  const double w = RpmToRadPerSec(rpm);
  auto amplitude = [&](double R) {
    return std::complex<double>(m.k * (1 - m.db / R) - m.m * w * w, m.c * w);
  };
  double lo = m.db * (1 + 1e-12), hi = m.d;  // R |k_eff - m w^2 + i c w| = m e w^2, bisected
  for (int i = 0; i < 200; ++i) {
    const double R = 0.5 * (lo + hi);
    (R * std::abs(amplitude(R)) < m.m * m.e * w * w ? lo : hi) = R;
  }
  c.R = 0.5 * (lo + hi);
  const std::complex<double> Z = m.m * m.e * w * w / amplitude(c.R);
  const std::complex<double> v0 = std::complex<double>(0, w) * Z;
  c.s0 = State{Z.real(), Z.imag(), v0.real(), v0.imag()};
  return c;
}

// The integrator, on Taylor steps alone, must stay on the whirl.
TEST(TaylorFlow, StaysOnTheExactCircularWhirl) {
  const Whirl c = CircularWhirl(1000);
  ASSERT_NEAR(std::hypot(c.s0.x, c.s0.y), c.R, 1e-12 * c.R);
  const test::Run run = test::RunConstant(c.m, c.rpm, c.s0, 20, 0, 1, IntegratorOptions{});
  ASSERT_TRUE(run.status.ok) << run.status.message;
  EXPECT_EQ(run.stats.taylor_steps, run.stats.steps);
  EXPECT_EQ(run.stats.events, 0);
  // 20 whole revolutions: back at the start.
  EXPECT_NEAR(std::hypot(run.end.s.x - c.s0.x, run.end.s.y - c.s0.y), 0.0, 1e-8 * c.R);
}

// The true extremes (SweepOptions::exact_peaks) found on the Taylor steps' series: pk-pk 2 R in
// x and y at 8 samples a revolution, where the samples alone miss it.
TEST(TaylorFlow, ExactPeaksOfTheWhirlAtAnySampling) {
  for (double rpm : {1000.0, 1400.0}) {
    const Whirl c = CircularWhirl(rpm);
    SweepOptions o;
    o.settle_revs = 0;
    o.measure_revs = 4;
    o.samples_per_rev = 8;
    o.exact_peaks = true;
    Phase ph;
    ph.s = c.s0;
    ph.mode = ConsistentMode(c.m, SpeedProfile::Constant(rpm), 0.0, ph.s);
    std::vector<SweepPoint> pts;
    SimulationStats stats;
    ASSERT_TRUE(SteppedSweep(c.m, {rpm}, o, &ph, &pts, &stats).ok);
    EXPECT_EQ(stats.taylor_steps, stats.steps);
    EXPECT_NEAR(pts[0].features.pp_x / (2 * c.R), 1.0, 1e-9) << rpm;
    EXPECT_NEAR(pts[0].features.pp_y / (2 * c.R), 1.0, 1e-9) << rpm;
  }
}

// The samples' batched evaluation (four Horner chains side by side) is At() at each time, bit
// for bit, and on the whirl the exact solution R e^{i(theta + arg Z)} to the series' accuracy.
TEST(TaylorFlow, BatchedSamplesAreTheSeriesAtEachTime) {
  const Whirl c = CircularWhirl(1400);
  const double omega = RpmToRadPerSec(c.rpm);
  TaylorFlow<double> series;
  series.Expand(c.m, Mode{}, 0.0, omega, c.s0, 12);
  const double h = series.StepFor(1e-10, 1e-15, 1e-13);
  ASSERT_GT(h, 0.0);
  constexpr int kN = 7;  // a batch of four and a tail of three
  double tau[kN], x[kN], y[kN];
  for (int i = 0; i < kN; ++i) tau[i] = h * i / (kN - 1);
  series.PositionsAt(tau, kN, x, y);
  const std::complex<double> z0(c.s0.x, c.s0.y);
  for (int i = 0; i < kN; ++i) {
    const State z = series.At(tau[i]);
    EXPECT_EQ(x[i], z.x) << i;
    EXPECT_EQ(y[i], z.y) << i;
    const std::complex<double> exact = z0 * std::polar(1.0, omega * tau[i]);
    EXPECT_NEAR(x[i], exact.real(), 1e-9 * c.R) << i;
    EXPECT_NEAR(y[i], exact.imag(), 1e-9 * c.R) << i;
  }
}

// The field with the unbalance's sincos kept (UnbalanceAngle) is the field: at a new angle it
// recomputes, at the same angle it reuses, both equal to Derivative without it.
TEST(TaylorFlow, KeptUnbalanceAngleGivesTheSameField) {
  const Model m = RubbingDeadBand();
  Mode contact;
  contact.contact = true;
  contact.slip_sign = -1;
  const State s{10e-6, 2.01e-4, -0.03, 0.004};
  UnbalanceAngle angle;
  for (double theta : {0.3, 0.3, 2.9, 0.3}) {
    const KinematicsT<double> kin{theta, 150.0, 0.0};
    const State a = Derivative(m, contact, kin, s, &angle);
    const State b = Derivative(m, contact, kin, s);
    EXPECT_EQ(a.vx, b.vx) << theta;
    EXPECT_EQ(a.vy, b.vy) << theta;
    EXPECT_EQ(angle.phi, theta + m.beta);
  }
}

// A rubbing hold outside the dead band (contacts, slip) and the rebound case that crosses the
// dead band twice a revolution: the Taylor path at rtol 1e-9 against Dormand-Prince at 1e-13,
// the same events and pk-pk to 1e-7, in far fewer steps than Dormand-Prince at 1e-9.
TEST(TaylorFlow, MatchesDormandPrinceThroughContactsAndDeadBand) {
  Model rebound;
  rebound.law = ContactLaw::kRebound;
  rebound.e = 37.8e-6;
  rebound.db = 10.5e-6;
  rebound.nu = 0.105;
  struct Case {
    Model m;
    double rpm;
  } cases[] = {{RubbingDeadBand(), 1500}, {rebound, 1750}};
  for (const Case& c : cases) {
    const State s0 = LinearSteadyState(c.m, RpmToRadPerSec(c.rpm), 0.0);
    IntegratorOptions taylor, dp5, dp5_tight = test::TightOptions();
    taylor.rtol = dp5.rtol = 1e-9;
    dp5.taylor = dp5_tight.taylor = false;
    const auto a = test::RunConstant(c.m, c.rpm, s0, 30, 10, 256, taylor);
    const auto b = test::RunConstant(c.m, c.rpm, s0, 30, 10, 256, dp5);
    const auto ref = test::RunConstant(c.m, c.rpm, s0, 30, 10, 256, dp5_tight);
    ASSERT_TRUE(a.status.ok && b.status.ok && ref.status.ok) << a.status.message;
    EXPECT_GT(a.stats.taylor_steps, a.stats.steps / 3) << c.rpm;
    EXPECT_GT(a.stats.events, 20) << c.rpm;
    EXPECT_EQ(a.stats.events, ref.stats.events) << c.rpm;
    EXPECT_LT(3 * a.stats.steps, b.stats.steps) << c.rpm;
    EXPECT_EQ(b.stats.taylor_steps, 0);
    // pk-pk error against the tight reference: below 1e-6 (issue 17's bound) and not above
    // Dormand-Prince's at the same rtol (beyond the rounding of a 40-revolution hold).
    for (int axis = 0; axis < 2; ++axis) {
      const double pr = test::PkPk(axis == 0 ? ref.x : ref.y);
      const double ea = std::abs(test::PkPk(axis == 0 ? a.x : a.y) - pr) / pr;
      const double eb = std::abs(test::PkPk(axis == 0 ? b.x : b.y) - pr) / pr;
      EXPECT_LT(ea, 1e-6) << c.rpm << " axis " << axis;
      EXPECT_LE(ea, 2 * eb + 1e-9) << c.rpm << " axis " << axis;
      std::printf("%g rpm axis %d: pk-pk error Taylor %.2e, Dormand-Prince %.2e; steps %ld, %ld\n",
                  c.rpm, axis, ea, eb, a.stats.steps, b.stats.steps);
    }
  }
}

// d(end state)/d(db, e, k, d) through dead-band crossings and impacts by the Taylor path in Jet,
// against central differences of the double path (rel 1e-5) and the Dormand-Prince Jet path.
TEST(TaylorFlow, JetDerivativesMatchFiniteDifferencesThroughDeadBandEvents) {
  using Jet = ceres::Jet<double, 4>;
  Model m;
  m.law = ContactLaw::kRebound;
  m.e = 37.8e-6;
  m.db = 10.5e-6;
  m.nu = 0.105;
  const double rpm = 1750, revs = 5;
  const std::vector<std::string> names = {"db", "e", "k", "d"};
  ModelT<Jet> jm = CastModel<Jet>(m, [](double v) { return Jet(v); });
  for (size_t i = 0; i < names.size(); ++i) FindParameter(jm, names[i])->v[i] = 1.0;
  const State s0 = LinearSteadyState(m, RpmToRadPerSec(rpm), 0.0);
  IntegratorOptions tight = test::TightOptions(), tight_dp5 = tight;
  tight_dp5.taylor = false;
  SimulationStats stats;
  const StateT<Jet> ad = test::EndState(jm, s0, rpm, revs, tight, &stats);
  const StateT<Jet> num = test::EndState(jm, s0, rpm, revs, tight_dp5, nullptr);
  EXPECT_GT(stats.taylor_steps, 0);
  EXPECT_GE(stats.events, 6) << "the case must cross the dead band and impact";
  EXPECT_GE(stats.impacts, 2);
  for (size_t i = 0; i < names.size(); ++i) {
    const double v0 = *FindParameter(m, names[i]);
    const double h = 1e-5 * std::abs(v0);
    Model plus = m, minus = m;
    *FindParameter(plus, names[i]) = v0 + h;
    *FindParameter(minus, names[i]) = v0 - h;
    const State sp = test::EndState(plus, s0, rpm, revs, tight, nullptr);
    const State sm = test::EndState(minus, s0, rpm, revs, tight, nullptr);
    const double fd[4] = {(sp.x - sm.x) / (2 * h), (sp.y - sm.y) / (2 * h),
                          (sp.vx - sm.vx) / (2 * h), (sp.vy - sm.vy) / (2 * h)};
    const double got[4] = {ad.x.v[i], ad.y.v[i], ad.vx.v[i], ad.vy.v[i]};
    const double dp5[4] = {num.x.v[i], num.y.v[i], num.vx.v[i], num.vy.v[i]};
    const double scale = std::max(std::abs(fd[0]), std::abs(fd[1]));
    const double vscale = std::max(std::abs(fd[2]), std::abs(fd[3]));
    for (int k = 0; k < 4; ++k) {
      const double s = k < 2 ? scale : vscale;
      EXPECT_NEAR(got[k], fd[k], 1e-5 * s) << "d(state " << k << ")/d(" << names[i] << ")";
      EXPECT_NEAR(got[k], dp5[k], 1e-6 * s) << "d(state " << k << ")/d(" << names[i] << ")";
    }
  }
}

// One series in Jets: its values are the double series' bit for bit (the same operations), its
// derivatives (the tangent recurrences) those of central differences of the double series, at an
// unrolled order (8) and one by the general loop (9), in free flight and in slipping contact
// (Jets of an odd size: those take the tangent recurrences).
TEST(TaylorFlow, JetSeriesIsTheDoubleSeriesWithItsTangents) {
  using Jet = ceres::Jet<double, 7>;
  const Model m = RubbingDeadBand();
  const double omega = RpmToRadPerSec(1400), theta0 = 0.7;
  const std::vector<std::string> names = {"db", "Kc", "mu", "e", "beta"};  // and x(0), y'(0)
  Mode free_flight, contact;
  contact.contact = true;
  contact.slip_sign = -1;
  const State start[2] = {{-80e-6, 120e-6, 0.02, -0.015}, {10e-6, 2.01e-4, -0.03, 0.004}};
  const Mode modes[2] = {free_flight, contact};
  auto series_at = [&](const Model& mm, const State& s0, int c, int order, double tau) {
    TaylorFlow<double> f;
    f.Expand(mm, modes[c], theta0, omega, s0, order);
    return f.At(tau);
  };
  for (int c = 0; c < 2; ++c) {
    for (int order : {8, 9}) {
      ModelT<Jet> jm = CastModel<Jet>(m, [](double v) { return Jet(v); });
      for (size_t i = 0; i < names.size(); ++i) FindParameter(jm, names[i])->v[i] = 1.0;
      StateT<Jet> js{Jet(start[c].x, 5), Jet(start[c].y), Jet(start[c].vx), Jet(start[c].vy, 6)};
      TaylorFlow<Jet> jet;
      jet.Expand(jm, modes[c], theta0, omega, js, order);
      TaylorFlow<double> value;
      value.Expand(m, modes[c], theta0, omega, start[c], order);
      const double h = value.StepFor(1e-7, 1e-12, 1e-10);
      ASSERT_GT(h, 0.0);
      EXPECT_EQ(jet.StepFor(1e-7, 1e-12, 1e-10), h);
      for (double u : {0.37, 1.0}) {
        const double tau = u * h;
        State rate_v;
        StateT<Jet> rate_j;
        const State zv = value.At(tau, &rate_v);
        const StateT<Jet> zj = jet.At(tau, &rate_j);
        Jet px, py;
        jet.PositionAt(tau, &px, &py);
        const State zval = jet.ValueAt(tau);
        EXPECT_EQ(zj.x.a, zv.x);
        EXPECT_EQ(zj.y.a, zv.y);
        EXPECT_EQ(zj.vx.a, zv.vx);
        EXPECT_EQ(zj.vy.a, zv.vy);
        EXPECT_EQ(rate_j.vy.a, rate_v.vy);
        EXPECT_EQ(px.a, zv.x);
        EXPECT_EQ(py.a, zv.y);
        EXPECT_EQ(zval.x, zv.x);
        EXPECT_EQ(zval.vy, zv.vy);
        for (int i = 0; i < 7; ++i) {
          Model plus = m, minus = m;
          State sp = start[c], sm = start[c];
          double step;
          if (i < 5) {
            const double v0 = *FindParameter(plus, names[i]);
            step = names[i] == "beta" ? 1e-4 : 1e-4 * std::abs(v0);  // beta = 0 rad
            *FindParameter(plus, names[i]) = v0 + step;
            *FindParameter(minus, names[i]) = v0 - step;
          } else if (i == 5) {
            step = 1e-8;
            sp.x += step;
            sm.x -= step;
          } else {
            step = 1e-6;
            sp.vy += step;
            sm.vy -= step;
          }
          const State a = series_at(plus, sp, c, order, tau);
          const State b = series_at(minus, sm, c, order, tau);
          const double fd[4] = {(a.x - b.x) / (2 * step), (a.y - b.y) / (2 * step),
                                (a.vx - b.vx) / (2 * step), (a.vy - b.vy) / (2 * step)};
          const double got[4] = {zj.x.v[i], zj.y.v[i], zj.vx.v[i], zj.vy.v[i]};
          const double pos_scale = std::max({std::abs(fd[0]), std::abs(fd[1]), 1e-30});
          const double vel_scale = std::max({std::abs(fd[2]), std::abs(fd[3]), 1e-30});
          for (int k = 0; k < 4; ++k) {
            EXPECT_NEAR(got[k], fd[k], 1e-6 * (k < 2 ? pos_scale : vel_scale))
                << "mode " << c << " order " << order << " u " << u << " d(state " << k
                << ")/d(" << (i < 5 ? names[i] : i == 5 ? "x0" : "vy0") << ")";
          }
          EXPECT_EQ(px.v[i], got[0]);
          EXPECT_EQ(py.v[i], got[1]);
        }
      }
    }
  }
}

}  // namespace
}  // namespace rubid
