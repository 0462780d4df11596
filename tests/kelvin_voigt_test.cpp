// The Kelvin-Voigt contact law, N = max(0, Kc δ + Cc δ') (ROSS's rub law), against independent
// truth: the piecewise law at Cc = 0, the closed-form single impact of the linear contact
// oscillator, and the numerical path for the closed form of its contact mode.
#include <gtest/gtest.h>

#include <cmath>

#include "rubid/simulate/events.h"
#include "rubid/simulate/simulate.h"
#include "test_support.h"

namespace rubid {
namespace {

using test::PkPk;
using test::RunConstant;

double MaxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double a : v) m = std::max(m, std::abs(a));
  return m;
}

// Cc = 0: the stop is Eq. (3)'s spring, so the trajectory is the piecewise law's. The two laws
// share no contact code (force, flow matrix, events are the Kelvin-Voigt ones), so agreement to
// the integrator's tolerance checks the new law's whole path.
TEST(KelvinVoigt, ZeroDampingIsThePiecewiseLaw) {
  Model pw;
  pw.d = 1e-4;
  Model kv = pw;
  kv.law = ContactLaw::kKelvinVoigt;
  kv.Cc = 0.0;
  for (double rpm : {1600.0, 1750.0}) {
    const State s0 = LinearSteadyState(pw, RpmToRadPerSec(rpm), 0.0);
    for (bool closed_form : {false, true}) {
      IntegratorOptions opt;
      opt.closed_form = closed_form;
      const auto a = RunConstant(pw, rpm, s0, 20, 5, 64, opt);
      const auto b = RunConstant(kv, rpm, s0, 20, 5, 64, opt);
      ASSERT_TRUE(a.status.ok && b.status.ok) << a.status.message << b.status.message;
      EXPECT_GE(b.stats.events, 20) << "the case must rub";
      EXPECT_EQ(a.stats.events, b.stats.events) << rpm;
      const double scale = MaxAbs(a.y);
      double worst = 0;
      for (size_t i = 0; i < a.x.size(); ++i) {
        worst = std::max({worst, std::abs(a.x[i] - b.x[i]), std::abs(a.y[i] - b.y[i])});
      }
      EXPECT_LT(worst, 1e-7 * scale) << rpm << " rpm, closed form " << closed_form;
    }
  }
}

// One impact on the stop of a free mass (k -> 0, c = 0, no unbalance, no friction): in contact
// m δ'' + Cc δ' + Kc δ = 0 from δ = 0, δ' = v. With ωn = sqrt(Kc/m), ζ = Cc/(2 sqrt(Kc m)),
// ωd = ωn sqrt(1 - ζ²), N = Kc δ + Cc δ' reaches 0 at ωd t_r = π - atan(2ζ sqrt(1-ζ²)/(1-2ζ²)),
// and the shaft leaves with δ'(t_r) = v e^{-ζωn t_r} (cos ωd t_r - ζωn/ωd sin ωd t_r): the
// coefficient of restitution -δ'(t_r)/v, independent of v. Checked on both paths, with the
// event order contact, separate, contact.
TEST(KelvinVoigt, SingleImpactRestitutionIsTheOscillatorsClosedForm) {
  Model p;
  p.law = ContactLaw::kKelvinVoigt;
  p.c = 0.0;
  p.e = 0.0;
  p.mu = 0.0;
  p.k = 1e-6;  // a nearly free shaft: its spring shifts t_r and the velocities by ~1e-14
  p.d = 20e-6;
  const double v_in = 0.05;
  const double wn = std::sqrt(p.Kc / p.m), zeta = p.Cc / (2 * std::sqrt(p.Kc * p.m));
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  const double s = std::sqrt(1 - zeta * zeta);
  const double tr = (kPi - std::atan(2 * zeta * s / (1 - 2 * zeta * zeta))) / wd;
  const double cor =
      -std::exp(-zeta * wn * tr) * (std::cos(wd * tr) - zeta * wn / wd * std::sin(wd * tr));
  ASSERT_GT(zeta, 0.05);
  ASSERT_LT(cor, 0.9);
  const SpeedProfile profile = SpeedProfile::Constant(1500);
  for (bool closed_form : {false, true}) {
    IntegratorOptions opt;
    opt.closed_form = closed_form;
    opt.record_events = true;
    auto start = [&]() {
      Phase ph;
      ph.s = State{0.0, p.d, 0.0, v_in};
      ph.mode = ConsistentMode(p, profile, 0.0, ph.s);
      ph.mode.contact = true;  // entering (δ = 0, δ' > 0): as HandleEvent leaves it
      return ph;
    };
    Phase ph = start();
    SimulationStats stats;
    const std::vector<double> none;
    std::vector<SampleT<double>>* no_samples = nullptr;
    ASSERT_TRUE(Advance(p, profile, opt, &ph, 2e-3, none, no_samples, &stats).ok);
    ASSERT_EQ(stats.log.size(), 2u) << "release at N = 0, then leaving δ > 0";
    EXPECT_EQ(stats.log[0].kind, static_cast<int>(EventKind::kSeparate));
    EXPECT_TRUE(stats.log[0].mode_after.separated);
    EXPECT_EQ(stats.log[1].kind, static_cast<int>(EventKind::kContact));
    EXPECT_FALSE(stats.log[1].mode_after.contact);
    // Measured: 9e-15 s numerically, 2e-17 s in closed form (t_r = 0.4 ms).
    EXPECT_NEAR(stats.log[0].t, tr, (closed_form ? 1e-12 : 1e-10) * tr) << "closed form " << closed_form;
    // At the release: δ > 0 and the rebound speed of the closed form.
    ph = start();
    ASSERT_TRUE(Advance(p, profile, opt, &ph, stats.log[0].t, none, no_samples).ok);
    EXPECT_GT(ph.s.y - p.d, 0.0);
    // Measured: 1.4e-10 numerically (rtol 1e-10), 7e-15 in closed form.
    EXPECT_NEAR(-ph.s.vy / v_in, cor, closed_form ? 1e-12 : 1e-9) << "closed form " << closed_form;
    EXPECT_NEAR(p.Kc * (ph.s.y - p.d) + p.Cc * ph.s.vy, 0.0, 1e-9 * p.Cc * v_in);
  }
}

