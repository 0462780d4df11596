// A simulation that cannot go on ends with an error naming the parameters and the speed, never a
// crash or a hang: non-finite parameters or states, divergence, the step and event budgets, and
// absurd but finite parameters. The same through sweeps and the Jet (fit) path.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "rubid/simulate/simulate_impl.h"
#include "rubid/simulate/sweep.h"

namespace rubid {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

SimulationStatus RunAt(const Model& model, double rpm, double revs, IntegratorOptions opt = {},
                       State s0 = {}) {
  const SpeedProfile profile = SpeedProfile::Constant(rpm);
  Phase phase;
  phase.s = s0;
  phase.mode = ConsistentMode(model, profile, 0.0, phase.s);
  std::vector<SampleT<double>> samples;
  const std::vector<double> times = {0.5 * revs * 60.0 / rpm};
  return Advance(model, profile, opt, &phase, revs * 60.0 / rpm, times, &samples);
}

// The message says where (time and speed) and with which parameters.
void ExpectNamesSpeedAndParameters(const SimulationStatus& st, const std::string& rpm) {
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("simulation failed at t = "), std::string::npos) << st.message;
  EXPECT_NE(st.message.find(rpm + " rpm"), std::string::npos) << st.message;
  for (const char* p : {"law ", "e = ", "d = ", "db = ", "mu = "})
    EXPECT_NE(st.message.find(p), std::string::npos) << p << " in " << st.message;
}

TEST(SimulateFailure, NaNInAnyParameterIsNamed) {
  for (const std::string& name : ParameterNames()) {
    Model model;
    *FindParameter(model, name) = kNaN;
    const SimulationStatus st = RunAt(model, 1600, 2);
    ExpectNamesSpeedAndParameters(st, "1600");
    EXPECT_NE(st.message.find("parameter " + name + " = nan"), std::string::npos) << st.message;
  }
}

TEST(SimulateFailure, InfiniteOrNegativeParameterIsNamed) {
  Model model;
  model.Kc = HUGE_VAL;
  SimulationStatus st = RunAt(model, 1500, 2);
  ExpectNamesSpeedAndParameters(st, "1500");
  EXPECT_NE(st.message.find("parameter Kc = inf"), std::string::npos) << st.message;
  model = Model();
  model.m = -1.0;
  st = RunAt(model, 1500, 2);
  EXPECT_NE(st.message.find("parameter m = -1"), std::string::npos) << st.message;
}

TEST(SimulateFailure, NonFiniteStateStops) {
  const SimulationStatus st = RunAt(Model(), 1700, 2, {}, State{kNaN, 0, 0, 0});
  ExpectNamesSpeedAndParameters(st, "1700");
  EXPECT_NE(st.message.find("non-finite state"), std::string::npos) << st.message;
}

TEST(SimulateFailure, DivergenceStops) {
  // A 100 mm unbalance at the critical speed: the orbit leaves any rig within a revolution.
  Model model;
  model.e = 0.1;
  model.d = 0.5;  // no contact in the way
  const SimulationStatus st = RunAt(model, CriticalSpeedRpm(model), 50);
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("diverged"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("e = 0.1 m"), std::string::npos) << st.message;
}

TEST(SimulateFailure, StepBudgetStops) {
  IntegratorOptions opt;
  opt.max_steps_per_rev = 10;  // fewer than a rubbing revolution takes, numerically or closed form
  Model deep;
  deep.d = 1e-5;  // deep in the stop every revolution (closed-form free flight is a step or two)
  for (bool closed_form : {true, false}) {
    opt.closed_form = closed_form;
    const SimulationStatus st = RunAt(deep, 1600, 20, opt);
    ExpectNamesSpeedAndParameters(st, "1600");
    EXPECT_NE(st.message.find("step budget exceeded"), std::string::npos) << st.message;
  }
}

