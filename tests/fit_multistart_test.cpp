// The multistart: Sobol starts inside the bounds, run in parallel; a start whose simulation fails
// is recorded as failed (with the simulation's message) and never ends the fit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <set>

#include "fit_test_support.h"
#include "rubid/fit/fit.h"

namespace rubid {
namespace {

TEST(FitMultistart, SobolPointsFillTheUnitCube) {
  const auto pts = SobolPoints(3, 16);
  ASSERT_EQ(pts.size(), 16u);
  std::set<std::vector<double>> distinct(pts.begin(), pts.end());
  EXPECT_EQ(distinct.size(), 16u);
  double lo[3] = {1, 1, 1}, hi[3] = {0, 0, 0};
  for (const auto& p : pts) {
    ASSERT_EQ(p.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(p[i], 0.0);
      EXPECT_LT(p[i], 1.0);
      lo[i] = std::min(lo[i], p[i]);
      hi[i] = std::max(hi[i], p[i]);
    }
  }
  for (int i = 0; i < 3; ++i) EXPECT_GT(hi[i] - lo[i], 0.8) << "spread over the whole range";
}

// The simulator refuses mu > 10 (outside the model's valid range), but the bounds allow up to
// 20: a start there, or a step there, is a failing simulation.
struct FailingSetup {
  FitSweep sweep;
  FitConfig config;
  FailingSetup() {
    sweep = test::SynthesizeBetween(Model{}, 1900, 1550);
    config = test::TestConfig({"e", "mu"});
    config.parameters["e"].lower = 30e-6;
    config.parameters["e"].upper = 40e-6;
    config.parameters["e"].value = 35e-6;
    config.parameters["mu"].lower = 0.0;
    config.parameters["mu"].upper = 20.0;
    config.parameters["mu"].value = 15.0;  // the given start fails
    config.starts = 4;  // then Sobol: mu = 10, 5, 15
  }
};

TEST(FitMultistart, FailingStartIsRecordedAndTheFitGoesOn) {
  FailingSetup s;
  std::vector<std::string> lines;
  std::mutex m;
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(s.config, ContactLaw::kPiecewiseLinear, {s.sweep}, {},
                     [&](const std::string& line) {
                       std::lock_guard<std::mutex> lock(m);
                       lines.push_back(line);
                     },
                     &fit, &why))
      << why;
  ASSERT_EQ(fit.starts.size(), 4u);
  EXPECT_TRUE(fit.starts[0].failed);
  EXPECT_NE(fit.starts[0].message.find("mu = 15 is outside"), std::string::npos)
      << fit.starts[0].message;
  EXPECT_DOUBLE_EQ(fit.starts[0].initial[1], 15.0);
  int failed = 0;
  for (const StartOutcome& o : fit.starts) failed += o.failed;
  EXPECT_GE(failed, 2) << "the starts at mu = 15 (mu = 10 chatters past the event budget)";
  EXPECT_LT(failed, 4);
  EXPECT_TRUE(fit.starts[3].failed);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_FALSE(fit.starts[fit.best_start].failed);
  EXPECT_NEAR(fit.parameters[1].value, 0.1, 0.02) << "mu recovered from mu = 5";
  EXPECT_GT(fit.timing.failed_evaluations, 0);
  ASSERT_EQ(lines.size(), 6u) << "one progress line per start, the replay spread, the polish";
  EXPECT_NE(lines[3].find("start 4/4 done"), std::string::npos) << lines[3];
  EXPECT_NE(lines[3].find("best cost"), std::string::npos) << lines[3];
  EXPECT_NE(lines[4].find("replay spread at the best start"), std::string::npos) << lines[4];
  EXPECT_NE(lines[5].find("polished"), std::string::npos) << lines[5];
}

// Screening: of the first screen_points Sobol points, Levenberg-Marquardt starts from those whose
// residual-only cost is lowest, cheapest first; the configured start always runs first.
TEST(FitMultistart, ScreeningStartsFromTheCheapestSobolPoints) {
  Model truth;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1400, 1800);
  FitConfig config = test::TestConfig({"e", "Kc"});
  config.solver.max_iterations = 0;  // the starts' costs are all this test needs
  config.noise_bias = false;
  config.threads = 2;
  // Unscreened: the configured start and the first 8 Sobol points, each with its Ceres cost.
  config.starts = 9;
  config.screen_points = 0;
  LawFit all;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &all, &why)) << why;
  ASSERT_EQ(all.starts.size(), 9u);
  std::vector<const StartOutcome*> sobol;
  for (size_t i = 1; i < all.starts.size(); ++i) {
    EXPECT_EQ(all.starts[i].screen_rank, -1);
    sobol.push_back(&all.starts[i]);
  }
  std::stable_sort(sobol.begin(), sobol.end(), [](const StartOutcome* a, const StartOutcome* b) {
    const double ca = a->failed ? 1e300 : a->initial_cost, cb = b->failed ? 1e300 : b->initial_cost;
    return ca < cb;
  });
  // Screened: 3 starts from the same 8 points.
  config.starts = 3;
  config.screen_points = 8;
  LawFit screened;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &screened, &why))
      << why;
  ASSERT_EQ(screened.starts.size(), 3u);
  EXPECT_EQ(screened.starts[0].screen_rank, -1);
  EXPECT_EQ(screened.starts[0].initial, all.starts[0].initial) << "the configured start";
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(screened.starts[k + 1].screen_rank, k);
    EXPECT_EQ(screened.starts[k + 1].initial, sobol[k]->initial) << "cheapest " << k;
    // Ceres' first evaluation goes through Jets, the screen's through doubles: same arithmetic.
    EXPECT_NEAR(screened.starts[k + 1].initial_cost, sobol[k]->initial_cost,
                1e-9 * sobol[k]->initial_cost);
  }
  EXPECT_EQ(screened.timing.screen_evaluations, 8);
  EXPECT_GE(screened.timing.residual_evaluations, 8);
}

