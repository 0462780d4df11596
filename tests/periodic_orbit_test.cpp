// Periodic orbits by shooting: the linear rotor's multipliers against the Jeffcott eigenvalues,
// and the Jet monodromy against a central finite-difference monodromy through contact, impacts
// and the dead band.
#include "rubid/bifurcation/periodic_orbit.h"

#include <gtest/gtest.h>

#include <complex>
#include <vector>

#include "rubid/simulate/events.h"
#include "rubid/simulate/sweep.h"

namespace rubid {
namespace {

// Settled from rest at a speed (the state at a keyphasor mark): a guess near the stable orbit.
State SettledState(const Model& m, double rpm, int revs) {
  Phase ph;
  EXPECT_TRUE(Settle(m, rpm, StartState::kRest, revs, IntegratorOptions{}, &ph).ok);
  return ph.s;
}

TEST(PeriodicOrbit, LinearRotorMultipliersAreJeffcottExponentials) {
  Model m;
  m.d = 5e-3;  // contact far away
  for (double rpm : {1200.0, 1600.0, 2000.0}) {
    const PeriodicOrbit orb = FindPeriodicOrbit(m, rpm, State{}, PeriodicOrbitOptions{});
    ASSERT_TRUE(orb.converged) << orb.message;
    EXPECT_EQ(orb.contacts_per_period, 0);
    EXPECT_TRUE(orb.stable);
    // m s^2 + c s + k = 0, each root twice (x and y decouple): mu = exp(s T).
    const double T = 60.0 / rpm;
    const std::complex<double> disc = std::sqrt(std::complex<double>(m.c * m.c - 4 * m.m * m.k));
    const std::complex<double> s1 = (-m.c + disc) / (2 * m.m), s2 = (-m.c - disc) / (2 * m.m);
    std::vector<std::complex<double>> want = {std::exp(s1 * T), std::exp(s1 * T),
                                              std::exp(s2 * T), std::exp(s2 * T)};
    for (int i = 0; i < 4; ++i) {
      double best = 1e9;
      for (size_t j = 0; j < want.size(); ++j) best = std::min(best, std::abs(orb.multipliers[i] - want[j]));
      EXPECT_LT(best, 1e-10) << rpm << " rpm, multiplier " << orb.multipliers[i];
    }
    // And the orbit is the Jeffcott steady state.
    const State lin = LinearSteadyState(m, 2 * 3.141592653589793 * rpm / 60, 0.0);
    EXPECT_NEAR(orb.state.x, lin.x, 1e-12);
    EXPECT_NEAR(orb.state.y, lin.y, 1e-12);
  }
}

// Jet monodromy against central differences of double simulations, relative to its largest entry.
void ExpectMonodromyMatchesFiniteDifferences(const Model& m, double rpm, int settle) {
  PeriodicOrbitOptions o;
  const PeriodicOrbit orb = FindPeriodicOrbit(m, rpm, SettledState(m, rpm, settle), o);
  ASSERT_TRUE(orb.converged) << orb.message;
  ASSERT_GT(orb.contacts_per_period, 0) << "the orbit should touch the stator";
  const double w = 2 * 3.141592653589793 * rpm / 60;
  const double scale[4] = {1.0, 1.0, w, w};
  Eigen::Matrix4d fd;
  for (int j = 0; j < 4; ++j) {
    const double h = 1e-4 * 1e-4 * scale[j];  // 0.1 um (velocities: 0.1 um times omega)
    State xp = orb.state, xm = orb.state;
    double* cp[4] = {&xp.x, &xp.y, &xp.vx, &xp.vy};
    double* cm[4] = {&xm.x, &xm.y, &xm.vx, &xm.vy};
    *cp[j] += h;
    *cm[j] -= h;
    const ReturnMap p = EvaluateReturnMap(m, rpm, xp, o, false);
    const ReturnMap q = EvaluateReturnMap(m, rpm, xm, o, false);
    ASSERT_TRUE(p.ok && q.ok);
    fd(0, j) = (p.image.x - q.image.x) / (2 * h);
    fd(1, j) = (p.image.y - q.image.y) / (2 * h);
    fd(2, j) = (p.image.vx - q.image.vx) / (2 * h);
    fd(3, j) = (p.image.vy - q.image.vy) / (2 * h);
  }
  // Compare in length units (velocities / omega) so that every entry counts alike.
  const Eigen::Matrix4d D = Eigen::Vector4d(1, 1, 1 / w, 1 / w).asDiagonal();
  const Eigen::Matrix4d Di = Eigen::Vector4d(1, 1, w, w).asDiagonal();
  const Eigen::Matrix4d a = D * orb.monodromy * Di, b = D * fd * Di;
  EXPECT_LT((a - b).cwiseAbs().maxCoeff() / a.cwiseAbs().maxCoeff(), 1e-6)
      << "Jet\n" << a << "\nfinite differences\n" << b;
}

TEST(PeriodicOrbit, MonodromyMatchesFiniteDifferencesThroughContact) {
  Model m;  // piecewise, d = 0.1 mm: rubbing every revolution at 1500 rpm
  ExpectMonodromyMatchesFiniteDifferences(m, 1500, 300);
}

TEST(PeriodicOrbit, MonodromyMatchesFiniteDifferencesThroughImpacts) {
  Model m;
  m.law = ContactLaw::kRebound;
  m.nu = 0.5;
  ExpectMonodromyMatchesFiniteDifferences(m, 1500, 300);
}

TEST(PeriodicOrbit, MonodromyMatchesFiniteDifferencesThroughSticking) {
  Model m;
  m.law = ContactLaw::kRebound;
  m.W = 3.0;  // a static load toward the stop (+y): impacts chatter down and the rotor sticks
  m.W_angle = 3.141592653589793 / 2;
  const double rpm = 1400;
  const PeriodicOrbit orb = FindPeriodicOrbit(m, rpm, SettledState(m, rpm, 300), PeriodicOrbitOptions{});
  ASSERT_TRUE(orb.converged) << orb.message;
  IntegratorOptions io;
  io.record_events = true;
  SimulationStats stats;
  Phase ph;
  ph.s = orb.state;
  const SpeedProfile hold = SpeedProfile::Constant(rpm);
  ph.mode = ConsistentMode(m, hold, 0.0, ph.s);
  ASSERT_TRUE(Advance(m, hold, io, &ph, 60.0 / rpm, {},
                      static_cast<std::vector<SampleT<double>>*>(nullptr), &stats).ok);
  int releases = 0;
  for (const auto& e : stats.log) releases += e.kind == static_cast<int>(EventKind::kRelease);
  ASSERT_GT(releases, 0) << "the orbit should stick to the stop and be released";
  ExpectMonodromyMatchesFiniteDifferences(m, rpm, 300);
}

TEST(PeriodicOrbit, MonodromyMatchesFiniteDifferencesThroughTheDeadBand) {
  Model m;
  m.db = 20e-6;
  ExpectMonodromyMatchesFiniteDifferences(m, 1500, 300);
}

TEST(PeriodicOrbit, FailingSimulationIsAFailedResultNotACrash) {
  Model m;
  PeriodicOrbitOptions o;
  o.integrator.max_steps_per_rev = 1;  // no revolution fits the budget
  const PeriodicOrbit orb = FindPeriodicOrbit(m, 1500, State{}, o);
  EXPECT_FALSE(orb.converged);
  EXPECT_FALSE(orb.message.empty());
}

}  // namespace
}  // namespace rubid
