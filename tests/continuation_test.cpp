// Continuation in speed: the linear rotor's branch (Jeffcott multipliers, no bifurcation), stable
// points against stepped sweeps, and the paper's d = 0.5 mm case, whose folds bracket the jumps
// of stepped sweeps up from rest and down from the top with an unstable branch between them.
#include "rubid/bifurcation/continuation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "rubid/simulate/sweep.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

TEST(Continuation, LinearRotorBranchHasJeffcottMultipliersAndNoBifurcation) {
  Model m;
  m.d = 5e-3;  // contact far away
  const BranchSet set = TraceBranches(m, 1200, 2000, ContinuationOptions{});
  ASSERT_TRUE(set.ok) << set.message;
  ASSERT_EQ(set.branches.size(), 1u);
  const Branch& b = set.branches[0];
  EXPECT_NEAR(b.points.front().orbit.speed_rpm, 1200, 1e-9);
  EXPECT_NEAR(b.points.back().orbit.speed_rpm, 2000, 1e-9);
  const std::complex<double> disc = std::sqrt(std::complex<double>(m.c * m.c - 4 * m.m * m.k));
  const std::complex<double> s1 = (-m.c + disc) / (2 * m.m), s2 = (-m.c - disc) / (2 * m.m);
  for (const BranchPoint& p : b.points) {
    EXPECT_EQ(p.bifurcation, BifurcationKind::kNone) << p.orbit.speed_rpm << " rpm";
    EXPECT_TRUE(p.orbit.stable);
    EXPECT_EQ(p.orbit.contacts_per_period, 0);
    EXPECT_GT(p.speed_tangent, 0);  // no fold: the speed only increases
    const double T = 60.0 / p.orbit.speed_rpm;
    for (int i = 0; i < 4; ++i) {
      const std::complex<double> mu = p.orbit.multipliers[i];
      const double err = std::min(std::abs(mu - std::exp(s1 * T)), std::abs(mu - std::exp(s2 * T)));
      EXPECT_LT(err, 1e-10) << p.orbit.speed_rpm << " rpm: " << mu;
    }
    // The branch is the Jeffcott response: pk-pk 2 m e w^2 / |k - m w^2 + i c w|.
    EXPECT_NEAR(p.features.amp_1x_x, LinearSteadyPkPk(m, 2 * 3.141592653589793 * p.orbit.speed_rpm / 60),
                1e-8 * p.features.amp_1x_x);  // Newton converges to 1e-9 of the orbit
  }
}

// Stable points well away from any bifurcation (and with every multiplier well inside the unit
// circle, so that the sweep's settling reaches 1e-6) of the branches through a speed range.
std::vector<const BranchPoint*> SettlingPoints(const Branch& b) {
  std::vector<const BranchPoint*> out;
  for (const BranchPoint& p : b.points) {
    bool near = false;
    for (const BranchPoint& q : b.points) {
      near = near || (q.bifurcation != BifurcationKind::kNone &&
                      std::abs(q.orbit.speed_rpm - p.orbit.speed_rpm) < 10);
    }
    if (p.orbit.stable && p.orbit.max_abs_multiplier < 0.95 && !near) out.push_back(&p);
  }
  return out;
}

// pk-pk of stepped sweeps (settling 400 revolutions at each speed) over the given speeds.
std::vector<double> SweepPkPk(const Model& m, std::vector<double> speeds, bool up) {
  std::sort(speeds.begin(), speeds.end());
  if (!up) std::reverse(speeds.begin(), speeds.end());
  Phase ph;
  EXPECT_TRUE(Settle(m, speeds.front(), StartState::kRest, 400, IntegratorOptions{}, &ph).ok);
  SweepOptions so;
  so.settle_revs = 400;
  so.measure_revs = 6;
  std::vector<SweepPoint> pts;
  EXPECT_TRUE(SteppedSweep(m, speeds, so, &ph, &pts).ok);
  std::vector<double> pp;
  for (const SweepPoint& p : pts) pp.push_back(std::max(p.features.pp_x, p.features.pp_y));
  if (!up) std::reverse(pp.begin(), pp.end());
  return pp;  // in increasing speed
}

