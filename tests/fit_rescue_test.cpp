// The rescue of a fit that ends above the noise (SolverSettings::rescue_points): on a DAQ-like
// run-down from rest whose bearing dead band is wider than e, the record floats in the band
// (pk-pk 2e at every speed) after a short start transient, and a descent from the configured
// start ends on the other branch, at e's lower bound with K_c and mu on their upper bounds
// (calibration study task 9: rms 64.5 on main). Judged against the generating truth.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "rubid/fit/config.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/load.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

namespace fs = std::filesystem;

// Calibration study task 9 (studies/calibration.toml, Sobol point 9, seed 1, a run-down):
// d 0.475 mm, K_c 569.394k, mu 0.16875, db 56.25 um, beta -67.5 deg, e 36 um (the default).
constexpr double kE = 36e-6, kBetaDeg = -67.5;

std::string SynthTask9() {
  const fs::path dir = fs::temp_directory_path() / ("rubid_rescue_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string store = (dir / "task9.h5").string();
  const std::string cmd = std::string(RUBID_CLI) +
                          " synth --from 1100 --to 2100 --direction down --sample-rate 4096"
                          " --noise 0.5um --keyphasor ttl --start rest --dwell 4s --rtol 1e-10"
                          " --seed 1 --clearance 0.475mm --set Kc=569.394k --set mu=0.16875"
                          " --set db=56.25um --set beta=-67.5deg --name record_9 -o " +
                          store + " > " + (dir / "synth.log").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return store;
}

const ParameterEstimate* Find(const LawFit& fit, const std::string& name) {
  for (const ParameterEstimate& p : fit.parameters) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

// fits/rk4.toml's settings with one start and no profile, to keep it fast, and the continuous
// replay: the rescue's subject (the polish's choice of replay on this record is
// Shooting.PolishKeepsTheContinuousReplayWhereItFitsBetter's).
FitConfig Task9Config(const std::string& store) {
  FitConfig c;
  std::string why;
  EXPECT_TRUE(LoadBuiltinFitConfig(&c, &why)) << why;
  c.data = {store};
  c.laws = {ContactLaw::kPiecewiseLinear};
  IgnoreUnusedParameters(&c, true);  // nu, as rubid fit --laws piecewise does
  c.starts = 1;
  c.uncertainty.profile.clear();
  c.threads = 2;
  c.forward.shooting = Shooting::kOff;
  return c;
}

// Task9Config with the start where the calibration study's descents ended: e near its lower
// bound, K_c and mu near their upper ones.
FitConfig WrongBranchConfig(const std::string& store) {
  FitConfig c = Task9Config(store);
  c.parameters["e"].value = 6e-6;
  c.parameters["Kc"].value = 1.5e9;
  c.parameters["mu"].value = 0.55;
  return c;
}

LawFit FitTask9(const FitConfig& c) {
  std::string why;
  std::vector<FitSweep> fitted, held;
  LawFit fit;
  EXPECT_TRUE(LoadFitData(c, &fitted, &held, &why)) << why;
  EXPECT_TRUE(FitLaw(c, ContactLaw::kPiecewiseLinear, fitted, held, nullptr, &fit, &why)) << why;
  return fit;
}

// As a user runs it (the configured start, the rescue on): the fit reaches the noise and the
// truth. Whether the configured start alone gets there depends on the Jacobians' rounding (it
// did not before the Jet series' tangent recurrences: rms 65.3; it does after), so this arm
// checks the outcome, not the path.
TEST(FitRescue, RunDownFloatingInTheDeadBandReachesTheNoiseAndTheTruth) {
  const std::string store = SynthTask9();
  const LawFit fit = FitTask9(Task9Config(store));
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_LT(fit.rms, 1.5) << "the fit reaches the noise";
  const ParameterEstimate* e = Find(fit, "e");
  const ParameterEstimate* beta = Find(fit, "beta");
  ASSERT_TRUE(e && beta);
  EXPECT_NEAR(e->value, kE, 0.02 * kE);
  EXPECT_NEAR(beta->value * 180.0 / kPi, kBetaDeg, 2.0);
  ASSERT_TRUE(e->identifiable) << e->reason;
  EXPECT_LE(e->ci_lower, kE);
  EXPECT_GE(e->ci_upper, kE);
  std::error_code ec;
  fs::remove_all(fs::path(store).parent_path(), ec);
}

// A start put where the calibration study's descents ended (e near its lower bound, K_c and mu
// near their upper ones) stays on the wrong branch with the rescue off (rms > 3, whatever the
// rounding). The rescue leaves that minimum for one of lower -2 log likelihood (2 cost + the
// replay spread's penalty), the rule it keeps results by. Measured: rms 15.6 -> 28.5, i.e. the
// kept minimum fits worse and wins by wider model-error sigmas, and does not reach the noise.
TEST(FitRescue, LeavesAMinimumOnTheWrongBranch) {
  const std::string store = SynthTask9();
  FitConfig c = WrongBranchConfig(store);
  FitConfig off = c;
  off.solver.rescue_points = 0;
  const LawFit stuck = FitTask9(off);
  ASSERT_TRUE(stuck.ok) << stuck.message;
  ASSERT_GT(stuck.rms, 3.0) << "the start on the wrong branch reached the noise by itself";
  EXPECT_TRUE(stuck.rescue_restarts.empty());
  const LawFit rescued = FitTask9(c);
  ASSERT_TRUE(rescued.ok) << rescued.message;
  EXPECT_FALSE(rescued.rescue_restarts.empty());
  auto minus_2_log_l = [](const LawFit& f) { return 2.0 * f.cost + f.model_error_penalty; };
  EXPECT_LT(minus_2_log_l(rescued), minus_2_log_l(stuck) - 1.0)
      << "rms " << stuck.rms << " -> " << rescued.rms;
  std::error_code ec;
  fs::remove_all(fs::path(store).parent_path(), ec);
}

// Another law's estimates, as RunFit hands them over (only the fields ReseedFromLaw reads).
LawFit OtherLawAt(ContactLaw law, double rms, const std::vector<std::pair<std::string, double>>& values) {
  LawFit f;
  f.law = law;
  f.ok = true;
  f.rms = rms;
  for (const auto& [name, v] : values) {
    f.free_names.push_back(name);
    ParameterEstimate p;
    p.name = name;
    p.value = v;
    f.parameters.push_back(p);
  }
  return f;
}

TEST(FitCrossLaw, SourceIsTheLowestOtherLawBeyondTheRatio) {
  const std::vector<LawFit> laws = {OtherLawAt(ContactLaw::kPiecewiseLinear, 1.84, {}),
                                    OtherLawAt(ContactLaw::kRebound, 16.5, {}),
                                    OtherLawAt(ContactLaw::kHuntCrossley, 0.44, {}),
                                    OtherLawAt(ContactLaw::kKelvinVoigt, 1.30, {})};
  EXPECT_EQ(CrossLawSource(laws, laws[0], 1.1), &laws[2]);
  EXPECT_EQ(CrossLawSource(laws, laws[1], 1.1), &laws[2]);
  EXPECT_EQ(CrossLawSource(laws, laws[2], 1.1), nullptr);  // the lowest has none
  EXPECT_EQ(CrossLawSource(laws, laws[3], 3.0), nullptr);  // 1.30 < 3 x 0.44
  EXPECT_EQ(CrossLawSource(laws, laws[3], 2.9), &laws[2]);
  EXPECT_EQ(CrossLawSource(laws, laws[0], 0.0), nullptr);  // off
  std::vector<LawFit> failed = laws;
  failed[2].ok = false;
  EXPECT_EQ(CrossLawSource(failed, failed[0], 1.1), &failed[3]);
  FitConfig c;
  std::string why;
  ASSERT_TRUE(LoadBuiltinFitConfig(&c, &why)) << why;
  ASSERT_TRUE(c.IsValid(&why)) << why;
  c.solver.cross_law_ratio = 0.5;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("cross_law_ratio"), std::string::npos) << why;
}

// The wrong-branch start of LeavesAMinimumOnTheWrongBranch, rescue off, stays above the noise;
// one descent from another law's e, beta and db at the truth (K_c and mu start where the stuck
// fit left them) leaves that branch for one below uncertainty.max_rms with e and beta at the
// generating truth. Measured: rms 15.55 -> 2.29 (the rescue's 2.22 on this record: no bin rubs,
// the record floats in the dead band).
TEST(FitCrossLaw, DescentFromAnotherLawsSharedEstimatesLeavesTheWrongBranch) {
  const std::string store = SynthTask9();
  FitConfig c = WrongBranchConfig(store);
  c.solver.rescue_points = 0;
  std::string why;
  std::vector<FitSweep> fitted, held;
  ASSERT_TRUE(LoadFitData(c, &fitted, &held, &why)) << why;
  LawFit fit;
  ASSERT_TRUE(FitLaw(c, ContactLaw::kPiecewiseLinear, fitted, held, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  ASSERT_GT(fit.rms, 3.0) << "the start on the wrong branch reached the noise by itself";
  const double stuck_rms = fit.rms;
  const LawFit other = OtherLawAt(ContactLaw::kHuntCrossley, 0.3,
                                  {{"e", kE}, {"beta", kBetaDeg * kPi / 180.0}, {"db", 56.25e-6}});
  ASSERT_TRUE(ReseedFromLaw(c, fitted, held, other, nullptr, &fit, &why)) << why;
  ASSERT_FALSE(fit.cross_law_restarts.empty());
  EXPECT_NE(fit.cross_law_restarts.front().message.find("hunt-crossley"), std::string::npos);
  EXPECT_LT(fit.rms, c.uncertainty.max_rms) << "rms " << stuck_rms << " -> " << fit.rms;
  const ParameterEstimate* e = Find(fit, "e");
  const ParameterEstimate* beta = Find(fit, "beta");
  ASSERT_TRUE(e && beta);
  EXPECT_NEAR(e->value, kE, 0.02 * kE);
  EXPECT_NEAR(beta->value * 180.0 / kPi, kBetaDeg, 2.0);
  std::error_code ec;
  fs::remove_all(fs::path(store).parent_path(), ec);
}

}  // namespace
}  // namespace rubid
