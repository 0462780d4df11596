// Derivatives (ceres::Jet) through the closed-form path: the free-flight and contact matrices
// hold only rig constants, so e, beta, d, db and Rs propagate through the exact flow; with m, c,
// k, Kc or mu free the mode falls back to the numerical path. Checked against central finite
// differences of the double path and against the numerical Jet path.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

#include "rubid/simulate/simulate_impl.h"
#include "simulate_test_support.h"

namespace rubid {
namespace {

constexpr int kN = 4;
using Jet = ceres::Jet<double, kN>;

template <typename T>
StateT<T> EndState(const ModelT<T>& model, const State& s0, double rpm, double revs,
                   bool closed_form, SimulationStats* stats) {
  return test::EndState(model, s0, rpm, revs, test::TightOptions(closed_form), stats);
}

// d(end state)/d(names) by the closed-form Jet path, against central differences (rel 1e-5,
// as simulate_derivatives_test) and against the numerical Jet path (rel 1e-6).
void Check(const Model& model, const std::vector<std::string>& names, double rpm, double revs,
           bool expect_closed_form) {
  ModelT<Jet> jm = CastModel<Jet>(model, [](double v) { return Jet(v); });
  for (size_t i = 0; i < names.size(); ++i) FindParameter(jm, names[i])->v[i] = 1.0;
  const State s0 = LinearSteadyState(model, RpmToRadPerSec(rpm), 0.0);
  SimulationStats cf_stats, num_stats;
  const StateT<Jet> cf = EndState(jm, s0, rpm, revs, true, &cf_stats);
  const StateT<Jet> num = EndState(jm, s0, rpm, revs, false, &num_stats);
  EXPECT_GE(cf_stats.events, 4) << "the case must cross several events";
  if (expect_closed_form) {
    EXPECT_GT(cf_stats.closed_form_steps, cf_stats.steps / 2);
  } else {  // the inside of the dead band only
    EXPECT_GT(cf_stats.closed_form_steps, 0);
    EXPECT_LT(cf_stats.closed_form_steps, cf_stats.steps / 2);
  }
  for (size_t i = 0; i < names.size(); ++i) {
    const double v0 = *FindParameter(const_cast<Model&>(model), names[i]);
    const double h = v0 != 0 ? 1e-5 * std::abs(v0) : 1e-6;
    Model plus = model, minus = model;
    *FindParameter(plus, names[i]) = v0 + h;
    *FindParameter(minus, names[i]) = v0 - h;
    const State sp = EndState(plus, s0, rpm, revs, true, nullptr);
    const State sm = EndState(minus, s0, rpm, revs, true, nullptr);
    const double fd[4] = {(sp.x - sm.x) / (2 * h), (sp.y - sm.y) / (2 * h),
                          (sp.vx - sm.vx) / (2 * h), (sp.vy - sm.vy) / (2 * h)};
    const double ad[4] = {cf.x.v[i], cf.y.v[i], cf.vx.v[i], cf.vy.v[i]};
    const double nd[4] = {num.x.v[i], num.y.v[i], num.vx.v[i], num.vy.v[i]};
    const double scale = std::max(std::abs(fd[0]), std::abs(fd[1]));
    const double vscale = std::max(std::abs(fd[2]), std::abs(fd[3]));
    for (int k = 0; k < 4; ++k) {
      const double s = k < 2 ? scale : vscale;
      EXPECT_NEAR(ad[k], fd[k], 1e-5 * s) << "d(state " << k << ")/d(" << names[i] << ")";
      EXPECT_NEAR(ad[k], nd[k], 1e-6 * s) << "d(state " << k << ")/d(" << names[i] << ")";
    }
  }
}

// db = 0: free flight and piecewise contact are both closed form, e, beta, d, Rs free.
TEST(ClosedFormJet, PiecewiseContactsWithForcingAndClearanceFree) {
  Model m;
  Check(m, {"e", "beta", "d", "Rs"}, 1700, 4, true);
}

// Kelvin-Voigt contacts (Kc, Cc, mu fixed: every mode closed form, the release at N = 0 an
// affine event) with a static load W free: its constant particular solution carries dW.
TEST(ClosedFormJet, KelvinVoigtContactsWithStaticLoadFree) {
  Model m;
  m.law = ContactLaw::kKelvinVoigt;
  m.W = 3.0;
  m.W_angle = -1.2;
  Check(m, {"e", "beta", "d", "W"}, 1700, 4, true);
}

// Inside a dead band the flow has no k: db and e free, Kc free too (contact falls back).
TEST(ClosedFormJet, DeadbandWithContactStiffnessFree) {
  Model m;
  m.db = 50e-6;
  Check(m, {"e", "db", "Kc", "beta"}, 1800, 4, false);
}

// m free: every mode's matrix carries derivatives, so the whole run is numerical.
TEST(ClosedFormJet, FreeMassFallsBackToTheNumericalPath) {
  Model m;
  ModelT<Jet> jm = CastModel<Jet>(m, [](double v) { return Jet(v); });
  jm.m.v[0] = 1.0;
  SimulationStats stats;
  EndState(jm, LinearSteadyState(m, RpmToRadPerSec(1700), 0.0), 1700, 2, true, &stats);
  EXPECT_EQ(stats.closed_form_steps, 0);
  EXPECT_GT(stats.steps, 0);
}

}  // namespace
}  // namespace rubid
