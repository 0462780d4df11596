// The static load W at W_angle (gravity on a horizontal rig) against its analytic limits: the
// orbit centre of the linear rotor moves by W/k along it, and a journal in a bearing dead band
// rests on the band's edge, |r| = db + W/k, instead of floating in the band.
#include <gtest/gtest.h>

#include <cmath>

#include "rubid/simulate/simulate.h"
#include "test_support.h"

namespace rubid {
namespace {

using test::RunConstant;

// Mean of the samples of whole revolutions, uniformly spaced: the orbit centre, exactly for a
// harmonic orbit.
double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double a : v) s += a;
  return s / v.size();
}

TEST(StaticLoad, LinearRotorCentreMovesByWOverK) {
  Model p;
  p.d = 0.5;  // never touched
  p.W = 12.3;
  p.W_angle = -kPi / 2 + 0.3;  // down, tilted toward +x
  const double rpm = 1500;
  for (bool closed_form : {true, false}) {
    IntegratorOptions opt;
    opt.closed_form = closed_form;
    // From the unloaded steady state: the centre must get there by itself (c / 2m = 3.4 /s).
    Model unloaded = p;
    unloaded.W = 0;
    const auto run = RunConstant(p, rpm, LinearSteadyState(unloaded, RpmToRadPerSec(rpm), 0.0),
                                 200, 10, 64, opt);
    ASSERT_TRUE(run.status.ok) << run.status.message;
    const double sag = p.W / p.k;  // 0.35 mm
    EXPECT_NEAR(Mean(run.x), sag * std::cos(p.W_angle), 1e-9 * sag) << closed_form;
    EXPECT_NEAR(Mean(run.y), sag * std::sin(p.W_angle), 1e-9 * sag) << closed_form;
    // The load does not change the orbit about its centre (linear superposition).
    EXPECT_NEAR(test::PkPk(run.x), LinearSteadyPkPk(p, RpmToRadPerSec(rpm)), 1e-6 * sag);
    if (closed_form) EXPECT_GT(run.stats.closed_form_steps, run.stats.steps / 2);
  }
  // LinearSteadyState carries the load's deflection.
  const State s = LinearSteadyState(p, RpmToRadPerSec(rpm), 0.0);
  const State s0 = LinearSteadyState(Model{}, RpmToRadPerSec(rpm), 0.0);
  EXPECT_NEAR(s.y - s0.y, p.W / p.k * std::sin(p.W_angle), 1e-15);
}

// A dead band db and a load: the shaft spring only acts beyond db, so the journal rests at
// |r| = db + W/k along the load. At low speed with a small unbalance the orbit is a small
// circle about that point (second-order shift ~ (orbit / r)^2 ~ 1e-5 here).
TEST(StaticLoad, DeadBandJournalRestsOnTheBandEdge) {
  Model p;
  p.d = 0.5;
  p.db = 50e-6;
  p.e = 5e-6;
  p.W = 12.3;
  p.W_angle = -kPi / 2;
  const double rpm = 300;
  const double r_expect = p.db + p.W / p.k;
  // From the centre of the band: the load carries the shaft across it (numerically: no bounded
  // closed form inside the band under a constant force) onto the spring.
  const auto run = RunConstant(p, rpm, State{}, 30, 4, 64);
  ASSERT_TRUE(run.status.ok) << run.status.message;
  const double cx = Mean(run.x), cy = Mean(run.y);
  EXPECT_NEAR(std::hypot(cx, cy), r_expect, 1e-4 * r_expect);
  EXPECT_NEAR(std::atan2(cy, cx), p.W_angle, 1e-4);
  // Without the load the journal floats: the orbit stays inside the band at this speed.
  Model floating = p;
  floating.W = 0;
  const auto f = RunConstant(floating, rpm, State{1e-6, 0, 0, 0}, 30, 4, 64);
  ASSERT_TRUE(f.status.ok);
  for (size_t i = 0; i < f.x.size(); ++i) ASSERT_LT(std::hypot(f.x[i], f.y[i]), p.db);
}

// Settings: units, validation.
TEST(StaticLoad, ParametersParseAndValidate) {
  EXPECT_TRUE(LawHasParameter(ContactLaw::kRebound, "W"));
  EXPECT_TRUE(LawHasParameter(ContactLaw::kKelvinVoigt, "W_angle"));
  EXPECT_EQ(ParameterUnit("W"), "N");
  EXPECT_EQ(ParameterUnit("W_angle"), "rad");
  Model m;
  m.W = -1;
  std::string why;
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_NE(why.find("W"), std::string::npos) << why;
}

}  // namespace
}  // namespace rubid
