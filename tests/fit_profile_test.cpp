// Profile-likelihood intervals: the parameter held on a path out from its estimate, the others
// refitted, until 2 x the cost has risen by 3.84 (x the residual scale).
#include <gtest/gtest.h>

#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "fit_test_support.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/output.h"
#include "rubid/fit/profile.h"

namespace rubid {
namespace {

using test::Find;

// The run-down of the round-trip test (1900 -> 1550 rpm at 0.1 mm, rubbing from ~1750 rpm
// down), e, beta, Kc and mu free: the Kc profile brackets the estimate and the truth, both ends
// found, and its points rise to the threshold on each side.
TEST(FitProfile, KcIntervalBracketsTheTruth) {
  Model truth;
  truth.beta = 0.4;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1900, 1550);
  FitConfig config = test::RunDownConfig();  // the round-trip test's fit and starts
  config.uncertainty.profile = {"Kc"};
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  const ParameterProfile* p = fit.FindProfile("Kc");
  ASSERT_NE(p, nullptr);
  ASSERT_TRUE(p->ok) << p->message;
  std::string pts = "estimate " + std::to_string(p->estimate) + ", rms " + std::to_string(fit.rms) + ":";
  for (const ProfilePoint& q : p->points) {
    pts += " (" + std::to_string(q.value) + ", " + std::to_string(q.delta_chi2) + ")";
  }
  SCOPED_TRACE(pts);
  EXPECT_TRUE(p->lower_found) << p->message;
  EXPECT_TRUE(p->upper_found) << p->message;
  const ParameterEstimate& kc = Find(fit, "Kc");
  EXPECT_DOUBLE_EQ(p->estimate, kc.value);
  EXPECT_LT(p->lower, kc.value);
  EXPECT_GT(p->upper, kc.value);
  EXPECT_LE(p->lower, truth.Kc) << "[" << p->lower << ", " << p->upper << "]";
  EXPECT_GE(p->upper, truth.Kc) << "[" << p->lower << ", " << p->upper << "]";
  ASSERT_GE(p->points.size(), 3u);
  for (size_t i = 1; i < p->points.size(); ++i) EXPECT_LT(p->points[i - 1].value, p->points[i].value);
  // The outermost points on each side are past the threshold (that is how the ends were found),
  // the lowest point is the reference (delta 0).
  EXPECT_GE(p->points.front().delta_chi2, p->threshold);
  EXPECT_GE(p->points.back().delta_chi2, p->threshold);
  double lowest = 1e300;
  for (const ProfilePoint& q : p->points) lowest = std::min(lowest, q.delta_chi2);
  EXPECT_NEAR(lowest, 0.0, 1e-12);
  // The refits moved the others (e.g. e trades against Kc a little), not only Kc.
  EXPECT_NE(p->points.front().others[0], p->points.back().others[0]);

