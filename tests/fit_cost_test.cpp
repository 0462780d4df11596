// The residual block's Jacobian (Jets through the simulator, event times included, and through
// the log scale of the parameters) against central finite differences of the double path.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "fit/cost.h"
#include "fit_test_support.h"
#include "jacobian_check.h"
#include "rubid/fit/problem.h"
#include "rubid/simulate/events.h"

namespace rubid {
namespace {

struct Setup {
  FitSweep sweep;
  FitConfig config;
  SweepTarget target;
  std::vector<FreeParameter> free;
};

std::unique_ptr<Setup> MakeSetup(ContactLaw law, const std::vector<std::string>& names,
                                 const std::vector<std::string>& features) {
  auto s = std::make_unique<Setup>();
  Model truth;
  truth.law = law;
  truth.db = 10e-6;
  truth.nu = 0.5;
  const ForwardOptions tight = test::TightForward();
  s->sweep = test::Synthesize(truth, test::RegularRunDown(), tight);
  s->config = test::TestConfig(names, features);
  s->config.laws = {law};
  s->config.forward = tight;
  s->config.parameters["db"].value = truth.db;
  s->config.irregular_scatter = 0.0;  // every row's derivative, to compare them all
  std::string why;
  EXPECT_TRUE(FreeParameters(s->config, law, {s->sweep}, &s->free, &why)) << why;
  EXPECT_TRUE(MakeSweepTarget(s->config, law, s->sweep, &s->target, &why)) << why;
  return s;
}

void CheckJacobian(const Setup& s, const std::vector<double>& x, double rel_tol) {
  test::CheckJacobian(s.target, s.free, s.config.forward, x, rel_tol);
}

std::vector<double> Internal(const Setup& s) {
  std::vector<double> x;
  for (const FreeParameter& f : s.free) x.push_back(f.ToInternal(f.start * (f.name == "beta" ? 1 : 1.05) + (f.name == "beta" ? 0.3 : 0.0)));
  return x;
}

TEST(FitCost, PiecewiseJacobianMatchesCentralDifferences) {
  auto s = MakeSetup(ContactLaw::kPiecewiseLinear, {"e", "beta", "db", "Kc", "mu"},
                     {"pp_x", "pp_y", "amp_1x_y", "phase_1x_x", "mean_y"});
  ASSERT_EQ(s->free.size(), 5u);
  EXPECT_EQ(JetSizeFor(5), 5) << "Jets of the law's own size";
  CheckJacobian(*s, Internal(*s), 3e-5);
}

TEST(FitCost, ReboundJacobianMatchesCentralDifferences) {
  auto s = MakeSetup(ContactLaw::kRebound, {"e", "nu", "db"}, {"pp_x", "pp_y", "phase_1x_y"});
  ASSERT_EQ(s->free.size(), 3u);
  CheckJacobian(*s, Internal(*s), 3e-5);
}

// Holds at constant speed, as on the bundled stepped records: there the Jets go through the
// closed form inside the dead band, the Taylor series outside it (taylor_flow.h) and each
// event's time correction (dt_e/dp = -(dg/dp)/(dg/dt), integrator_impl.h ReachEvent), Eq. (3)'s
// contact included. Two regular (period-1) rubbing holds at 1700 and 1750 rpm, d = 0.1 mm.
std::unique_ptr<Setup> MakeSteppedSetup(double db, const std::vector<std::string>& names) {
  auto s = std::make_unique<Setup>();
  Model truth;
  truth.db = db;
  const ForwardOptions tight = test::TightForward();
  s->sweep = test::SynthesizeStepped(truth, {1700, 1750}, 40, 10, test::SynthSpec{}, tight);
  s->config = test::TestConfig(names, {"pp_x", "pp_y", "amp_1x_y", "phase_1x_x", "mean_y"});
  s->config.laws = {ContactLaw::kPiecewiseLinear};
  s->config.forward = tight;
  s->config.parameters["db"].value = truth.db;
  s->config.irregular_scatter = 0.0;
  std::string why;
  EXPECT_TRUE(FreeParameters(s->config, ContactLaw::kPiecewiseLinear, {s->sweep}, &s->free, &why))
      << why;
  EXPECT_TRUE(MakeSweepTarget(s->config, ContactLaw::kPiecewiseLinear, s->sweep, &s->target,
                              &why))
      << why;
  return s;
}

// The replay at x rubs (contact events in every bin's revolutions) and, with a dead band, takes
// Taylor steps: what the check below goes through.
void ExpectRubbing(const Setup& s, const std::vector<double>& x, bool taylor) {
  ForwardOptions logged = s.config.forward;
  logged.integrator.record_events = true;
  ForwardResult fr;
  const SimulationStatus st = SimulateSweep(ModelAt(s.target, s.free, x.data()), s.sweep,
                                            logged, &fr);
  ASSERT_TRUE(st.ok) << st.message;
  long contacts = 0;
  for (const SimulationStats::Event& e : fr.stats.log) {
    if (e.kind == static_cast<int>(EventKind::kContact)) ++contacts;
  }
  EXPECT_GT(contacts, 100) << "30 settling and 2 x 40 held revolutions, each with a contact";
  if (taylor) {
    EXPECT_GT(fr.stats.taylor_steps, 1000);
  } else {
    EXPECT_EQ(fr.stats.taylor_steps, 0);
  }
}

TEST(FitCost, SteppedDeadBandJacobianMatchesCentralDifferencesThroughContacts) {
  auto s = MakeSteppedSetup(20e-6, {"e", "beta", "db", "Kc", "mu"});
  ASSERT_EQ(s->free.size(), 5u);  // Jets of 5: the series' tangent recurrences
  const std::vector<double> x = Internal(*s);
  ExpectRubbing(*s, x, true);
  CheckJacobian(*s, x, 3e-5);
}

TEST(FitCost, SteppedRubbingJacobianMatchesCentralDifferencesThroughContacts) {
  auto s = MakeSteppedSetup(0.0, {"e", "beta", "Kc", "mu"});
  ASSERT_EQ(s->free.size(), 4u);  // no dead band: the closed form between events
  const std::vector<double> x = Internal(*s);
  ExpectRubbing(*s, x, false);
  CheckJacobian(*s, x, 3e-5);
}

TEST(FitCost, FailingSimulationIsAFailedEvaluation) {
  auto s = MakeSetup(ContactLaw::kPiecewiseLinear, {"e", "Kc"}, {"pp_x", "pp_y"});
  ForwardOptions starved = s->config.forward;
  starved.integrator.max_events_per_rev = 2;  // any rubbing revolution exceeds it
  EvaluationCounters counters;
  StartLog log;
  std::unique_ptr<ceres::CostFunction> cost(
      NewSweepCost(&s->target, &s->free, starved, Derivatives::kAutomatic, &counters, &log));
  std::vector<double> x = Internal(*s), r(s->target.num_residuals()), J(r.size() * 2);
  const double* params[] = {x.data()};
  double* jac[] = {J.data()};
  EXPECT_FALSE(cost->Evaluate(params, r.data(), jac));
  EXPECT_FALSE(cost->Evaluate(params, r.data(), nullptr));
  EXPECT_EQ(counters.failures, 2);
  EXPECT_EQ(log.failures, 2);
  EXPECT_NE(log.last_failure.find("event budget"), std::string::npos) << log.last_failure;
  EXPECT_NE(log.last_failure.find("synthetic"), std::string::npos) << "names the sweep";
}

}  // namespace
}  // namespace rubid

