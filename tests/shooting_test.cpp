// Multiple shooting (simulation.shooting = "bins"): each bin replayed from the record's own state
// at its first keyphasor mark. Judged against the generating truth of `rubid synth` records: a
// run-down from rest whose dead band is wider than e, where the continuous replay at the truth
// leaves the record's branch, and a clean record where it does not; and the Jacobian against
// central differences with the restarts in place.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "fit_test_support.h"
#include "jacobian_check.h"
#include "rubid/fit/config.h"
#include "rubid/fit/load.h"
#include "rubid/fit/problem.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

namespace fs = std::filesystem;

fs::path RecordDir() {
  return fs::temp_directory_path() / ("rubid_shoot_" + std::to_string(getpid()));
}

// The records are made once per test program and removed at its end.
class RemoveRecords : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(RecordDir(), ec);
  }
};
const auto* const kRemoveRecords = ::testing::AddGlobalTestEnvironment(new RemoveRecords);

// `rubid synth` of a DAQ-like run-down from rest (1100-2100 rpm at 20 rpm/s, 4096 Hz, 0.5 um
// noise, TTL keyphasor, 4 s dwell, seed 1), the truth given by `truth` (--set ...).
std::string Synth(const std::string& name, const std::string& truth) {
  const fs::path dir = RecordDir();
  fs::create_directories(dir);
  const std::string store = (dir / (name + ".h5")).string();
  if (fs::exists(store)) return store;
  const std::string cmd = std::string(RUBID_CLI) +
                          " synth --from 1100 --to 2100 --direction down --sample-rate 4096"
                          " --noise 0.5um --keyphasor ttl --start rest --dwell 4s --seed 1 " +
                          truth + " --name " + name + " -o " + store + " > " +
                          (dir / "synth.log").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return store;
}

// Confusion study record 3 (piecewise): d 0.25 mm, K_c 1090.5k, mu 0.1875, beta 135 deg, e 36 um
// (the default); db as given (52.5 um: wider than e).
std::string SynthRecord(const std::string& db) {
  return Synth("db" + db, "--clearance 0.25mm --set Kc=1090.5k --set mu=0.1875 --set db=" + db +
                              " --set beta=135deg");
}

// fits/rk4.toml's settings (features, sigmas, start state), piecewise, every parameter fixed at
// the truth.
FitConfig TruthConfig(const std::string& store, double db, Shooting shooting) {
  FitConfig c;
  std::string why;
  EXPECT_TRUE(LoadBuiltinFitConfig(&c, &why)) << why;
  c.data = {store};
  c.laws = {ContactLaw::kPiecewiseLinear};
  c.free.clear();
  c.parameters["e"].value = 36e-6;
  c.parameters["beta"].value = 135.0 * kPi / 180.0;
  c.parameters["db"].value = db;
  c.parameters["Kc"].value = 1090.5 * 35000.0;  // 1090.5k: multiples of k
  c.parameters["mu"].value = 0.1875;
  c.forward.shooting = shooting;
  return c;
}

// Weighted rms of the replay at the truth, as the fit compares (the noise's mean effect added).
double ReplayRms(const FitConfig& c) {
  std::vector<FitSweep> fitted, held;
  std::string why;
  EXPECT_TRUE(LoadFitData(c, &fitted, &held, &why)) << why;
  if (fitted.size() != 1) return NAN;
  if (c.forward.shooting == Shooting::kBins) {
    EXPECT_TRUE(Shoots(c.forward, fitted[0])) << fitted[0].shooting_note;
    // Nodes whose motion is not smooth about the mark (a contact in the window) have no state.
    int nodes = 0;
    for (const FitSweep::ShootingNode& n : fitted[0].shooting) nodes += n.state.has_value();
    EXPECT_GE(nodes, 0.7 * fitted[0].bins.size()) << fitted[0].shooting_note;
    if (nodes < static_cast<int>(fitted[0].bins.size())) {
      EXPECT_NE(fitted[0].shooting_note.find("not smooth"), std::string::npos);
    }
  } else {
    EXPECT_TRUE(fitted[0].shooting.empty());
  }
  SweepTarget t;
  EXPECT_TRUE(MakeSweepTarget(c, ContactLaw::kPiecewiseLinear, fitted[0], &t, &why)) << why;
  const std::vector<FreeParameter> none;
  EXPECT_TRUE(ComputeNoiseBias(&t, none, nullptr, c.forward, c.noise_bias_draws, &why)) << why;
  std::vector<double> r;
  EXPECT_TRUE(EvaluateSweep(t, none, nullptr, c.forward, &r, nullptr, &why)) << why;
  double s2 = 0.0;
  for (double v : r) s2 += v * v;
  return std::sqrt(s2 / std::max<size_t>(1, r.size()));
}