TEST(Continuation, StablePointsEqualSteppedSweeps) {
  Model m;
  m.d = 5e-4;  // the paper's 0.5 mm: a contact branch, a linear one above it, unstable between
  const BranchSet set = TraceBranches(m, 1200, 2000, ContinuationOptions{});
  ASSERT_TRUE(set.ok) << set.message;
  // The up-sweep from rest at 1200 rpm rides branch 1, the down-sweep from rest at 2000 rpm the
  // branch through 2000 rpm that no contact touches.
  int checked = 0;
  for (const Branch& b : set.branches) {
    const std::vector<const BranchPoint*> pts = SettlingPoints(b);
    if (pts.empty()) continue;
    std::vector<double> speeds;
    for (const BranchPoint* p : pts) speeds.push_back(p->orbit.speed_rpm);
    const std::vector<double> up = SweepPkPk(m, speeds, true), down = SweepPkPk(m, speeds, false);
    std::vector<const BranchPoint*> sorted = pts;
    std::sort(sorted.begin(), sorted.end(), [](auto* a, auto* c) { return a->orbit.speed_rpm < c->orbit.speed_rpm; });
    for (size_t i = 0; i < sorted.size(); ++i) {
      const double pp = std::max(sorted[i]->features.pp_x, sorted[i]->features.pp_y);
      const double err = std::min(std::abs(up[i] - pp), std::abs(down[i] - pp)) / pp;
      EXPECT_LT(err, 1e-6) << "branch " << b.id << " at " << sorted[i]->orbit.speed_rpm
                           << " rpm: " << pp * 1e6 << " um, sweeps " << up[i] * 1e6 << " / "
                           << down[i] * 1e6 << " um";
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}

// The last speed before a stepped sweep's pk-pk jumps by more than a quarter (in sweep order).
double JumpSpeed(const std::vector<SweepPoint>& pts) {
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const double a = pts[i].features.pp_x, b = pts[i + 1].features.pp_x;
    if (std::abs(a - b) > 0.25 * std::max(a, b)) return pts[i].features.speed_rpm;
  }
  return NAN;
}

// The last speed before a stepped sweep's orbit stops being a circle (the isotropic rotor's
// orbit without contact, pk-pk x = y): where a sweep on the no-contact branch jumps onto the
// contact branch.
double ContactSpeed(const std::vector<SweepPoint>& pts) {
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const Features& f = pts[i + 1].features;
    if (std::abs(f.pp_x - f.pp_y) > 1e-3 * f.pp_x) return pts[i].features.speed_rpm;
  }
  return NAN;
}

TEST(Continuation, PaperCaseFoldsBracketTheJumpsOfSteppedSweeps) {
  Model m;
  m.d = 5e-4;
  const double lo = 1200, hi = 2800, step = 10;
  const BranchSet set = TraceBranches(m, lo, hi, ContinuationOptions{});
  ASSERT_TRUE(set.ok) << set.message;
  // One seeded branch: from 1200 rpm up the contact branch to its fold, back along the unstable
  // branch to where it grazes the linear branch (a fold at a corner), and up the linear branch.
  // (The others are switched onto at its period doublings.)
  int seeded = 0;
  for (const Branch& x : set.branches) seeded += x.from_branch == 0;
  ASSERT_EQ(seeded, 1);
  const Branch& b = set.branches[0];
  std::vector<size_t> folds;
  for (size_t i = 0; i < b.points.size(); ++i) {
    if (b.points[i].bifurcation == BifurcationKind::kFold) folds.push_back(i);
  }
  ASSERT_EQ(folds.size(), 2u);
  const BranchPoint& upper = b.points[folds[0]];
  const BranchPoint& lower = b.points[folds[1]];
  ASSERT_GT(upper.orbit.speed_rpm, lower.orbit.speed_rpm);
  // The smooth fold: a real multiplier at +1 and the branch vertical in speed.
  EXPECT_LT(std::abs(upper.speed_tangent), 1e-3);
  double nearest = 1e9;
  for (const auto& mu : upper.orbit.multipliers) nearest = std::min(nearest, std::abs(mu - 1.0));
  EXPECT_LT(nearest, 1e-2);
  // Between the folds every point is unstable; before the first and after the second, the
  // branch's points with no bifurcation nearby are stable.
  for (size_t i = folds[0] + 1; i < folds[1]; ++i) EXPECT_FALSE(b.points[i].orbit.stable) << b.points[i].orbit.speed_rpm;
  EXPECT_TRUE(b.points.back().orbit.stable);
  EXPECT_GT(folds[1] - folds[0], 10u);

  std::vector<double> speeds;
  for (double s = lo; s <= hi + 1e-9; s += step) speeds.push_back(s);
  SweepOptions so;
  so.settle_revs = 100;
  so.measure_revs = 12;
  Phase ph;
  ASSERT_TRUE(Settle(m, lo, StartState::kRest, 300, so.integrator, &ph).ok);
  std::vector<SweepPoint> up, down;
  ASSERT_TRUE(SteppedSweep(m, speeds, so, &ph, &up).ok);
  std::reverse(speeds.begin(), speeds.end());
  ASSERT_TRUE(Settle(m, hi, StartState::kRest, 300, so.integrator, &ph).ok);
  ASSERT_TRUE(SteppedSweep(m, speeds, so, &ph, &down).ok);
  const double jump_up = JumpSpeed(up), jump_down = ContactSpeed(down);
  // The up-sweep holds the upper branch up to its fold and jumps down within a step of it (the
  // first speed past the fold may still hold: the motion lingers near a fold for many
  // revolutions); the down-sweep holds the linear branch down to the lower fold, where the
  // orbit grazes, and jumps up onto the contact branch in the next step.
  EXPECT_LE(std::abs(jump_up - upper.orbit.speed_rpm), step);
  EXPECT_GE(jump_down, lower.orbit.speed_rpm - 0.1);
  EXPECT_LE(jump_down - step, lower.orbit.speed_rpm + 0.1);
  // Located to 0.1 rpm: 0.2 rpm past the upper fold no orbit is left near it.
  PeriodicOrbitOptions po;
  const PeriodicOrbit past = FindPeriodicOrbit(m, upper.orbit.speed_rpm + 0.2, upper.orbit.state, po);
  if (past.converged) {
    EXPECT_GT(std::abs(past.state.y - upper.orbit.state.y) + std::abs(past.state.x - upper.orbit.state.x),
              0.1 * m.d);
  }
  const PeriodicOrbit before = FindPeriodicOrbit(m, upper.orbit.speed_rpm - 0.2, upper.orbit.state, po);
  EXPECT_TRUE(before.converged) << before.message;
}