namespace rubid {
namespace {

// Rubbing at 0.1 mm with a 10 um bearing clearance between 1500 and 1600 rpm is chaotic
// (sensitivities grow ~e^0.4 per revolution): the exact derivatives of the record explode.
// The guard drops them there.
TEST(FitCost, ChaoticBinsDropTheirDerivatives) {
  Model truth;
  const FitSweep sweep = test::ChaoticStretch(&truth);
  FitConfig config = test::TestConfig({"e", "Kc", "mu"});
  config.parameters["db"].value = truth.db;
  std::vector<FreeParameter> free;
  SweepTarget target;
  std::string why;
  ASSERT_TRUE(FreeParameters(config, ContactLaw::kPiecewiseLinear, {sweep}, &free, &why)) << why;
  ASSERT_TRUE(MakeSweepTarget(config, ContactLaw::kPiecewiseLinear, sweep, &target, &why)) << why;
  std::vector<double> x;
  for (const FreeParameter& f : free) x.push_back(f.ToInternal(f.start));
  auto max_abs = [](const std::vector<double>& v) {
    double m = 0.0;
    for (double a : v) m = std::max(m, std::abs(a));
    return m;
  };
  ForwardOptions exact = config.forward;
  exact.sensitivity_limit = 0.0;
  std::vector<double> r, J_exact, J_guarded;
  int dropped = -1;
  ASSERT_TRUE(EvaluateSweepJacobian(target, free, x.data(), exact, Derivatives::kAutomatic, &r,
                                    &J_exact, &dropped, &why)) << why;
  EXPECT_EQ(dropped, 0);
  ASSERT_TRUE(EvaluateSweepJacobian(target, free, x.data(), config.forward,
                                    Derivatives::kAutomatic, &r, &J_guarded, &dropped, &why)) << why;
  EXPECT_GT(dropped, 0);
  EXPECT_LT(dropped, static_cast<int>(sweep.bins.size()));
  EXPECT_GT(max_abs(J_exact), 1e3 * max_abs(J_guarded));
}

// The same chaotic stretch seen from the data: bins whose measured pk-pk scatters from
// revolution to revolution far beyond the probe noise keep their residuals but no derivatives.
TEST(FitCost, IrregularMeasuredBinsGiveNoDerivatives) {
  Model truth;
  const FitSweep sweep = test::ChaoticStretch(&truth);
  FitConfig config = test::TestConfig({"e", "mu"});
  config.parameters["db"].value = truth.db;
  config.forward.sensitivity_limit = 0.0;  // the data's verdict alone
  std::vector<FreeParameter> free;
  SweepTarget target;
  std::string why;
  ASSERT_TRUE(FreeParameters(config, ContactLaw::kPiecewiseLinear, {sweep}, &free, &why)) << why;
  ASSERT_TRUE(MakeSweepTarget(config, ContactLaw::kPiecewiseLinear, sweep, &target, &why)) << why;
  const int irregular = target.irregular_bins();
  EXPECT_GT(irregular, 0);
  EXPECT_LT(irregular, static_cast<int>(sweep.bins.size()));
  std::vector<double> x, r, J;
  for (const FreeParameter& f : free) x.push_back(f.ToInternal(f.start));
  int dropped;
  ASSERT_TRUE(EvaluateSweepJacobian(target, free, x.data(), config.forward, Derivatives::kAutomatic,
                                    &r, &J, &dropped, &why)) << why;
  const size_t nf = target.features.size(), p = free.size();
  for (size_t b = 0; b < sweep.bins.size(); ++b) {
    double row = 0.0;
    for (size_t i = 0; i < nf * p; ++i) row += std::abs(J[b * nf * p + i]);
    if (target.irregular[b]) {
      EXPECT_EQ(row, 0.0) << "bin " << b;
      // sigma from the bin's own scatter, above sqrt(2) x noise
      EXPECT_GT(std::max(target.sigma[b * nf], target.sigma[b * nf + 1]),
                3.0 * std::sqrt(2.0) * sweep.noise_m) << "bin " << b;
    } else {
      EXPECT_GT(row, 0.0) << "bin " << b;
    }
  }
}

}  // namespace
}  // namespace rubid