// The record floats in the dead band (db 52.5 um > e): the continuous replay at the truth drifts
// off its branch; restarted at each bin it stays on it.
TEST(Shooting, ReplayAtTheTruthOfARecordFloatingInTheDeadBandFollowsIt) {
  const std::string store = SynthRecord("52.5um");
  const double off = ReplayRms(TruthConfig(store, 52.5e-6, Shooting::kOff));
  const double bins = ReplayRms(TruthConfig(store, 52.5e-6, Shooting::kBins));
  std::cerr << "replay at the truth, db 52.5 um: weighted rms " << off << " (continuous), " << bins
            << " (shooting)\n";
  EXPECT_LT(bins, 0.5 * off);
  EXPECT_LT(bins, 1.5) << "the probe noise, not the replay, limits the fit";
}

// Calibration study task 9 (tests/fit_rescue_test.cpp): d 0.475 mm, K_c 569.394k, mu 0.16875,
// db 56.25 um, beta -67.5 deg. Replayed continuously from its measured start at the truth, the
// shaft floats in the dead band about another centre than the record's.
TEST(Shooting, ReplayAtTheTruthOfTheRescueRecordComesBackToItsBranch) {
  const std::string store = Synth("task9", "--rtol 1e-10 --clearance 0.475mm --set Kc=569.394k "
                                           "--set mu=0.16875 --set db=56.25um --set beta=-67.5deg");
  auto config = [&](Shooting shooting) {
    FitConfig c = TruthConfig(store, 56.25e-6, shooting);
    c.parameters["beta"].value = -67.5 * kPi / 180.0;
    c.parameters["Kc"].value = 569.394 * 35000.0;
    c.parameters["mu"].value = 0.16875;
    return c;
  };
  const double off = ReplayRms(config(Shooting::kOff));
  const double bins = ReplayRms(config(Shooting::kBins));
  std::cerr << "replay at the truth, task 9: weighted rms " << off << " (continuous), " << bins
            << " (shooting)\n";
  EXPECT_LT(bins, 0.1 * off);
}

// A clean record (db 20 um < e) the continuous replay already follows: shooting does not hurt.
// Restarting every bin (shooting_tolerance 0) does: a node's velocity error (0.5 mm/s even with
// the windows clear of contacts) starts a free transient of a few um that a bin's 12 revolutions
// do not damp out.
TEST(Shooting, ReplayAtTheTruthOfACleanRecordStaysAtTheNoise) {
  const std::string store = SynthRecord("20um");
  const double off = ReplayRms(TruthConfig(store, 20e-6, Shooting::kOff));
  const double bins = ReplayRms(TruthConfig(store, 20e-6, Shooting::kBins));
  FitConfig every = TruthConfig(store, 20e-6, Shooting::kBins);
  every.forward.shooting_tolerance = 0.0;
  const double all = ReplayRms(every);
  std::cerr << "replay at the truth, db 20 um: weighted rms " << off << " (continuous), " << bins
            << " (shooting), " << all << " (every bin restarted)\n";
  EXPECT_LT(off, 1.5);
  EXPECT_LT(bins, 1.5);
  EXPECT_LT(bins, 1.2 * off);
  EXPECT_LT(bins, all);
}