  // fit.h5 holds the same path and interval (read back with the HDF5 C API).
  FitRun run;
  run.config = config;
  run.fitted = {sweep};
  run.laws = {fit};
  const std::string h5 = (std::filesystem::temp_directory_path() /
                          ("rubid-profile-" + std::to_string(::getpid()) + ".h5")).string();
  ASSERT_TRUE(WriteFitH5(h5, run, &why)) << why;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  auto read = [&](const char* name) {
    const std::string path = std::string("/models/piecewise/profile/Kc/") + name;
    std::vector<double> v(p->points.size(), NAN);
    const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
    EXPECT_GE(d, 0) << path;
    if (d >= 0) {
      const hid_t s = H5Dget_space(d);
      EXPECT_EQ(H5Sget_simple_extent_npoints(s), static_cast<long>(v.size())) << path;
      H5Sclose(s);
      EXPECT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
      H5Dclose(d);
    }
    return v;
  };
  const std::vector<double> value = read("value"), delta = read("delta_chi2");
  for (size_t i = 0; i < p->points.size(); ++i) {
    EXPECT_EQ(value[i], p->points[i].value) << i;
    EXPECT_EQ(delta[i], p->points[i].delta_chi2) << i;
  }
  double lower = NAN;
  const hid_t a = H5Aopen_by_name(f, "/models/piecewise/profile/Kc", "ci95_lower", H5P_DEFAULT,
                                  H5P_DEFAULT);
  ASSERT_GE(a, 0);
  EXPECT_GE(H5Aread(a, H5T_NATIVE_DOUBLE, &lower), 0);
  H5Aclose(a);
  EXPECT_EQ(lower, p->lower);
  H5Fclose(f);
  std::filesystem::remove(h5);
}

// A parameter the features do not see: at 0.5 mm and 1300 -> 1500 rpm the rotor never reaches
// the stop, so Kc does not change the cost. The profile cannot close: both ends open, saying
// why, and the default fit's 5 steps stop it well before the bounds.
TEST(FitProfile, ParameterWithoutEffectHasOpenEnds) {
  Model truth;
  truth.d = 0.5e-3;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1300, 1500);
  FitConfig config = test::TestConfig({"e", "Kc"});
  config.starts = 1;
  config.uncertainty.profile = {"Kc"};
  config.uncertainty.profile_max_steps = 3;
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  const ParameterProfile* p = fit.FindProfile("Kc");
  ASSERT_NE(p, nullptr);
  ASSERT_TRUE(p->ok) << p->message;
  EXPECT_FALSE(p->lower_found);
  EXPECT_FALSE(p->upper_found);
  EXPECT_NE(p->message.find("lower end"), std::string::npos) << p->message;
  EXPECT_NE(p->message.find("upper end"), std::string::npos) << p->message;
  for (const ProfilePoint& q : p->points) EXPECT_LT(q.delta_chi2, p->threshold);
}

// A fit stopped short (2 iterations a start) leaves Kc where a profile refit, with 20 iterations,
// finds a lower cost: the polish restarts from the profile's lowest point, ends lower, and the
// intervals are redone there. Without restarts the fit keeps its short result.
TEST(FitProfile, LowerProfilePointRestartsThePolish) {
  Model truth;
  truth.beta = 0.4;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1900, 1550);
  FitConfig config = test::RunDownConfig();
  config.starts = 1;
  config.solver.max_iterations = 2;
  config.solver.contact_scan_points = 0;  // the scan would reach the lower point before the profile
  config.uncertainty.profile = {"Kc"};
  LawFit once, restarted;
  std::string why;
  config.uncertainty.profile_restarts = 0;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &once, &why)) << why;
  ASSERT_TRUE(once.ok) << once.message;
  ASSERT_NE(once.FindProfile("Kc"), nullptr);
  ASSERT_TRUE(once.FindProfile("Kc")->lower_cost_found) << once.FindProfile("Kc")->message;
  EXPECT_TRUE(once.profile_restarts.empty());
  config.uncertainty.profile_restarts = 2;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &restarted, &why)) << why;
  ASSERT_FALSE(restarted.profile_restarts.empty());
  EXPECT_LT(restarted.cost, once.cost);
  // The result is the kept restart's, and its profile is about the new estimate.
  const ParameterProfile* p = restarted.FindProfile("Kc");
  ASSERT_NE(p, nullptr);
  EXPECT_DOUBLE_EQ(p->estimate, Find(restarted, "Kc").value);
  EXPECT_LT(std::abs(std::log(Find(restarted, "Kc").value / truth.Kc)),
            std::abs(std::log(Find(once, "Kc").value / truth.Kc)));
}