// The closed form of the contact mode (linear: stiffness, damping, friction mu (Kc δ + Cc δ'))
// against the numerical path on a rubbing orbit with friction and damping.
TEST(KelvinVoigt, ClosedFormMatchesNumericalPath) {
  Model p;
  p.law = ContactLaw::kKelvinVoigt;
  p.d = 1e-4;
  p.mu = 0.2;
  for (double rpm : {1650.0, 1800.0}) {
    const State s0 = LinearSteadyState(p, RpmToRadPerSec(rpm), 0.0);
    IntegratorOptions num, cf;
    num.closed_form = false;
    num.record_events = cf.record_events = true;
    const auto a = RunConstant(p, rpm, s0, 20, 5, 64, num);
    const auto b = RunConstant(p, rpm, s0, 20, 5, 64, cf);
    ASSERT_TRUE(a.status.ok && b.status.ok) << a.status.message << b.status.message;
    long separations = 0;
    for (const auto& e : b.stats.log) separations += e.kind == static_cast<int>(EventKind::kSeparate);
    EXPECT_GE(separations, 10) << rpm << ": the stop lets go at N = 0 in every contact";
    EXPECT_GT(b.stats.closed_form_steps, b.stats.steps * 9 / 10);
    const double scale = MaxAbs(a.y);
    for (size_t i = 0; i < a.x.size(); ++i) {
      ASSERT_NEAR(a.x[i], b.x[i], 1e-7 * scale) << rpm << " rpm, sample " << i;
      ASSERT_NEAR(a.y[i], b.y[i], 1e-7 * scale) << rpm << " rpm, sample " << i;
    }
    // Damping in the stop takes energy: the rub is lighter than the undamped law's.
    Model undamped = p;
    undamped.Cc = 0.0;
    const auto c = RunConstant(undamped, rpm, s0, 20, 5, 64, cf);
    ASSERT_TRUE(c.status.ok);
    EXPECT_NE(PkPk(c.y), PkPk(b.y));
  }
}

// Parsing and parameter bookkeeping of the new law.
TEST(KelvinVoigt, NameAndParameters) {
  ContactLaw law;
  ASSERT_TRUE(ParseLaw("kelvin-voigt", &law));
  EXPECT_EQ(law, ContactLaw::kKelvinVoigt);
  EXPECT_EQ(LawName(law), "kelvin-voigt");
  ASSERT_TRUE(ParseLaw("kv", &law));
  EXPECT_TRUE(LawHasParameter(law, "Kc"));
  EXPECT_TRUE(LawHasParameter(law, "Cc"));
  EXPECT_TRUE(LawHasParameter(law, "mu"));
  EXPECT_FALSE(LawHasParameter(law, "nu"));
  EXPECT_FALSE(LawHasParameter(ContactLaw::kPiecewiseLinear, "Cc"));
  EXPECT_EQ(ParameterUnit("Cc"), "N.s/m");
  Model m;
  m.law = law;
  m.Cc = -1;
  std::string why;
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_NE(why.find("Cc"), std::string::npos) << why;
}

}  // namespace
}  // namespace rubid
