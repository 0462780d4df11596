// The closed-form flow of linear modes against the numerical integrator (two independent paths).
#include "rubid/simulate/linear_flow.h"

#include <gtest/gtest.h>

#include "rubid/simulate/dopri5.h"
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

}  // namespace
}  // namespace rubid