TEST(Continuation, PeriodDoublingEndsThePeriodOneMotionOfSteppedSweeps) {
  Model m;  // d = 0.1 mm, e = 60 um: the case, period 1 only from about 1580 rpm
  m.e = 60e-6;
  const double lo = 1500, hi = 1700;
  const BranchSet set = TraceBranches(m, lo, hi, ContinuationOptions{});
  ASSERT_TRUE(set.ok) << set.message;
  const BranchPoint* pd = nullptr;
  for (const Branch& b : set.branches) {
    for (const BranchPoint& p : b.points) {
      if (b.period_revs == 1 && p.bifurcation == BifurcationKind::kPeriodDoubling) pd = &p;
    }
  }
  ASSERT_NE(pd, nullptr);
  double nearest = 1e9;
  for (const auto& mu : pd->orbit.multipliers) nearest = std::min(nearest, std::abs(mu + 1.0));
  EXPECT_LT(nearest, 1e-2);  // a multiplier at -1
  // A stepped sweep down from rest at 2000 rpm repeats every revolution down to the period
  // doubling and no longer below it (from rest at 1700 rpm it would land on a period-3 motion).
  std::vector<double> speeds;
  for (double s = 2000; s >= lo - 1e-9; s -= 5) speeds.push_back(s);
  Phase ph;
  ASSERT_TRUE(Settle(m, 2000, StartState::kRest, 300, IntegratorOptions{}, &ph).ok);
  std::vector<SweepPoint> pts;
  ASSERT_TRUE(SteppedSweep(m, speeds, SweepOptions{}, &ph, &pts).ok);
  double last_period_one = NAN;
  for (const SweepPoint& p : pts) {
    if (p.features.period != 1) break;
    last_period_one = p.features.speed_rpm;
  }
  EXPECT_GT(last_period_one, pd->orbit.speed_rpm);
  EXPECT_LT(last_period_one - 5, pd->orbit.speed_rpm);
}

// The paper's d = 0.1 mm case with e = 60 um over a range whose ends are both on period 1
// (below the period doubling at about 1264 rpm and above the one at about 1575 rpm), seeded
// only at the ends (the sweep step spans the range): the seeds give period-1 branches only, so
// a period-2 branch in the set comes from the switch.
ContinuationOptions EndSeededOptions() {
  ContinuationOptions o;
  o.sweep_step_rpm = 1000;
  return o;
}
constexpr double kSwitchLo = 1200, kSwitchHi = 1600;
Model PeriodDoublingCase() {
  Model m;  // d = 0.1 mm
  m.e = 60e-6;
  return m;
}
const BranchSet& SwitchedSet() {
  static const BranchSet set = TraceBranches(PeriodDoublingCase(), kSwitchLo, kSwitchHi, EndSeededOptions());
  return set;
}

// The orbit's state one revolution on: its other keyphasor point when it has period 2.
State OneRevolutionOn(const Model& m, const PeriodicOrbit& orb) {
  PeriodicOrbitOptions one;
  return EvaluateReturnMap(m, orb.speed_rpm, orb.state, one, false).image;
}

Eigen::Vector4d Scaled(const State& s, double w) { return {s.x, s.y, s.vx / w, s.vy / w}; }