// Each law's message names the parameters that act in it, with units, and not the others'.
TEST(SimulateFailure, MessageNamesTheLawsOwnParameters) {
  IntegratorOptions opt;
  opt.max_steps_per_rev = 10;
  opt.closed_form = false;  // the closed form takes 8 steps a revolution: under this budget
  const std::vector<std::pair<ContactLaw, std::string>> laws = {
      {ContactLaw::kPiecewiseLinear, "Kc = 7e+07 N/m"},
      {ContactLaw::kRebound, "nu = 0.1"},
      {ContactLaw::kHuntCrossley, "Kh = 7e+10 N/m^1.5"}};
  for (const auto& [law, own] : laws) {
    Model model;
    model.law = law;
    const SimulationStatus st = RunAt(model, 1600, 20, opt);
    ExpectNamesSpeedAndParameters(st, "1600");
    EXPECT_NE(st.message.find(own), std::string::npos) << st.message;
    EXPECT_NE(st.message.find("m = 1.25 kg, c = 8.5 kg/s, k = 35000 N/m"), std::string::npos)
        << st.message;
    for (const auto& [other_law, other] : laws) {
      if (other_law != law) EXPECT_EQ(st.message.find(other), std::string::npos) << st.message;
    }
  }
}

TEST(SimulateFailure, EventBudgetStops) {
  // Rebound chatter on a stop 5 um away: many impacts per revolution.
  Model model;
  model.law = ContactLaw::kRebound;
  model.d = 5e-6;
  model.nu = 0.9;
  IntegratorOptions opt;
  opt.max_events_per_rev = 2;
  const SimulationStatus st = RunAt(model, 1600, 20, opt);
  ExpectNamesSpeedAndParameters(st, "1600");
  EXPECT_NE(st.message.find("event budget exceeded"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("nu = 0.9"), std::string::npos) << st.message;
}

TEST(SimulateFailure, InvalidIntegratorOptionsAreRefused) {
  IntegratorOptions opt;
  opt.rtol = 0.5;
  const SimulationStatus st = RunAt(Model(), 1600, 2, opt);
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("rtol"), std::string::npos) << st.message;
}

// Finite but absurd contact stiffness: either the run ends normally or it fails by a budget,
// within seconds, with Kc in the message.
TEST(SimulateFailure, AbsurdContactStiffnessEndsQuickly) {
  for (double kc : {1e20, 1e30, 1e300}) {
    Model model;
    model.Kc = kc;
    model.d = 20e-6;
    const auto t0 = std::chrono::steady_clock::now();
    const SimulationStatus st = RunAt(model, 1600, 20);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(s, 30.0) << "Kc = " << kc;
    if (!st.ok) EXPECT_NE(st.message.find("Kc = "), std::string::npos) << st.message;
  }
}

TEST(SimulateFailure, SweepsPassTheErrorOn) {
  Model model;
  model.mu = kNaN;
  SweepOptions o;
  o.settle_revs = 2;
  o.measure_revs = 6;
  Phase phase;
  std::vector<SweepPoint> points;
  SimulationStatus st = SteppedSweep(model, {1500, 1600}, o, &phase, &points);
  ExpectNamesSpeedAndParameters(st, "1500");
  EXPECT_NE(st.message.find("parameter mu = nan"), std::string::npos) << st.message;
  EXPECT_TRUE(points.empty());

  points.clear();
  st = ContinuousSweep(model, SpeedProfile::Ramp(1500, 100, 1), 1, StartState::kRest, 2, o,
                       &points);
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("parameter mu = nan"), std::string::npos) << st.message;

  o.integrator.max_steps_per_rev = 10;
  st = SteppedSweep(Model(), {1500, 1600}, o, &phase, &points);
  EXPECT_NE(st.message.find("step budget exceeded"), std::string::npos) << st.message;
}

// The fit's path: the same failures with derivatives (ceres::Jet) are a status, not a throw.
TEST(SimulateFailure, JetPathFailsTheSameWay) {
  using Jet = ceres::Jet<double, 2>;
  ModelT<Jet> model = CastModel<Jet>(Model(), [](double v) { return Jet(v); });
  model.Kc = Jet(kNaN, 0);
  const SpeedProfile profile = SpeedProfile::Constant(1600);
  PhaseT<Jet> phase;
  phase.mode = ConsistentMode(model, profile, 0.0, phase.s);
  std::vector<SampleT<Jet>> samples;
  SimulationStatus st = Advance(model, profile, IntegratorOptions{}, &phase, 0.1, {}, &samples);
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("parameter Kc = nan"), std::string::npos) << st.message;

  model.Kc = Jet(7e7, 0);
  IntegratorOptions opt;
  opt.max_steps_per_rev = 10;
  phase = PhaseT<Jet>{};
  st = Advance(model, profile, opt, &phase, 20 * 60.0 / 1600, {}, &samples);
  EXPECT_NE(st.message.find("step budget exceeded"), std::string::npos) << st.message;
}

}  // namespace
}  // namespace rubid