// The replay spread under shooting carries the nodes' errors: on the clean record with every bin
// restarted, the model-error sigma of pk-pk is of the size of the free transient a node's
// velocity error starts (sigma_v / omega_n), where the continuous replay's spread (rounding only)
// is far below the noise.
TEST(Shooting, ReplaySpreadCarriesTheNodesErrors) {
  const std::string store = SynthRecord("20um");
  auto median_spread = [&](Shooting shooting, double* sigma_v) {
    FitConfig c = TruthConfig(store, 20e-6, shooting);
    c.forward.shooting_tolerance = 0.0;
    std::vector<FitSweep> fitted, held;
    std::string why;
    EXPECT_TRUE(LoadFitData(c, &fitted, &held, &why)) << why;
    SweepTarget t;
    EXPECT_TRUE(MakeSweepTarget(c, ContactLaw::kPiecewiseLinear, fitted[0], &t, &why)) << why;
    const std::vector<FreeParameter> none;
    EXPECT_TRUE(ComputeReplaySpread(&t, none, nullptr, c.forward, 8, 1e-6, &why)) << why;
    std::vector<double> pp, sv;
    for (size_t k = 0; k < t.sigma_model.size(); ++k) {
      const FeatureId id = t.features[k % t.features.size()];
      if (id == FeatureId::kPpX || id == FeatureId::kPpY) pp.push_back(t.sigma_model[k]);
    }
    for (const FitSweep::ShootingNode& n : fitted[0].shooting) {
      if (n.state) sv.push_back(n.state->sigma_velocity_m_per_s);
    }
    std::sort(pp.begin(), pp.end());
    std::sort(sv.begin(), sv.end());
    if (sigma_v) *sigma_v = sv.empty() ? NAN : sv[sv.size() / 2];
    return pp.empty() ? NAN : pp[pp.size() / 2];
  };
  double sigma_v = NAN;
  const double shot = median_spread(Shooting::kBins, &sigma_v);
  const double continuous = median_spread(Shooting::kOff, nullptr);
  const double transient = sigma_v / std::sqrt(35000.0 / 1.25);  // sigma_v / omega_n
  std::cerr << "replay spread of pk-pk, median: " << shot * 1e6 << " um shooting (node sigma_v "
            << sigma_v * 1e3 << " mm/s: transient " << transient * 1e6 << " um), " << continuous * 1e6
            << " um continuous\n";
  EXPECT_LT(continuous, 0.05e-6);
  EXPECT_GT(shot, 0.3 * transient);
  EXPECT_LT(shot, 10.0 * transient);
}