TEST(Continuation, PeriodDoublingSwitchesOntoThePeriodTwoBranch) {
  const Model m = PeriodDoublingCase();
  const BranchSet& set = SwitchedSet();
  ASSERT_TRUE(set.ok) << set.message;
  int switched = 0;
  for (const Branch& b : set.branches) {
    if (b.from_branch == 0) {
      EXPECT_EQ(b.period_revs, 1) << "branch " << b.id << ": a seed landed on period " << b.period_revs;
      continue;
    }
    if (b.period_revs != 2) continue;
    ++switched;
    // The parent's period doubling: a multiplier at -1, its eigenvector v.
    const Branch& parent = set.branches.at(b.from_branch - 1);
    const BranchPoint* pd = nullptr;
    for (const BranchPoint& p : parent.points) {
      if (p.bifurcation == BifurcationKind::kPeriodDoubling && std::abs(p.orbit.speed_rpm - b.from_rpm) < 1e-9)
        pd = &p;
    }
    ASSERT_NE(pd, nullptr);
    const double w = RpmToRadPerSec(pd->orbit.speed_rpm);
    Eigen::EigenSolver<Eigen::Matrix4d> es(pd->orbit.monodromy);
    int flip = 0;
    for (int i = 1; i < 4; ++i) {
      if (std::abs(es.eigenvalues()[i] + 1.0) < std::abs(es.eigenvalues()[flip] + 1.0)) flip = i;
    }
    ASSERT_LT(std::abs(es.eigenvalues()[flip] + 1.0), 1e-2);
    Eigen::Vector4d v = es.eigenvectors().col(flip).real();
    v = Eigen::Vector4d(v[0], v[1], v[2] / w, v[3] / w).normalized();
    const Eigen::Vector4d xs = Scaled(pd->orbit.state, w);
    // Near the doubling the two keyphasor points of the period-2 orbit are x1 +/- a v, x1 the
    // period-1 orbit at that speed, and a -> 0 at the doubling (the midpoint's offset is O(a^2)).
    double nearest_rpm = 1e9, smallest = 1e9;
    for (const BranchPoint& p : b.points) {
      const double dist = std::abs(p.orbit.speed_rpm - pd->orbit.speed_rpm);
      nearest_rpm = std::min(nearest_rpm, dist);
      if (dist > 3) continue;
      const Eigen::Vector4d x1 = Scaled(p.orbit.state, w), x2 = Scaled(OneRevolutionOn(m, p.orbit), w);
      const double a = 0.5 * (x1 - x2).norm() / xs.norm();
      if (a > 0.025) continue;
      const PeriodicOrbit one = FindPeriodicOrbit(m, p.orbit.speed_rpm, pd->orbit.state, PeriodicOrbitOptions{});
      ASSERT_TRUE(one.converged) << p.orbit.speed_rpm << " rpm";
      const double mid = (0.5 * (x1 + x2) - Scaled(one.state, w)).norm() / xs.norm();
      EXPECT_GT(std::abs((x1 - x2).normalized().dot(v)), 0.99) << p.orbit.speed_rpm << " rpm";
      EXPECT_LT(mid, 0.1 * a) << p.orbit.speed_rpm << " rpm";
      if (a < smallest) smallest = a;
    }
    EXPECT_LT(nearest_rpm, 3.0) << "no point within 3 rpm of the doubling at " << b.from_rpm;
    EXPECT_LT(smallest, 1e-3);  // the branch reaches the doubling
  }
  EXPECT_GE(switched, 1);
}

// How many stable parts of a branch pass a speed (two inside a hysteresis band between folds).
int StableSheets(const Branch& b, double rpm) {
  int n = 0;
  for (size_t i = 0; i + 1 < b.points.size(); ++i) {
    const PeriodicOrbit& p = b.points[i].orbit;
    const PeriodicOrbit& q = b.points[i + 1].orbit;
    const double lo = std::min(p.speed_rpm, q.speed_rpm), hi = std::max(p.speed_rpm, q.speed_rpm);
    if (p.stable && q.stable && lo <= rpm && rpm < hi) ++n;
  }
  return n;
}

TEST(Continuation, SwitchedPeriodTwoBranchEqualsSteppedSweepsOnPeriodTwo) {
  const Model m = PeriodDoublingCase();
  const BranchSet& set = SwitchedSet();
  ASSERT_TRUE(set.ok) << set.message;
  std::vector<const BranchPoint*> pts;
  for (const Branch& b : set.branches) {
    if (b.from_branch == 0 || b.period_revs != 2) continue;
    // Where the branch has two stable parts the sweep may sit on either: only one part here.
    for (const BranchPoint* p : SettlingPoints(b)) {
      if (StableSheets(b, p->orbit.speed_rpm) == 1) pts.push_back(p);
    }
  }
  ASSERT_FALSE(pts.empty());
  std::sort(pts.begin(), pts.end(), [](auto* a, auto* c) { return a->orbit.speed_rpm > c->orbit.speed_rpm; });
  // A stepped sweep down from rest at the range's top (period 1) through the doubling.
  std::vector<double> speeds = {kSwitchHi};
  for (const BranchPoint* p : pts) speeds.push_back(p->orbit.speed_rpm);
  Phase ph;
  ASSERT_TRUE(Settle(m, kSwitchHi, StartState::kRest, 400, IntegratorOptions{}, &ph).ok);
  SweepOptions so;
  so.settle_revs = 400;
  so.measure_revs = 6;
  std::vector<SweepPoint> sw;
  ASSERT_TRUE(SteppedSweep(m, speeds, so, &ph, &sw).ok);
  int checked = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Features& f = sw[i + 1].features;
    if (f.period != 2) continue;
    const double pp = std::max(pts[i]->features.pp_x, pts[i]->features.pp_y);
    EXPECT_LT(std::abs(std::max(f.pp_x, f.pp_y) - pp) / pp, 1e-6)
        << pts[i]->orbit.speed_rpm << " rpm: " << pp * 1e6 << " um, sweep " << std::max(f.pp_x, f.pp_y) * 1e6;
    ++checked;
  }
  EXPECT_GT(checked, 5);
}

