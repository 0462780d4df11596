// Derivatives through the event-located simulator (ceres::Jet, with the event-time term of the
// implicit function theorem) against central finite differences of the double path.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "rubid/simulate/simulate_impl.h"
#include "simulate_test_support.h"

namespace rubid {
namespace {

constexpr int kN = 5;
using Jet = ceres::Jet<double, kN>;

struct Case {
  Model model;
  std::vector<std::string> names;  // parameters to differentiate, at most kN
  double rpm;
  double revs;
};

IntegratorOptions Tight() {
  IntegratorOptions opt = test::TightOptions();
  opt.record_events = true;
  return opt;
}

// End state (x, y, x', y') after `revs` revolutions from the linear steady state.
template <typename T>
StateT<T> EndState(const ModelT<T>& model, const Model& start_model, double rpm, double revs,
                   SimulationStats* stats) {
  const State s0 = LinearSteadyState(start_model, SpeedProfile::Constant(rpm).Omega(0), 0.0);
  return test::EndState(model, s0, rpm, revs, Tight(), stats);
}

void CheckAgainstFiniteDifferences(const Case& c, double rel_tol = 1e-5) {
  ModelT<Jet> jm = CastModel<Jet>(c.model, [](double v) { return Jet(v); });
  for (size_t i = 0; i < c.names.size(); ++i) FindParameter(jm, c.names[i])->v[i] = 1.0;
  SimulationStats stats;
  const StateT<Jet> sj = EndState(jm, c.model, c.rpm, c.revs, &stats);
  EXPECT_GE(stats.events, 4) << "the case must cross several contact events";
  for (size_t i = 0; i < c.names.size(); ++i) {
    const double v0 = *FindParameter(const_cast<Model&>(c.model), c.names[i]);
    const double h = v0 != 0 ? 1e-5 * std::abs(v0) : 1e-6;  // beta = 0: an absolute step
    Model plus = c.model, minus = c.model;
    *FindParameter(plus, c.names[i]) = v0 + h;
    *FindParameter(minus, c.names[i]) = v0 - h;
    // The start state is held fixed: derivatives are of the flow, not of the initial condition.
    const State sp = EndState(plus, c.model, c.rpm, c.revs, nullptr);
    const State sm = EndState(minus, c.model, c.rpm, c.revs, nullptr);
    const double fd[4] = {(sp.x - sm.x) / (2 * h), (sp.y - sm.y) / (2 * h),
                          (sp.vx - sm.vx) / (2 * h), (sp.vy - sm.vy) / (2 * h)};
    const double ad[4] = {sj.x.v[i], sj.y.v[i], sj.vx.v[i], sj.vy.v[i]};
    const double scale = std::max({std::abs(fd[0]), std::abs(fd[1])}) ;
    const double vscale = std::max({std::abs(fd[2]), std::abs(fd[3])});
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(ad[k], fd[k], rel_tol * (k < 2 ? scale : vscale))
          << "d(state " << k << ")/d(" << c.names[i] << ")";
    }
  }
}

TEST(SimulateDerivatives, PiecewiseLinearAfterSeveralContacts) {
  Case c;
  c.model.d = 1e-4;
  c.model.db = 20e-6;
  c.names = {"e", "Kc", "mu", "db", "beta"};
  c.rpm = 1600;
  c.revs = 4;
  CheckAgainstFiniteDifferences(c);
}

TEST(SimulateDerivatives, ReboundAfterSeveralImpacts) {
  Case c;
  c.model.law = ContactLaw::kRebound;
  c.model.d = 1e-4;
  c.model.nu = 0.6;
  c.model.mu = 0.1;
  c.model.rebound_friction = true;
  c.names = {"e", "nu", "mu", "d"};
  c.rpm = 1600;
  c.revs = 4;
  CheckAgainstFiniteDifferences(c);
}

TEST(SimulateDerivatives, HuntCrossleyAfterSeveralContacts) {
  Case c;
  c.model.law = ContactLaw::kHuntCrossley;
  c.model.d = 1e-4;
  c.names = {"e", "Kh", "hc_alpha", "mu"};
  c.rpm = 1600;
  c.revs = 4;
  // The Hertzian force δ^1.5 is only C^1 at the surface: the error control holds the state, not
  // its sensitivity, to rtol there (the variational equation has a sqrt(δ) coefficient).
  // Measured: velocities 5e-5, positions 3e-3 relative; FD itself is stable to 1e-6 over
  // steps of 1e-3 to 1e-6 and rtol of 1e-11 to 1e-13. Good enough for Gauss-Newton steps.
  CheckAgainstFiniteDifferences(c, 5e-3);
}

// Kelvin-Voigt: contact entry at δ = 0, release where Kc δ + Cc δ' reaches 0 (δ > 0), exit at
// δ = 0; each event time carries its sensitivity. Kc, Cc free: the contact mode is numerical.
TEST(SimulateDerivatives, KelvinVoigtAfterSeveralContacts) {
  Case c;
  c.model.law = ContactLaw::kKelvinVoigt;
  c.model.d = 1e-4;
  c.names = {"e", "Kc", "Cc", "mu", "beta"};
  c.rpm = 1600;
  c.revs = 4;
  SimulationStats stats;
  EndState(c.model, c.model, c.rpm, c.revs, &stats);
  long separations = 0;
  for (const auto& e : stats.log) separations += e.kind == static_cast<int>(EventKind::kSeparate);
  EXPECT_GE(separations, 2) << "the case must cross releases at N = 0";
  CheckAgainstFiniteDifferences(c);
}

// A static load with a dead band and contact: d/dW and d/dW_angle through the dead-band and
// contact events (the load's particular solution is numerical inside the band).
TEST(SimulateDerivatives, StaticLoadWithDeadbandAndContact) {
  Case c;
  c.model.d = 1e-4;
  c.model.db = 20e-6;
  c.model.W = 2.0;  // 57 um along the load
  c.model.W_angle = -kPi / 2 + 0.3;
  c.names = {"W", "W_angle", "e", "db", "Kc"};
  c.rpm = 1600;
  c.revs = 4;
  CheckAgainstFiniteDifferences(c);
}

}  // namespace
}  // namespace rubid