// The interval from the points alone (ShapeOfProfile): a parabola 2 cost = u^2 crosses 3.84 at
// +-1.96; a second valley within the threshold widens the interval to hold it; a local minimum
// well above the lowest makes the profile rugged; an end within the threshold is open.
TEST(FitProfile, ShapeFromPointsAlone) {
  std::vector<double> u, cost;
  for (int i = -10; i <= 10; ++i) u.push_back(0.5 * i), cost.push_back(0.5 * 0.25 * i * i);
  ProfileShape s = ShapeOfProfile(u, cost, 3.84, 1.0);
  EXPECT_EQ(s.lowest, 10u);
  ASSERT_TRUE(s.lower_found && s.upper_found);
  // Linear between the points on either side of 1.96 (1.5 and 2.0): within their spacing.
  EXPECT_NEAR(s.lower, -1.96, 0.05);
  EXPECT_NEAR(s.upper, 1.96, 0.05);
  EXPECT_FALSE(s.rugged);
  EXPECT_FALSE(s.other_valley);
  // A second valley at u = 2.5 within the threshold (delta chi2 1): the upper end moves past it.
  std::vector<double> two = cost;
  two[15] = 0.5;
  s = ShapeOfProfile(u, two, 3.84, 1.0);
  EXPECT_TRUE(s.other_valley);
  EXPECT_FALSE(s.rugged);  // a valley within the threshold is part of the hull
  EXPECT_GT(s.upper, 2.5);
  EXPECT_LT(s.upper, 3.0);
  EXPECT_NEAR(s.lower, -1.96, 0.05);
  // A dip at u = -4 to delta chi2 8 (its neighbours 20.25 and 12.25): rugged, the interval kept.
  std::vector<double> rough = cost;
  rough[2] = 4.0;
  s = ShapeOfProfile(u, rough, 3.84, 1.0);
  EXPECT_TRUE(s.rugged);
  EXPECT_FALSE(s.other_valley);
  EXPECT_NEAR(s.lower, -1.96, 0.05);
  // The scale divides the rise: scale 4 doubles the interval of a parabola (1.96 x 2).
  s = ShapeOfProfile(u, cost, 3.84, 4.0);
  EXPECT_NEAR(s.upper, 3.92, 0.05);
  // An end whose outermost point is within the threshold is open, at that point.
  s = ShapeOfProfile(u, cost, 3.84, 8.0);
  EXPECT_FALSE(s.lower_found);  // -5 is the last point, at delta chi2 25 / 8 < 3.84
  EXPECT_DOUBLE_EQ(s.lower, -5.0);
}

// A law that does not free the profiled parameter has no profile (rebound has no Kc).
TEST(FitProfile, LawWithoutTheParameterHasNone) {
  Model truth;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1300, 1400);
  FitConfig config = test::TestConfig({"e", "Kc"});
  config.starts = 1;
  config.uncertainty.profile = {"Kc"};
  LawFit fit;
  std::string why;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kRebound, {sweep}, {}, nullptr, &fit, &why)) << why;
  EXPECT_EQ(fit.FindProfile("Kc"), nullptr);
  EXPECT_TRUE(fit.profiles.empty());
}