// A fit as a user runs it (fits/rk4.toml, piecewise, the configured start only, no profile) with
// shooting on recovers e, beta and db of record 3; the continuous replay's fit (4 starts) left
// e and db undetermined there (docs/fit-config.md, "Multiple shooting").
TEST(Shooting, FitFromTheConfiguredStartRecoversTheTruth) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(LoadBuiltinFitConfig(&c, &why)) << why;
  c.data = {SynthRecord("52.5um")};
  c.laws = {ContactLaw::kPiecewiseLinear};
  IgnoreUnusedParameters(&c, true);
  c.starts = 1;
  c.uncertainty.profile.clear();
  c.forward.shooting = Shooting::kBins;
  std::vector<FitSweep> fitted, held;
  ASSERT_TRUE(LoadFitData(c, &fitted, &held, &why)) << why;
  LawFit fit;
  ASSERT_TRUE(FitLaw(c, ContactLaw::kPiecewiseLinear, fitted, held, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  std::cerr << "rms " << fit.rms << ", e " << test::Find(fit, "e").value * 1e6 << " um, beta "
            << test::Find(fit, "beta").value * 180.0 / kPi << " deg, db "
            << test::Find(fit, "db").value * 1e6 << " um\n";
  EXPECT_LT(fit.rms, 1.0);
  EXPECT_NEAR(test::Find(fit, "e").value, 36e-6, 0.03 * 36e-6);
  EXPECT_NEAR(test::Find(fit, "beta").value * 180.0 / kPi, 135.0, 1.0);
  EXPECT_NEAR(test::Find(fit, "db").value, 52.5e-6, 0.03 * 52.5e-6);
  EXPECT_TRUE(test::Find(fit, "e").identifiable) << test::Find(fit, "e").reason;
}

// Calibration task 10 of studies/calibration_daq.toml, made as a DAQ records it: a run-up from rest
// (1100-2100 rpm at 20 rpm/s, 4 s dwell), probes at -45/+45 deg, 1 % of the pulses dropped, 2
// spikes a second of 25 um, the recording started 1.3 s into the start-up transient. Truth: d
// 0.275 mm, K_c 1610.49k, mu 0.01875, db 26.25 um, beta 112.5 deg, e 36 um.
std::string SynthDaqRunUp() {
  const fs::path dir = RecordDir();
  fs::create_directories(dir);
  const std::string store = (dir / "task10.h5").string();
  if (fs::exists(store)) return store;
  const std::string cmd =
      std::string(RUBID_CLI) +
      " synth --from 1100 --to 2100 --direction up --sample-rate 4096 --noise 0.5um"
      " --keyphasor ttl --start rest --dwell 4s --seed 1 --probe-angles -45,45 --drop-pulses 0.01"
      " --spike-rate 2 --spike 25um --record-start 1.3s --clearance 0.275mm --set Kc=1610.49k"
      " --set mu=0.01875 --set db=26.25um --set beta=112.5deg --name task10 -o " +
      store + " > " + (dir / "synth.log").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return store;
}

// shooting = "polish": the starts descend on the continuous cost, and the best one is polished
// with each bin shot. On this record the starts' descents under shooting end at rms 46 with K_c on
// its upper bound (docs/fit-config.md, "Multiple shooting"); the polish keeps the continuous
// basin and reaches the noise with the truth's e, beta, db and K_c.
TEST(Shooting, PolishKeepsTheBasinTheContinuousStartsFound) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(LoadBuiltinFitConfig(&c, &why)) << why;
  c.data = {SynthDaqRunUp()};
  c.laws = {ContactLaw::kPiecewiseLinear};
  IgnoreUnusedParameters(&c, true);
  c.uncertainty.profile.clear();
  c.forward.shooting = Shooting::kPolish;
  std::vector<FitSweep> fitted, held;
  ASSERT_TRUE(LoadFitData(c, &fitted, &held, &why)) << why;
  ASSERT_TRUE(Shoots(c.forward, fitted[0])) << fitted[0].shooting_note;
  LawFit fit;
  ASSERT_TRUE(FitLaw(c, ContactLaw::kPiecewiseLinear, fitted, held, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  const double kc_k = test::Find(fit, "Kc").value / 35000.0;
  std::cerr << "polish: rms " << fit.rms << " (" << (fit.shooting_kept ? "shooting" : "continuous")
            << " kept), e " << test::Find(fit, "e").value * 1e6 << " um, beta " << test::Find(fit, "beta").value * 180.0 / kPi << " deg, db "
            << test::Find(fit, "db").value * 1e6 << " um, Kc " << kc_k << "k, mu "
            << test::Find(fit, "mu").value << "\n";
  EXPECT_TRUE(fit.polished);
  EXPECT_FALSE(fit.polish.failed) << fit.polish.message;
  EXPECT_LT(fit.rms, 1.0);
  EXPECT_NEAR(test::Find(fit, "e").value, 36e-6, 0.03 * 36e-6);
  EXPECT_NEAR(test::Find(fit, "beta").value * 180.0 / kPi, 112.5, 2.0);
  EXPECT_NEAR(test::Find(fit, "db").value, 26.25e-6, 0.05 * 26.25e-6);
  EXPECT_NEAR(kc_k, 1610.49, 0.15 * 1610.49);
}

// shooting = "polish" on calibration task 9 (the shaft floats in a dead band wider than e): the
// shooting polish of the best start stops at rms 4.7 with e on its lower bound, where the
// continuous polish reaches the noise with the truth's e and beta. Both polishes are run and the
// lower -log likelihood is kept: here the continuous one, with the shot one kept aside.
TEST(Shooting, PolishKeepsTheContinuousReplayWhereItFitsBetter) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(LoadBuiltinFitConfig(&c, &why)) << why;
  c.data = {Synth("task9", "--rtol 1e-10 --clearance 0.475mm --set Kc=569.394k "
                           "--set mu=0.16875 --set db=56.25um --set beta=-67.5deg")};
  c.laws = {ContactLaw::kPiecewiseLinear};
  IgnoreUnusedParameters(&c, true);
  c.uncertainty.profile.clear();
  c.solver.rescue_points = 0;  // the polishes alone decide
  c.forward.shooting = Shooting::kPolish;
  std::vector<FitSweep> fitted, held;
  ASSERT_TRUE(LoadFitData(c, &fitted, &held, &why)) << why;
  LawFit fit;
  ASSERT_TRUE(FitLaw(c, ContactLaw::kPiecewiseLinear, fitted, held, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  std::cerr << "polish: rms " << fit.rms << " (shot polish cost " << fit.shot_polish.cost
            << ", continuous " << fit.polish.cost << "), e " << test::Find(fit, "e").value * 1e6
            << " um, beta " << test::Find(fit, "beta").value * 180.0 / kPi << " deg\n";
  EXPECT_FALSE(fit.shooting_kept);
  EXPECT_EQ(fit.shot_polish.index, -1);
  EXPECT_GT(fit.shot_polish.cost, 10.0 * fit.polish.cost);
  EXPECT_LT(fit.rms, 1.0);
  EXPECT_NEAR(test::Find(fit, "e").value, 36e-6, 0.02 * 36e-6);
  EXPECT_NEAR(test::Find(fit, "beta").value * 180.0 / kPi, -67.5, 1.0);
}

// A run-down from above the jump (regular motion), each bin restarted lead_revs before it from a
// state that is data (the linear steady state there): the Jets' derivatives, restarted from zero
// at each node, match central differences of the double path, which restarts at the same states.
TEST(Shooting, JacobianMatchesCentralDifferences) {
  Model truth;
  truth.db = 10e-6;
  const ForwardOptions tight = test::TightForward();
  FitSweep sweep = test::Synthesize(truth, test::RegularRunDown(), tight);
  const int lead = 2;
  for (const std::vector<int>& bin : sweep.bins) {
    FitSweep::ShootingNode node;
    node.rev = std::max(0, bin.front() - lead);
    const double omega = 2 * kPi / (sweep.rev_start_s[node.rev + 1] - sweep.rev_start_s[node.rev]);
    Model off_truth = truth;
    off_truth.e *= 1.3;  // not the replay's own state: the restart must show
    const State s = LinearSteadyState(off_truth, omega, 0.0);
    node.state = InitialState{sweep.rev_start_s[node.rev], s.x, s.y, s.vx, s.vy};
    sweep.shooting.push_back(node);
  }
  FitConfig config = test::TestConfig({"e", "beta", "db", "Kc", "mu"}, {"pp_x", "pp_y", "phase_1x_x"});
  config.forward = tight;
  config.forward.shooting = Shooting::kBins;
  config.forward.shooting_lead_revs = lead;
  config.forward.shooting_tolerance = 0.0;  // every bin from its node
  config.parameters["db"].value = truth.db;
  config.irregular_scatter = 0.0;
  std::string why;
  std::vector<FreeParameter> free;
  ASSERT_TRUE(FreeParameters(config, truth.law, {sweep}, &free, &why)) << why;
  SweepTarget target;
  ASSERT_TRUE(MakeSweepTarget(config, truth.law, sweep, &target, &why)) << why;
  std::vector<double> x;
  for (const FreeParameter& f : free) x.push_back(f.ToInternal(f.start) + 0.02);
  const int m = target.num_residuals();
  // The restarts act: the residuals differ from the continuous replay's.
  std::vector<double> shot, continuous;
  ASSERT_TRUE(EvaluateSweep(target, free, x.data(), config.forward, &shot, nullptr, &why)) << why;
  ForwardOptions off = config.forward;
  off.shooting = Shooting::kOff;
  ASSERT_TRUE(EvaluateSweep(target, free, x.data(), off, &continuous, nullptr, &why)) << why;
  double diff = 0.0;
  for (int k = 0; k < m; ++k) diff = std::max(diff, std::abs(shot[k] - continuous[k]));
  EXPECT_GT(diff, 0.1) << "shooting from other states must change the residuals";

  // The transient from a node curves a few rows sharply: central differences with h = 1e-5 are
  // off there by ~h^2 f''' (measured: 4.5e-4 of the column at 1e-5, 4e-5 at 3e-6).
  test::CheckJacobian(target, free, config.forward, x, 3e-5, 1e-6);
}

// A node after its bin's first revolution is refused, naming the sweep; none at all (a store
// without raw channels) replays continuously.
TEST(Shooting, ReplayRefusesANodeAfterItsBinAndRunsOnWithoutNodes) {
  Model truth;
  test::SynthSpec spec;
  FitSweep sweep = test::Synthesize(truth, spec);
  ForwardOptions o = test::TestForward();
  ForwardResult continuous, none;
  ASSERT_TRUE(SimulateSweep(truth, sweep, o, &continuous).ok);
  o.shooting = Shooting::kBins;
  EXPECT_FALSE(Shoots(o, sweep));
  ASSERT_TRUE(SimulateSweep(truth, sweep, o, &none).ok);
  for (size_t b = 0; b < sweep.bins.size(); ++b) {
    EXPECT_EQ(none.features[b].pp_y, continuous.features[b].pp_y) << "bin " << b;
  }
  sweep.shooting.assign(sweep.bins.size(), FitSweep::ShootingNode{});
  sweep.shooting[1].rev = sweep.bins[1].front() + 1;
  const SimulationStatus st = SimulateSweep(truth, sweep, o, &none);
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("sweep 'synthetic'"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("shooting node of bin 1"), std::string::npos) << st.message;
}

TEST(Shooting, ConfigReadsAndChecksTheSettings) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(ParseFitConfig("[simulation]\nshooting = \"bins\"\nshooting_lead_revs = 3\n"
                             "shooting_tolerance = 5\n",
                             "t.toml", &c, &why))
      << why;
  EXPECT_EQ(c.forward.shooting, Shooting::kBins);
  EXPECT_EQ(c.forward.shooting_lead_revs, 3);
  EXPECT_EQ(c.forward.shooting_tolerance, 5.0);
  EXPECT_EQ(DefaultFitConfig().forward.shooting, Shooting::kOff);
  FitConfig polish;
  ASSERT_TRUE(ParseFitConfig("[simulation]\nshooting = \"polish\"\n", "t.toml", &polish, &why)) << why;
  EXPECT_EQ(polish.forward.shooting, Shooting::kPolish);
  EXPECT_EQ(ShootingName(Shooting::kPolish), "polish");
  FitConfig bad;
  EXPECT_FALSE(ParseFitConfig("[simulation]\nshooting = \"revs\"\n", "t.toml", &bad, &why));
  EXPECT_NE(why.find("simulation.shooting"), std::string::npos) << why;
  EXPECT_NE(why.find("\"bins\""), std::string::npos) << why;
  EXPECT_NE(why.find("\"polish\""), std::string::npos) << why;
  FitConfig tol;
  const bool read = ParseFitConfig("data = [\"x.h5\"]\n[simulation]\nshooting_tolerance = -1\n",
                                   "t.toml", &tol, &why);
  EXPECT_FALSE(read && tol.IsValid(&why));
  EXPECT_NE(why.find("shooting_tolerance"), std::string::npos) << why;
  FitConfig lead;
  const bool parsed = ParseFitConfig("data = [\"x.h5\"]\n[simulation]\nshooting_lead_revs = -1\n",
                                     "t.toml", &lead, &why);
  EXPECT_FALSE(parsed && lead.IsValid(&why));
  EXPECT_NE(why.find("shooting_lead_revs"), std::string::npos) << why;
}

}  // namespace
}  // namespace rubid
