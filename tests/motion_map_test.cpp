// The motion map against independent truth: the stepped sweeps it is made of (bit for bit), the
// linear Jeffcott rotor (pk-pk and Floquet multipliers in closed form), the paper's e = 60 um
// case (period 2, non-periodic, period 1 along an up-sweep), the Lyapunov exponent of a stable
// orbit against its Floquet multipliers, and thread-count independence.
#include "rubid/bifurcation/motion_map.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rubid/util/units.h"

namespace rubid {
namespace {

MotionMapOptions Small() {
  MotionMapOptions o;
  o.sweep.settle_revs = 150;
  o.sweep.measure_revs = 24;
  return o;
}

MotionMap Compute(const Model& m, const MotionMapOptions& o) {
  MotionMap map;
  std::string why;
  EXPECT_TRUE(ComputeMotionMap(m, o, &map, &why)) << why;
  return map;
}

// Each column is a stepped sweep up from rest and down from its top: the same pk-pk and period,
// bit for bit, as SteppedSweep over the same speeds with the same options.
TEST(MotionMap, CellsAgreeWithTheSteppedSweepsTheyCameFrom) {
  MotionMapOptions o = Small();
  o.from_rpm = 1500;
  o.to_rpm = 1800;
  o.step_rpm = 50;
  o.parameter = "d";
  o.param_from = 0.1e-3;
  o.param_to = 0.5e-3;
  o.param_count = 2;
  const MotionMap map = Compute(Model{}, o);
  ASSERT_EQ(map.values.size(), 2u);
  const size_t ns = map.swept_values.size();
  for (size_t v = 0; v < map.values.size(); ++v) {
    Model m;
    m.d = map.values[v];
    std::vector<double> speeds = map.swept_values;
    speeds.insert(speeds.end(), map.swept_values.rbegin(), map.swept_values.rend());
    Phase ph;
    ASSERT_TRUE(Settle(m, speeds.front(), StartState::kRest, 0, o.sweep.integrator, &ph).ok);
    std::vector<SweepPoint> pts;
    ASSERT_TRUE(SteppedSweep(m, speeds, o.sweep, &ph, &pts).ok);
    for (size_t s = 0; s < ns; ++s) {
      const MotionCell& up = map.Up(v, s);
      const MotionCell& down = map.Down(v, s);
      EXPECT_EQ(up.pp_x, pts[s].features.pp_x) << s;
      EXPECT_EQ(up.pp_y, pts[s].features.pp_y) << s;
      EXPECT_EQ(up.period, pts[s].features.period) << s;
      EXPECT_EQ(down.pp_x, pts[2 * ns - 1 - s].features.pp_x) << s;
      EXPECT_EQ(down.pp_y, pts[2 * ns - 1 - s].features.pp_y) << s;
      EXPECT_EQ(down.period, pts[2 * ns - 1 - s].features.period) << s;
    }
  }
  // d = 0.1 mm rubs at 1800 rpm (the paper's Fig. 7), d = 0.5 mm is free there on the way up.
  EXPECT_EQ(map.Up(0, ns - 1).motion, MotionType::kPeriodic);
  EXPECT_GT(map.Up(0, ns - 1).contact_events, 0);
}

// Far from the stop the rotor is the linear Jeffcott rotor: no contact, period 1, pk-pk the
// closed form, and the exponent log|exp(lambda T)| = -c T / 2m per revolution of its (complex)
// eigenvalues lambda = -c/2m +- i w_d.
TEST(MotionMap, LinearRegimeIsNoContactWithTheJeffcottAmplitude) {
  MotionMapOptions o;
  o.sweep.settle_revs = 200;  // the slowest transient decays by exp(-0.1 per rev): 2e-9 left
  o.sweep.measure_revs = 12;
  o.from_rpm = 1200;
  o.to_rpm = 2000;
  o.step_rpm = 100;
  o.parameter = "d";
  o.param_from = 2e-3;
  o.param_to = 4e-3;
  o.param_count = 2;
  const Model m;
  const MotionMap map = Compute(m, o);
  for (size_t v = 0; v < map.values.size(); ++v) {
    for (size_t s = 0; s < map.swept_values.size(); ++s) {
      const double rpm = map.swept_values[s];
      const double pp = LinearSteadyPkPk(m, RpmToRadPerSec(rpm));
      const double lle = -m.c / (2 * m.m) * 60.0 / rpm;
      for (const MotionCell* c : {&map.Up(v, s), &map.Down(v, s)}) {
        EXPECT_EQ(c->motion, MotionType::kNoContact) << rpm;
        EXPECT_EQ(c->period, 1) << rpm;
        EXPECT_NEAR(c->pp_x / pp, 1.0, 1e-6) << rpm;
        EXPECT_NEAR(c->pp_y / pp, 1.0, 1e-6) << rpm;
        EXPECT_NEAR(c->lle_per_rev, lle, 1e-6 * std::abs(lle)) << rpm;
      }
    }
  }
}

// A dead band makes events every revolution but no contact with the stop: with a 1 N static
// load the orbit's centre sits off the bearing centre and at 1000 rpm the orbit leaves and
// re-enters the 30 um clearance every turn (about two events a revolution, checked below). Far
// from the stop every cell is still no contact; the same model at d = 0.1 mm rubs at 1800 rpm.
TEST(MotionMap, DeadBandEventsAreNotContact) {
  MotionMapOptions o = Small();
  o.from_rpm = 1000;
  o.to_rpm = 1800;
  o.step_rpm = 400;
  o.parameter = "d";
  o.param_from = 0.1e-3;
  o.param_to = 3e-3;
  o.param_count = 2;
  Model m;
  m.db = 30e-6;
  m.W = 1.0;
  m.W_angle = -kPi / 2;
  const MotionMap map = Compute(m, o);
  {  // the premise: dead-band events in the far column's holds
    Model far = m;
    far.d = 3e-3;
    Phase ph;
    ASSERT_TRUE(Settle(far, 1000, StartState::kRest, 0, o.sweep.integrator, &ph).ok);
    std::vector<SweepPoint> pts;
    SimulationStats stats;
    ASSERT_TRUE(SteppedSweep(far, {1000.0}, o.sweep, &ph, &pts, &stats).ok);
    EXPECT_GT(stats.events, o.sweep.settle_revs + o.sweep.measure_revs) << "no dead-band events";
  }
  for (size_t s = 0; s < map.swept_values.size(); ++s) {
    EXPECT_EQ(map.Up(1, s).motion, MotionType::kNoContact) << map.swept_values[s];
    EXPECT_EQ(map.Down(1, s).motion, MotionType::kNoContact) << map.swept_values[s];
    EXPECT_EQ(map.Up(1, s).contact_events, 0);
  }
  EXPECT_GT(map.Up(0, 2).contact_events, 0);
  EXPECT_NE(map.Up(0, 2).motion, MotionType::kNoContact);
}

// A map of two parameters: K_c stepped at a fixed 1800 rpm (d = 0.1 mm, rubbing), the phase
// carried from hold to hold as a stepped sweep carries it in speed — the same pk-pk bit for bit
// as SteppedSweep hold by hold with the model changed between them.
TEST(MotionMap, TwoParameterCellsAgreeWithTheSteppedParameterSweep) {
  MotionMapOptions o = Small();
  o.swept = "Kc";
  o.swept_from = 1000 * 35000.0;
  o.swept_to = 3000 * 35000.0;
  o.swept_step = 1000 * 35000.0;
  o.fixed_rpm = 1800;
  o.parameter = "mu";
  o.param_from = 0.1;
  o.param_count = 1;
  const MotionMap map = Compute(Model{}, o);
  ASSERT_EQ(map.swept_values.size(), 3u);
  Model m;
  m.Kc = map.swept_values[0];
  Phase ph;
  ASSERT_TRUE(Settle(m, 1800, StartState::kRest, 0, o.sweep.integrator, &ph).ok);
  std::vector<size_t> order = {0, 1, 2, 2, 1, 0};
  for (size_t k = 0; k < order.size(); ++k) {
    m.Kc = map.swept_values[order[k]];
    std::vector<SweepPoint> pts;
    ASSERT_TRUE(SteppedSweep(m, {1800.0}, o.sweep, &ph, &pts).ok);
    const MotionCell& c = k < 3 ? map.Up(0, order[k]) : map.Down(0, order[k]);
    EXPECT_EQ(c.pp_x, pts[0].features.pp_x) << k;
    EXPECT_EQ(c.pp_y, pts[0].features.pp_y) << k;
    EXPECT_EQ(c.speed_rpm, 1800.0);
    EXPECT_EQ(c.motion, MotionType::kPeriodic) << k;  // d = 0.1 mm rubs at 1800 rpm (Fig. 7)
  }
}

// Two parameters in the linear regime: e stepped at 1500 rpm far from the stop; pk-pk is the
// Jeffcott amplitude, proportional to e.
TEST(MotionMap, TwoParameterLinearRegimeIsTheJeffcottAmplitude) {
  MotionMapOptions o;
  o.sweep.settle_revs = 200;
  o.sweep.measure_revs = 12;
  o.swept = "e";
  o.swept_from = 20e-6;
  o.swept_to = 60e-6;
  o.swept_step = 10e-6;
  o.fixed_rpm = 1500;
  o.parameter = "d";
  o.param_from = 3e-3;
  o.param_to = 4e-3;
  o.param_count = 2;
  const MotionMap map = Compute(Model{}, o);
  ASSERT_EQ(map.swept_values.size(), 5u);
  for (size_t v = 0; v < map.values.size(); ++v) {
    for (size_t s = 0; s < map.swept_values.size(); ++s) {
      Model m;
      m.e = map.swept_values[s];
      const double pp = LinearSteadyPkPk(m, RpmToRadPerSec(1500));
      for (const MotionCell* c : {&map.Up(v, s), &map.Down(v, s)}) {
        EXPECT_EQ(c->motion, MotionType::kNoContact) << m.e;
        EXPECT_NEAR(c->pp_x / pp, 1.0, 1e-6) << m.e;
        EXPECT_NEAR(c->pp_y / pp, 1.0, 1e-6) << m.e;
      }
    }
  }
}

// The paper's e = 60 um, d = 0.1 mm case (docs/model.md, the independent simulator's finding):
// in a stepped up-sweep, period 2 (one contact every two revolutions) up to 1525 rpm, not periodic
// at 1550-1575 rpm, period 1 from 1600 rpm. The non-periodic cells' exponent was measured at
// -0.012..+0.015 per revolution (200 revolutions; 4000 give -0.007 at 1550 rpm): within the
// quasi-periodic band, far from the stable orbits' -0.12..-0.16 and the chaotic cells' 0.28+.
TEST(MotionMap, PaperLargeUnbalanceCaseAlongAnUpSweep) {
  MotionMapOptions o;
  o.sweep.settle_revs = 152;  // the sweep test's settle (tests/sweep_test.cpp)
  o.sweep.measure_revs = 48;
  o.from_rpm = 1300;
  o.to_rpm = 1700;
  o.step_rpm = 25;
  o.parameter = "e";
  o.param_from = 0.06e-3;
  o.param_count = 1;
  Model m;
  m.d = 0.1e-3;
  const MotionMap map = Compute(m, o);
  for (size_t s = 0; s < map.swept_values.size(); ++s) {
    const MotionCell& c = map.Up(0, s);
    const double rpm = c.speed_rpm;
    if (rpm <= 1525) {
      EXPECT_EQ(MotionName(c.motion, c.period), "period-2") << rpm;
    } else if (rpm < 1600) {
      EXPECT_EQ(c.period, 0) << rpm;
      EXPECT_TRUE(c.motion == MotionType::kQuasiPeriodic || c.motion == MotionType::kChaotic)
          << rpm << " " << MotionName(c.motion, c.period) << " lle " << c.lle_per_rev;
    } else {
      EXPECT_EQ(MotionName(c.motion, c.period), "period-1") << rpm;
    }
    if (c.period > 0) EXPECT_LT(c.lle_per_rev, -0.05) << rpm;  // stable, away from a bifurcation
  }
}

// A stable rubbing period-1 orbit (d = 0.1 mm, 1800 rpm): the tangent-vector exponent over 400
// revolutions equals log of the largest |Floquet multiplier| of the one-revolution map. The
// finite average of a complex pair's rotating tangent vector is off by at most
// log(condition of the eigenbasis) / revolutions, and here both pairs share the modulus
// exp(-c T / 2m) (y does not depend on x, docs/map.md), so the vector never aligns: measured
// 6e-4 off; 2e-3 allowed.
TEST(MotionMap, LyapunovExponentOfAStableOrbitIsItsFloquetMultiplier) {
  Model m;
  m.d = 0.1e-3;
  const double rpm = 1800;
  IntegratorOptions io;
  Phase ph;
  ASSERT_TRUE(Settle(m, rpm, StartState::kLinear, 400, io, &ph).ok);
  Phase orbit = ph;
  Eigen::Matrix4d j;
  ASSERT_TRUE(SectionMapJacobian(m, rpm, 1, io, &orbit, &j).ok);
  // On the orbit: one revolution returns to the start.
  EXPECT_NEAR(orbit.s.y, ph.s.y, 1e-9 * std::abs(m.d));
  const Eigen::EigenSolver<Eigen::Matrix4d> es(j, false);
  const double rho = es.eigenvalues().cwiseAbs().maxCoeff();
  ASSERT_LT(rho, 1.0);
  double lle = 0;
  ASSERT_TRUE(LargestLyapunovPerRev(m, rpm, 400, 20, io, &ph, &lle).ok);
  EXPECT_LT(lle, 0);
  EXPECT_NEAR(lle, std::log(rho), 2e-3) << "multipliers " << es.eigenvalues().transpose();
  // And against a finite-difference Jacobian of the map, so the Jets' event terms are checked too.
  Eigen::Matrix4d fd;
  const double w = RpmToRadPerSec(rpm);
  for (int k = 0; k < 4; ++k) {
    const double h = k < 2 ? 1e-8 : 1e-8 * w;
    Phase a = orbit, b = orbit;
    double* pa[4] = {&a.s.x, &a.s.y, &a.s.vx, &a.s.vy};
    double* pb[4] = {&b.s.x, &b.s.y, &b.s.vx, &b.s.vy};
    *pa[k] += h;
    *pb[k] -= h;
    a.h = b.h = 0;
    const std::vector<double> none;
    std::vector<SampleT<double>>* ns = nullptr;
    const SpeedProfile hold = SpeedProfile::Constant(rpm);
    a.mode = ConsistentMode(m, hold, 0.0, a.s);
    b.mode = ConsistentMode(m, hold, 0.0, b.s);
    ASSERT_TRUE(Advance(m, hold, io, &a, 60.0 / rpm, none, ns).ok);
    ASSERT_TRUE(Advance(m, hold, io, &b, 60.0 / rpm, none, ns).ok);
    const double* qa[4] = {&a.s.x, &a.s.y, &a.s.vx, &a.s.vy};
    const double* qb[4] = {&b.s.x, &b.s.y, &b.s.vx, &b.s.vy};
    for (int i = 0; i < 4; ++i) fd(i, k) = (*qa[i] - *qb[i]) / (2 * h);
  }
  Eigen::Matrix4d jj;
  Phase again = orbit;
  ASSERT_TRUE(SectionMapJacobian(m, rpm, 1, io, &again, &jj).ok);
  const Eigen::Vector4d scale(1.0, 1.0, 1.0 / w, 1.0 / w);
  const Eigen::Matrix4d rel = scale.asDiagonal() * (jj - fd) * scale.cwiseInverse().asDiagonal();
  const Eigen::Matrix4d ref = scale.asDiagonal() * jj * scale.cwiseInverse().asDiagonal();
  EXPECT_LT(rel.cwiseAbs().maxCoeff(), 1e-7 * ref.cwiseAbs().maxCoeff()) << jj << "\n" << fd;
}

// Columns in one thread or two: the same map, bit for bit, classes and exponents included.
TEST(MotionMap, SameMapWithOneAndTwoThreads) {
  MotionMapOptions o = Small();
  o.from_rpm = 1450;
  o.to_rpm = 1750;
  o.step_rpm = 50;
  o.parameter = "Kc";
  o.param_from = 1000 * 35000.0;
  o.param_to = 4000 * 35000.0;
  o.param_count = 3;
  o.threads = 1;
  const MotionMap one = Compute(Model{}, o);
  o.threads = 2;
  const MotionMap two = Compute(Model{}, o);
  ASSERT_EQ(one.up.size(), two.up.size());
  for (size_t i = 0; i < one.up.size(); ++i) {
    for (auto dir : {&MotionMap::up, &MotionMap::down}) {
      const MotionCell& a = (one.*dir)[i];
      const MotionCell& b = (two.*dir)[i];
      EXPECT_EQ(a.motion, b.motion) << i;
      EXPECT_EQ(a.period, b.period) << i;
      EXPECT_EQ(a.pp_x, b.pp_x) << i;
      EXPECT_EQ(a.pp_y, b.pp_y) << i;
      EXPECT_EQ(a.lle_per_rev, b.lle_per_rev) << i;
    }
  }
}

// Stopping a clearly chaotic or clearly contracting estimate early changes no class: d = 0.1 mm
// and 0.15 mm below the critical speed, where chaotic (+0.28 and more) and period-n cells lie.
TEST(MotionMap, EarlyStopOfTheExponentKeepsEveryClass) {
  MotionMapOptions o = Small();
  o.from_rpm = 1400;
  o.to_rpm = 1560;
  o.step_rpm = 20;
  o.parameter = "d";
  o.param_from = 0.05e-3;
  o.param_to = 0.15e-3;
  o.param_count = 3;
  const MotionMap early = Compute(Model{}, o);
  o.lle_early_revs = 0;
  const MotionMap full = Compute(Model{}, o);
  int chaotic = 0;
  for (size_t i = 0; i < full.up.size(); ++i) {
    for (auto dir : {&MotionMap::up, &MotionMap::down}) {
      EXPECT_EQ((early.*dir)[i].motion, (full.*dir)[i].motion) << (full.*dir)[i].speed_rpm;
      chaotic += (full.*dir)[i].motion == MotionType::kChaotic;
    }
  }
  EXPECT_GT(chaotic, 0);  // the early stop was exercised
}

// A cell whose simulation fails (a step budget too small for rubbing) is a failed cell with the
// integrator's message, the rest of its direction "not run"; cells before it are computed.
TEST(MotionMap, FailingSimulationIsAFailedCellNotACrash) {
  MotionMapOptions o = Small();
  o.from_rpm = 1000;
  o.to_rpm = 1800;
  o.step_rpm = 200;
  o.parameter = "d";
  o.param_from = 0.1e-3;
  o.param_count = 1;
  o.sweep.integrator.max_steps_per_rev = 10;  // free flight takes one closed-form step, rubbing more
  o.sweep.integrator.closed_form_step_revs = 0.5 / 10;
  const MotionMap map = Compute(Model{}, o);
  bool failed = false;
  for (size_t s = 0; s < map.swept_values.size(); ++s) {
    const MotionCell& c = map.Up(0, s);
    if (!failed && c.motion == MotionType::kFailed) {
      failed = true;
      EXPECT_NE(c.message.find("budget"), std::string::npos) << c.message;
    } else if (failed) {
      EXPECT_EQ(c.motion, MotionType::kFailed);
      EXPECT_NE(c.message.find("not run"), std::string::npos) << c.message;
    } else {
      EXPECT_TRUE(c.message.empty()) << c.speed_rpm;
    }
  }
  EXPECT_TRUE(failed);
  EXPECT_EQ(map.Up(0, 0).motion, MotionType::kNoContact);  // 1000 rpm: free
}

// Options are checked before anything runs.
TEST(MotionMap, RefusesBadOptions) {
  MotionMap map;
  std::string why;
  MotionMapOptions o;
  o.parameter = "zeta";
  EXPECT_FALSE(ComputeMotionMap(Model{}, o, &map, &why));
  EXPECT_NE(why.find("zeta"), std::string::npos);
  o = MotionMapOptions{};
  o.param_from = -1e-3;  // a negative clearance
  EXPECT_FALSE(ComputeMotionMap(Model{}, o, &map, &why));
  EXPECT_NE(why.find("d = "), std::string::npos) << why;
  o = MotionMapOptions{};
  o.swept = "d";  // the same as the parameter axis
  o.swept_from = 0.1e-3;
  o.swept_to = 0.2e-3;
  o.swept_step = 0.05e-3;
  EXPECT_FALSE(ComputeMotionMap(Model{}, o, &map, &why));
  EXPECT_NE(why.find("both"), std::string::npos) << why;
}

}  // namespace
}  // namespace rubid