// Each point's own nuisance (profile_own_spread): on the chaotic stretch of the replay-spread
// test (0.1 mm, db 10 um, 1500 -> 1640 rpm) the bins the replay amplifies differ from one Kc to
// the next. Held sigmas: -log likelihood - cost is one constant (sum log sigma at the estimate)
// at every point; own sigmas: the centre keeps that constant, other points have their own, and
// delta chi2 is measured in -log likelihood from the lowest point.
TEST(FitProfile, OwnSpreadPointsCompareByLikelihood) {
  Model truth;
  const FitSweep sweep = test::ChaoticStretch(&truth);
  FitConfig config = test::TestConfig({"e", "Kc"});
  config.parameters["db"].value = truth.db;
  ProfileOptions o;
  o.max_steps = 3;
  o.first_step = 0.03;
  o.refine = 0;
  o.threads = 2;
  const std::vector<double> estimate = {truth.e, truth.Kc};
  ParameterProfile held, own;
  std::string why;
  ASSERT_TRUE(ProfileParameter(config, ContactLaw::kPiecewiseLinear, {sweep}, estimate, "Kc", o,
                               &held, &why)) << why;
  o.own_nuisance = true;
  ASSERT_TRUE(ProfileParameter(config, ContactLaw::kPiecewiseLinear, {sweep}, estimate, "Kc", o,
                               &own, &why)) << why;
  ASSERT_TRUE(held.ok && own.ok) << held.message << " / " << own.message;
  ASSERT_GE(held.points.size(), 3u);
  ASSERT_GE(own.points.size(), 3u);
  auto log_sigma = [](const ProfilePoint& q) { return q.neg_log_likelihood - q.cost; };
  // The centre: the point at the estimate (to the rounding of the fitting coordinate).
  auto at_estimate = [](const ProfilePoint& q, double estimate) {
    return std::abs(q.value - estimate) < 1e-12 * estimate;
  };
  const ProfilePoint* centre = nullptr;
  for (const ProfilePoint& q : held.points) {
    EXPECT_NEAR(log_sigma(q), log_sigma(held.points.front()), 1e-9 * std::abs(log_sigma(q)));
    if (at_estimate(q, held.estimate)) centre = &q;
  }
  ASSERT_NE(centre, nullptr);
  bool differs = false;
  double lowest = 1e300;
  for (const ProfilePoint& q : own.points) {
    if (at_estimate(q, own.estimate)) {
      EXPECT_NEAR(log_sigma(q), log_sigma(*centre), 1e-9 * std::abs(log_sigma(q)));
      EXPECT_NEAR(q.cost, centre->cost, 1e-9 * centre->cost);
    } else {
      differs = differs || std::abs(log_sigma(q) - log_sigma(*centre)) > 1e-6;
    }
    lowest = std::min(lowest, q.neg_log_likelihood);
  }
  EXPECT_TRUE(differs) << "no point had sigmas of its own";
  for (const ProfilePoint& q : own.points) {
    EXPECT_NEAR(q.delta_chi2, 2.0 * (q.neg_log_likelihood - lowest) / own.scale, 1e-9);
  }
}

// The local scan: a walk that stops after its first small step (as it stops at the first bump
// of a rugged floor past the threshold) leaves an interval of that step about an estimate 3 %
// off the truth, which misses it; the local scan's points about the estimate (+-0.067, +-0.133,
// +-0.2 in log K_c) that lie within the threshold join the hull, and the interval then holds the
// generating K_c (the round-trip run-down of KcIntervalBracketsTheTruth, e, beta, mu refitted).
TEST(FitProfile, LocalScanWidensAWalkStoppedShort) {
  Model truth;
  truth.beta = 0.4;
  const FitSweep sweep = test::SynthesizeBetween(truth, 1900, 1550);
  FitConfig config = test::RunDownConfig();
  ProfileOptions o;
  o.max_steps = 1;
  o.first_step = 0.005;
  o.refine = 0;
  o.threads = 2;
  const std::vector<double> estimate = {truth.e, truth.beta, 1.03 * truth.Kc, truth.mu};
  ParameterProfile walk, scanned;
  std::string why;
  ASSERT_TRUE(ProfileParameter(config, ContactLaw::kPiecewiseLinear, {sweep}, estimate, "Kc", o,
                               &walk, &why)) << why;
  o.local_scan = 6;
  ASSERT_TRUE(ProfileParameter(config, ContactLaw::kPiecewiseLinear, {sweep}, estimate, "Kc", o,
                               &scanned, &why)) << why;
  ASSERT_TRUE(walk.ok && scanned.ok) << walk.message << " / " << scanned.message;
  std::string pts;
  for (const ProfilePoint& q : scanned.points) {
    pts += " (" + std::to_string(q.value / truth.Kc) + ", " + std::to_string(q.delta_chi2) + ")";
  }
  SCOPED_TRACE("Kc / truth, delta chi2:" + pts);
  EXPECT_EQ(walk.points.size(), 3u);
  EXPECT_EQ(scanned.points.size(), 9u);
  EXPECT_GT(walk.lower, truth.Kc) << "[" << walk.lower << ", " << walk.upper << "]";
  EXPECT_LE(scanned.lower, truth.Kc) << "[" << scanned.lower << ", " << scanned.upper << "]";
  EXPECT_GE(scanned.upper, truth.Kc);
  EXPECT_LE(scanned.lower, walk.lower);
  EXPECT_GE(scanned.upper, walk.upper);
  EXPECT_FALSE(scanned.rugged) << scanned.message;
}

}  // namespace
}  // namespace rubid