TEST(Continuation, WithoutSwitchingTheSeededBranchesAreUnchanged) {
  ContinuationOptions o = EndSeededOptions();
  o.switch_period_doubling = false;
  const BranchSet off = TraceBranches(PeriodDoublingCase(), kSwitchLo, kSwitchHi, o);
  const BranchSet& on = SwitchedSet();
  ASSERT_TRUE(off.ok && on.ok) << off.message << on.message;
  ASSERT_LT(off.branches.size(), on.branches.size());  // the switch adds the period-2 branch
  for (size_t i = 0; i < on.branches.size(); ++i) {
    if (i < off.branches.size()) {
      EXPECT_EQ(on.branches[i].points.size(), off.branches[i].points.size());
      EXPECT_EQ(on.branches[i].end, off.branches[i].end);
      EXPECT_EQ(off.branches[i].from_branch, 0);
    } else {
      EXPECT_GT(on.branches[i].from_branch, 0);
    }
  }
}

TEST(Continuation, MaxBranchesStopsTheSwitchingWithANote) {
  ContinuationOptions o = EndSeededOptions();
  o.max_branches = 2;
  const BranchSet set = TraceBranches(PeriodDoublingCase(), kSwitchLo, kSwitchHi, o);
  ASSERT_TRUE(set.ok) << set.message;
  // The cascade 2, 4, 8, ... is cut: at most one switch beyond the seeded branch, and a note.
  EXPECT_LE(set.branches.size(), 3u);  // a switch adds its pieces across corners together
  EXPECT_LT(set.branches.size(), SwitchedSet().branches.size());
  bool noted = false;
  for (const std::string& n : set.notes) noted = noted || n.find("max_branches") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(Continuation, PaperCasePeriodTwoBranchJoinsTheRubBranchsTwoPeriodDoublings) {
  Model m;
  m.d = 5e-4;  // the rub branch is period-doubling unstable between two doublings near 1553, 1580 rpm
  const BranchSet set = TraceBranches(m, 1500, 1700, ContinuationOptions{});
  ASSERT_TRUE(set.ok) << set.message;
  std::vector<double> pd;
  for (const BranchPoint& p : set.branches.at(0).points) {
    if (p.bifurcation == BifurcationKind::kPeriodDoubling) pd.push_back(p.orbit.speed_rpm);
  }
  ASSERT_EQ(pd.size(), 2u);
  std::sort(pd.begin(), pd.end());
  // The period-2 orbits born at one doubling die at the other: a bubble spanning the two.
  int bubbles = 0;
  for (const Branch& b : set.branches) {
    if (b.from_branch != 1 || b.period_revs != 2) continue;
    double lo = 1e9, hi = 0;
    for (const BranchPoint& p : b.points) {
      lo = std::min(lo, p.orbit.speed_rpm);
      hi = std::max(hi, p.orbit.speed_rpm);
    }
    EXPECT_NEAR(lo, pd[0], 0.5);
    EXPECT_NEAR(hi, pd[1], 0.5);
    ++bubbles;
  }
  EXPECT_EQ(bubbles, 1);
}

// The upper fold (in speed) of the paper case's rub branch.
double UpperFoldRpm(const Model& m) {
  const BranchSet set = TraceBranches(m, 1200, 2800, ContinuationOptions{});
  double fold = NAN;
  for (const Branch& b : set.branches) {
    for (const BranchPoint& p : b.points) {
      if (p.bifurcation == BifurcationKind::kFold && p.orbit.contacts_per_period > 0 &&
          std::abs(p.speed_tangent) < 1e-2 && !(fold > p.orbit.speed_rpm))
        fold = p.orbit.speed_rpm;
    }
  }
  return fold;
}

TEST(Continuation, FoldInContactStiffnessAtFixedSpeedIsTheFoldInSpeed) {
  Model m;
  m.d = 5e-4;
  const double rpm = 2600;  // between the upper folds at K_c = 100 k (2525 rpm) and 2000 k (2729)
  // The rub orbit at 2600 rpm: the stable contact branch, followed up in speed from 1200 rpm.
  const BranchSet set = TraceBranches(m, 1200, 2800, ContinuationOptions{});
  ASSERT_TRUE(set.ok) << set.message;
  const Branch& b = set.branches.at(0);
  PeriodicOrbit rub;
  for (size_t i = 0; i + 1 < b.points.size() && !rub.converged; ++i) {
    const PeriodicOrbit& p = b.points[i].orbit;
    const PeriodicOrbit& q = b.points[i + 1].orbit;
    if (p.speed_rpm <= rpm && q.speed_rpm > rpm && p.contacts_per_period > 0 && p.stable)
      rub = FindPeriodicOrbit(m, rpm, p.state, PeriodicOrbitOptions{});
  }
  ASSERT_TRUE(rub.converged);
  const Branch kc = ContinueParameter(m, "Kc", 100 * m.k, 2000 * m.k, rub, -1, ContinuationOptions{});
  const BranchPoint* fold = nullptr;
  for (const BranchPoint& p : kc.points) {
    if (p.bifurcation == BifurcationKind::kFold && !fold) fold = &p;
  }
  ASSERT_NE(fold, nullptr) << kc.end;
  EXPECT_GT(fold->parameter, 100 * m.k);
  EXPECT_LT(fold->parameter, 2000 * m.k);
  EXPECT_FALSE(kc.points.back().orbit.stable);  // past the fold: the unstable branch
  // At that K_c the fold in speed is at 2600 rpm.
  Model at = m;
  at.Kc = fold->parameter;
  EXPECT_NEAR(UpperFoldRpm(at), rpm, 0.2) << "K_c = " << fold->parameter << " N/m";
}

TEST(Continuation, ClearanceContinuationEndsTheFreeOrbitWhereItReachesTheStop) {
  Model m;
  const double rpm = 1800;
  const BranchSet set = TraceParameterBranches(m, rpm, "d", 0.1e-3, 0.8e-3, ContinuationOptions{});
  ASSERT_TRUE(set.ok) << set.message;
  // The branch without contact does not depend on d and ends where the Jeffcott orbit's
  // amplitude (half its pk-pk) equals the clearance: below it that orbit would pass the stop.
  const double amplitude = 0.5 * LinearSteadyPkPk(m, 2 * 3.141592653589793 * rpm / 60);
  int free_branches = 0;
  for (const Branch& b : set.branches) {
    bool free = true;
    for (const BranchPoint& p : b.points) free = free && p.orbit.contacts_per_period == 0;
    if (!free) continue;
    ++free_branches;
    double lowest = 1;
    for (const BranchPoint& p : b.points) {
      lowest = std::min(lowest, p.parameter);
      EXPECT_NEAR(p.features.amp_1x_x, 2 * amplitude, 1e-8 * amplitude);
      EXPECT_TRUE(p.orbit.stable);
    }
    EXPECT_NEAR(lowest, amplitude, 1e-4 * amplitude);
  }
  EXPECT_EQ(free_branches, 1);
}

// The README's reference record (d = 0.1 mm, K_c = 2000 k, mu = 0.1) with its 30 um dead band:
// the rub branch's complex pair leaves the unit circle at about 1843 rpm and comes back at about
// 1945 rpm (two Neimark-Sacker points; a 20 rpm/s ramp passes the band too fast to leave it).
Model DeadBandCase() {
  Model m;
  m.db = 30e-6;
  return m;
}

int OutsideCircle(const PeriodicOrbit& orb) {
  int n = 0;
  for (const auto& mu : orb.multipliers) n += std::abs(mu) > 1 + PeriodicOrbitOptions{}.stability_tolerance;
  return n;
}

TEST(Continuation, DeadBandNeimarkSackerBandIsWhereSteppedSweepsStopRepeating) {
  const Model m = DeadBandCase();
  Phase ph;
  ASSERT_TRUE(Settle(m, 1800, StartState::kLinear, 300, IntegratorOptions{}, &ph).ok);
  const PeriodicOrbit start = FindPeriodicOrbit(m, 1800, ph.s, PeriodicOrbitOptions{});
  ASSERT_TRUE(start.converged) << start.message;
  const Branch b = ContinueBranch(m, start, +1, 1800, 2000, ContinuationOptions{});
  std::vector<double> ns;
  for (size_t i = 0; i < b.points.size(); ++i) {
    const BranchPoint& p = b.points[i];
    EXPECT_NE(p.bifurcation, BifurcationKind::kFold) << p.orbit.speed_rpm;
    EXPECT_NE(p.bifurcation, BifurcationKind::kPeriodDoubling) << p.orbit.speed_rpm;
    if (p.bifurcation != BifurcationKind::kNeimarkSacker) continue;
    ns.push_back(p.orbit.speed_rpm);
    // A complex pair on the unit circle, and the count outside changes by 2 across the point.
    bool on_circle = false;
    for (const auto& mu : p.orbit.multipliers)
      on_circle = on_circle || (std::abs(std::abs(mu) - 1) < 1e-3 && std::abs(std::arg(mu)) > 0.1 &&
                                std::abs(std::arg(mu)) < 3.04);
    EXPECT_TRUE(on_circle) << p.orbit.speed_rpm << " rpm";
    ASSERT_TRUE(i > 0 && i + 1 < b.points.size());
    EXPECT_EQ(std::abs(OutsideCircle(b.points[i - 1].orbit) - OutsideCircle(b.points[i + 1].orbit)), 2);
  }
  ASSERT_EQ(ns.size(), 2u);
  EXPECT_NEAR(ns[0], 1843, 3);
  EXPECT_NEAR(ns[1], 1945, 3);
  for (const BranchPoint& p : b.points) {
    const double s = p.orbit.speed_rpm;
    if (s > ns[0] + 1 && s < ns[1] - 1) EXPECT_FALSE(p.orbit.stable) << s;
    if (s < ns[0] - 1 || s > ns[1] + 1) EXPECT_TRUE(p.orbit.stable) << s;
  }
  // Stepped sweeps from the stable orbit: the motion repeats every revolution outside the band
  // and not inside it (the torus born at the Neimark-Sacker point), with a larger pk-pk there.
  SweepOptions so;
  so.settle_revs = 300;
  so.measure_revs = 48;
  std::vector<SweepPoint> pts;
  ASSERT_TRUE(SteppedSweep(m, {1820, 1880, 1900, 1970}, so, &ph, &pts).ok);
  EXPECT_EQ(pts[0].features.period, 1);
  EXPECT_EQ(pts[1].features.period, 0);
  EXPECT_EQ(pts[2].features.period, 0);
  EXPECT_EQ(pts[3].features.period, 1);
  for (int i : {1, 2}) {
    for (size_t j = 0; j + 1 < b.points.size(); ++j) {
      const BranchPoint& p = b.points[j];
      if (std::abs(p.orbit.speed_rpm - pts[i].features.speed_rpm) < 15)
        EXPECT_GT(pts[i].features.pp_x, 1.2 * p.features.pp_x) << pts[i].features.speed_rpm;
    }
  }
}

// Whether a marked period doubling is where a period-2n branch meets its period-n orbit (the
// pitchfork of P^2n there): the orbit repeats after half its period.
bool AtHalfPeriod(const Model& m, const PeriodicOrbit& orb) {
  if (orb.period_revs % 2 != 0) return false;
  PeriodicOrbitOptions half;
  half.period_revs = orb.period_revs / 2;
  const ReturnMap r = EvaluateReturnMap(m, orb.speed_rpm, orb.state, half, false);
  const double w = RpmToRadPerSec(orb.speed_rpm);
  const Eigen::Vector4d d(r.image.x - orb.state.x, r.image.y - orb.state.y,
                          (r.image.vx - orb.state.vx) / w, (r.image.vy - orb.state.vy) / w);
  return r.ok && d.cwiseAbs().maxCoeff() < 1e-2 * std::hypot(orb.state.x, orb.state.y);
}

// Over the reference record's range the dead-band case has folds, period doublings (smooth and
// at grazings), two Neimark-Sacker points and grazing corners where the test functions jump.
// Each marked point changes the count of multipliers outside the unit circle between its
// neighbours on the branch as its kind says: a fold or a period doubling (a real multiplier
// through +1 or -1) by an odd number, a Neimark-Sacker point (a complex pair) by 2.
TEST(Continuation, MarkedBifurcationsChangeTheCountOutsideTheCircleAsTheirKindSays) {
  const Model m = DeadBandCase();
  const BranchSet set = TraceBranches(m, 1100, 2100, ContinuationOptions{});
  ASSERT_TRUE(set.ok) << set.message;
  int folds = 0, doublings = 0;
  std::vector<double> ns;
  for (const Branch& b : set.branches) {
    const auto& pts = b.points;
    for (size_t i = 0; i < pts.size(); ++i) {
      const BifurcationKind k = pts[i].bifurcation;
      if (k == BifurcationKind::kNone || k == BifurcationKind::kGrazing) continue;
      size_t lo = i, hi = i;  // the nearest unmarked neighbours
      while (lo > 0 && pts[--lo].bifurcation != BifurcationKind::kNone) {
      }
      while (hi + 1 < pts.size() && pts[++hi].bifurcation != BifurcationKind::kNone) {
      }
      if (lo == i || hi == i || pts[lo].bifurcation != BifurcationKind::kNone ||
          pts[hi].bifurcation != BifurcationKind::kNone)
        continue;  // at an end of the branch
      const int change = OutsideCircle(pts[lo].orbit) - OutsideCircle(pts[hi].orbit);
      const std::string at = std::string(BifurcationName(k)) + " of branch " + std::to_string(b.id) +
                             " at " + std::to_string(pts[i].orbit.speed_rpm) + " rpm";
      if (k == BifurcationKind::kNeimarkSacker) {
        EXPECT_EQ(std::abs(change), 2) << at;
        ns.push_back(pts[i].orbit.speed_rpm);
      } else if (k == BifurcationKind::kFold) {
        EXPECT_NE(change % 2, 0) << at;
        ++folds;
      } else if (!AtHalfPeriod(m, pts[i].orbit)) {
        EXPECT_NE(change % 2, 0) << at;
        ++doublings;
      }
    }
  }
  EXPECT_GE(folds, 1);
  EXPECT_GE(doublings, 1);
  std::sort(ns.begin(), ns.end());
  ASSERT_EQ(ns.size(), 2u);
  EXPECT_NEAR(ns[0], 1843, 3);
  EXPECT_NEAR(ns[1], 1945, 3);
}

// δ_b = 40 µm, d = 0.1 mm: a period-4 isola (a closed loop of orbits, 1737–1842 rpm) that no
// other branch joins. Followed from its seed, one way comes round the loop back to the seed's
// orbit (shifted in revolutions): the loop is a closed curve traced once, each fold and
// Neimark–Sacker point on it marked once (the other way traced it again, and every mark twice).
const BranchSet& IsolaSet() {
  static const BranchSet set = [] {
    Model m;
    m.db = 40e-6;
    m.d = 0.1e-3;
    return TraceBranches(m, 1200, 2000, ContinuationOptions{});
  }();
  return set;
}

TEST(Continuation, IsolaIsTracedOnceWithEachBifurcationMarkedOnce) {
  const BranchSet& set = IsolaSet();
  ASSERT_TRUE(set.ok) << set.message;
  const Branch* loop = nullptr;
  for (const Branch& b : set.branches) {
    std::vector<const BranchPoint*> marked;
    for (const BranchPoint& p : b.points) {
      if (p.bifurcation == BifurcationKind::kNone || p.bifurcation == BifurcationKind::kGrazing) continue;
      for (const BranchPoint* q : marked) {
        EXPECT_FALSE(q->bifurcation == p.bifurcation &&
                     std::abs(q->orbit.speed_rpm - p.orbit.speed_rpm) < 0.1 &&
                     std::abs(q->features.pp_x - p.features.pp_x) < 0.5e-6 &&
                     std::abs(q->features.pp_y - p.features.pp_y) < 0.5e-6)
            << "branch " << b.id << ": " << BifurcationName(p.bifurcation) << " at "
            << p.orbit.speed_rpm << " rpm marked twice";
      }
      marked.push_back(&p);
    }
    if (b.from_branch == 0 && b.period_revs == 4) loop = &b;
  }
  ASSERT_NE(loop, nullptr);
  // A closed curve: it ends on the orbit it started from (pk-pk is the same for a shifted
  // copy), and turns in speed an even number of times, at least twice.
  const BranchPoint& a = loop->points.front();
  const BranchPoint& e = loop->points.back();
  EXPECT_LT(std::abs(a.orbit.speed_rpm - e.orbit.speed_rpm), 25.0);
  EXPECT_LT(std::abs(a.features.pp_y - e.features.pp_y), 25e-6);
  int folds = 0, ns = 0;
  for (const BranchPoint& p : loop->points) {
    folds += p.bifurcation == BifurcationKind::kFold;
    ns += p.bifurcation == BifurcationKind::kNeimarkSacker;
  }
  EXPECT_GE(folds, 2);
  EXPECT_EQ(folds % 2, 0);
  EXPECT_GE(ns, 1);
}

// A period doubling is marked on its branch and on the period-2n branch switched from it, at
// the same orbit: DistinctBifurcations lists it once, naming both branches; nothing else merges.
TEST(Continuation, DistinctBifurcationsListADoublingOnItsTwoBranchesOnce) {
  const BranchSet& set = IsolaSet();
  ASSERT_TRUE(set.ok) << set.message;
  const std::vector<DistinctBifurcation> all = DistinctBifurcations(set, false, 0.1, 0.5e-6);
  int merged = 0;
  for (const Branch& b : set.branches) {
    if (b.from_branch == 0) continue;
    bool child_marks = false;
    for (const BranchPoint& p : b.points)
      child_marks = child_marks || (p.bifurcation == BifurcationKind::kPeriodDoubling &&
                                    std::abs(p.orbit.speed_rpm - b.from_rpm) < 0.1);
    if (!child_marks) continue;
    int found = 0;
    for (const DistinctBifurcation& d : all) {
      if (d.kind != BifurcationKind::kPeriodDoubling || std::abs(d.coord - b.from_rpm) >= 0.1) continue;
      ++found;
      EXPECT_NE(std::find(d.branches.begin(), d.branches.end(), b.id), d.branches.end());
      EXPECT_NE(std::find(d.branches.begin(), d.branches.end(), b.from_branch), d.branches.end());
    }
    EXPECT_EQ(found, 1) << "the doubling at " << b.from_rpm << " rpm";
    ++merged;
  }
  EXPECT_GE(merged, 1);
  // Each distinct point is a marked point of every branch it names, and no two are the same.
  for (size_t i = 0; i < all.size(); ++i) {
    for (size_t j = i + 1; j < all.size(); ++j)
      EXPECT_FALSE(all[i].kind == all[j].kind && std::abs(all[i].coord - all[j].coord) <= 0.1 &&
                   std::abs(all[i].pp_x - all[j].pp_x) <= 0.5e-6 + 0.01 * all[i].pp_x &&
                   std::abs(all[i].pp_y - all[j].pp_y) <= 0.5e-6 + 0.01 * all[i].pp_y);
    for (int id : all[i].branches) {
      bool on = false;
      for (const BranchPoint& p : set.branches[id - 1].points)
        on = on || (p.bifurcation == all[i].kind && std::abs(p.orbit.speed_rpm - all[i].coord) <= 0.1);
      EXPECT_TRUE(on) << BifurcationName(all[i].kind) << " at " << all[i].coord << " on branch " << id;
    }
  }
}

TEST(Continuation, FailingSimulationEndsTheSetWithAMessage) {
  Model m;
  ContinuationOptions o;
  o.orbit.integrator.max_steps_per_rev = 1;
  const BranchSet set = TraceBranches(m, 1200, 2000, o);
  EXPECT_FALSE(set.ok);
  EXPECT_FALSE(set.message.empty());
}

}  // namespace
}  // namespace rubid