// An iteration budget per start: every start stops at it, the best continues (the polish runs
// even without the noise bias) and the fit's result is the continuation's.
TEST(FitMultistart, StartBudgetContinuesOnlyTheBestStart) {
  Model truth;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1400, 1800);
  FitConfig config = test::TestConfig({"e", "Kc"});
  config.noise_bias = false;
  config.starts = 3;
  config.solver.start_iterations = 2;
  config.solver.contact_scan_points = 0;  // the scan would move the result on from the polish
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  for (const StartOutcome& o : fit.starts) EXPECT_LE(o.iterations, 2);
  ASSERT_TRUE(fit.polished);
  const StartOutcome& best = fit.starts[fit.best_start];
  ASSERT_EQ(fit.polish.initial.size(), best.final.size());
  for (size_t i = 0; i < best.final.size(); ++i) {  // through the log scale and back
    EXPECT_NEAR(fit.polish.initial[i], best.final[i], 1e-12 * std::abs(best.final[i]))
        << "continued from the best start";
  }
  EXPECT_LE(fit.polish.cost, best.cost);
  EXPECT_DOUBLE_EQ(fit.cost, fit.polish.cost);
}

// One start with Kc 5x too soft ends in a side valley, 10x too stiff at cost ~7000 against ~8 at
// the truth (measured); the line scan of the contact parameters through the polished point finds the valley of the truth,
// and the polish restarted there ends lower and nearer the generating Kc. Off, the fit keeps
// the side valley.
TEST(FitMultistart, ContactScanLeavesASideValleyOfKc) {
  Model truth;
  truth.beta = 0.4;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1900, 1550);
  FitConfig config = test::RunDownConfig();
  config.starts = 1;
  config.parameters["Kc"].value = 0.2 * truth.Kc;
  config.uncertainty.profile.clear();
  // The scan alone: the rescue of a fit above the noise would leave the side valley too
  // (measured: cost 7.32 with the scan off, against 8.80 from the scan).
  config.solver.rescue_points = 0;
  LawFit off, on;
  std::string why;
  config.solver.contact_scan_points = 0;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &off, &why)) << why;
  ASSERT_TRUE(off.ok) << off.message;
  EXPECT_TRUE(off.scan_restarts.empty());
  config.solver.contact_scan_points = 12;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &on, &why)) << why;
  ASSERT_TRUE(on.ok) << on.message;
  ASSERT_FALSE(on.scan_restarts.empty());
  EXPECT_LT(on.cost, off.cost - 1.0);
  auto kc = [](const LawFit& f) {
    for (const ParameterEstimate& p : f.parameters) {
      if (p.name == "Kc") return p.value;
    }
    return 0.0;
  };
  EXPECT_LT(std::abs(std::log(kc(on) / truth.Kc)), std::abs(std::log(kc(off) / truth.Kc)));
  EXPECT_LT(std::abs(std::log(kc(on) / truth.Kc)), std::log(1.1)) << "within 10 % of the truth";
}

TEST(FitMultistart, EveryStartFailingIsAFailedFitNotACrash) {
  FailingSetup s;
  s.config.parameters["mu"].lower = 12.0;  // every start fails
  s.config.starts = 2;
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(s.config, ContactLaw::kPiecewiseLinear, {s.sweep}, {}, nullptr, &fit, &why))
      << why;
  EXPECT_FALSE(fit.ok);
  EXPECT_NE(fit.message.find("every start failed"), std::string::npos) << fit.message;
  EXPECT_NE(fit.message.find("outside the allowed range"), std::string::npos) << fit.message;
  for (const StartOutcome& o : fit.starts) EXPECT_TRUE(o.failed);
}

}  // namespace
}  // namespace rubid
