// The bearing dead band |r| = db (docs/model.md) crossed by the closed-form path (inside) and the
// numerical path (outside): no chattering on the circle, and the same motion as the numerical
// path alone. Issue 7's repros: rebound at 1750 rpm, piecewise on the bundled d0.1mm_down sweep.
#include <gtest/gtest.h>

#include "rubid/fit/forward.h"
#include "rubid/fit/load.h"
#include "test_support.h"

namespace rubid {
namespace {

Model ReboundRepro() {
  Model m;
  m.law = ContactLaw::kRebound;
  m.e = 37.8e-6;
  m.db = 10.5e-6;
  m.nu = 0.105;
  m.d = 1e-4;
  return m;
}

// Entering the dead band leaves the state on the circle up to rounding; the closed form's own
// rounding then put a spurious exit a few ulps later and the two paths handed the crossing back
// and forth until the event budget ran out (at the fit's rtol 1e-7), or doubled the dead-band
// events (at rtol 1e-11). Both paths must see the same events: 300 impacts, 588 crossings.
TEST(DeadbandEvents, ClosedFormDoesNotChatterOnTheCircle) {
  const Model m = ReboundRepro();
  const double rpm = 1750;
  const State s0 = LinearSteadyState(m, RpmToRadPerSec(rpm), 0.0);
  IntegratorOptions fit = FitIntegratorOptions(), tight;
  tight.rtol = 1e-11;
  for (IntegratorOptions o : {fit, tight}) {
    o.closed_form = false;
    const auto num = test::RunConstant(m, rpm, s0, 300, 0, 128, o);
    o.closed_form = true;
    const auto cf = test::RunConstant(m, rpm, s0, 300, 0, 128, o);
    ASSERT_TRUE(num.status.ok) << num.status.message;
    ASSERT_TRUE(cf.status.ok) << cf.status.message;
    EXPECT_EQ(cf.stats.events, num.stats.events) << "rtol " << o.rtol;
    EXPECT_EQ(cf.stats.impacts, num.stats.impacts);
    EXPECT_EQ(cf.stats.impacts, 300);  // period 1, one impact a revolution
    const double r = std::hypot(num.end.s.x, num.end.s.y);
    EXPECT_NEAR(cf.end.s.x, num.end.s.x, 1e-5 * r);
    EXPECT_NEAR(cf.end.s.y, num.end.s.y, 1e-5 * r);
  }
}

// The fit's replay of the bundled run-down with a wide dead band (50 um): the closed form used
// to exceed the event budget at 1916 rpm. Now both paths replay it. Where the motion is well
// conditioned they agree to 1e-5 on pk-pk (the fit's rtol 1e-7 of an orbit of ~100 um); from
// about 1650 rpm down the result depends on rounding (the numerical path at rtol 1e-10 moves
// as much), so the comparison stops where the numerical path's two tolerances part.
TEST(DeadbandEvents, BundledRunDownReplaysWithTheClosedForm) {
  FitConfig cfg;
  cfg.data = {std::string(RUBID_SOURCE_DIR) + "/measurements/rk4_synthetic_d0.1mm.h5"};
  cfg.sweeps = {"d0.1mm_down"};
  std::vector<FitSweep> fitted, heldout;
  std::string err;
  ASSERT_TRUE(LoadFitData(cfg, &fitted, &heldout, &err)) << err;
  ASSERT_EQ(fitted.size(), 1u);
  Model m;  // measurements/README.md's truth but for beta and the dead band
  m.beta = 29.9 * kPi / 180;
  m.db = 50e-6;
  m.d = fitted[0].clearance_m;
  ForwardOptions o;
  o.integrator.closed_form = false;
  ForwardResult num, tight, cf;
  const SimulationStatus sn = SimulateSweep(m, fitted[0], o, &num);
  o.integrator.rtol = 1e-10;
  const SimulationStatus st = SimulateSweep(m, fitted[0], o, &tight);
  o.integrator = ForwardOptions{}.integrator;
  o.integrator.closed_form = true;
  const SimulationStatus sc = SimulateSweep(m, fitted[0], o, &cf);
  ASSERT_TRUE(sn.ok) << sn.message;
  ASSERT_TRUE(st.ok) << st.message;
  ASSERT_TRUE(sc.ok) << sc.message;
  ASSERT_EQ(cf.features.size(), num.features.size());
  EXPECT_GT(cf.stats.closed_form_steps, 0);
  size_t compared = 0;
  for (size_t i = 0; i < num.features.size(); ++i) {
    if (std::abs(tight.features[i].pp_x / num.features[i].pp_x - 1) > 2e-6) break;
    EXPECT_NEAR(cf.features[i].pp_x / num.features[i].pp_x, 1.0, 1e-5) << "bin " << i;
    EXPECT_NEAR(cf.features[i].pp_y / num.features[i].pp_y, 1.0, 1e-5) << "bin " << i;
    ++compared;
  }
  EXPECT_GE(compared, 25u);  // at least 2000 -> 1750 rpm
}

// Dead-band cases at periodic speeds, settled first: the closed form (inside) and the numerical
// path alone give the same pk-pk to 1e-9 relative, both at rtol 1e-12.
TEST(DeadbandEvents, ClosedFormAgreesWithNumericalPkPk) {
  struct Case {
    Model model;
    double rpm;
  };
  std::vector<Case> cases;
  // Speeds where the orbit passes through the dead band (most orbits at 20-30 um go round it).
  Model pw;
  pw.db = 20e-6;
  cases.push_back({pw, 1600.0});
  pw.db = 30e-6;
  for (double rpm : {1900.0, 2100.0}) cases.push_back({pw, rpm});
  pw.db = 50e-6;
  for (double rpm : {1100.0, 1800.0, 2200.0}) cases.push_back({pw, rpm});
  cases.push_back({ReboundRepro(), 1750.0});
  for (const auto& c : cases) {
    IntegratorOptions a, b;
    a.rtol = b.rtol = 1e-12;
    b.closed_form = false;
    const State s0 = LinearSteadyState(c.model, RpmToRadPerSec(c.rpm), 0.0);
    // Settle on the numerical path, then measure both from the same state.
    const auto settled = test::RunConstant(c.model, c.rpm, s0, 200, 0, 128, b);
    ASSERT_TRUE(settled.status.ok) << settled.status.message;
    const auto ra = test::RunConstant(c.model, c.rpm, settled.end.s, 0, 20, 256, a);
    const auto rb = test::RunConstant(c.model, c.rpm, settled.end.s, 0, 20, 256, b);
    ASSERT_TRUE(ra.status.ok && rb.status.ok) << ra.status.message << rb.status.message;
    EXPECT_GT(ra.stats.closed_form_steps, 0) << c.rpm;
    EXPECT_EQ(ra.stats.events, rb.stats.events) << c.rpm;
    EXPECT_NEAR(test::PkPk(ra.x) / test::PkPk(rb.x), 1.0, 1e-9) << c.rpm;
    EXPECT_NEAR(test::PkPk(ra.y) / test::PkPk(rb.y), 1.0, 1e-9) << c.rpm;
  }
}

}  // namespace
}  // namespace rubid
