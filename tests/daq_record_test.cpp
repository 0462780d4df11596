// Identification on records made the way a DAQ records them: a TTL keyphasor
// sampled with the probes, a start from rest with a dwell, a bearing dead band. The replay at
// the generating parameters (the independent truth) must follow the record: with the marks
// rubid estimates as closely as with the exact ones, on the branch the record is on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rubid/fit/config.h"
#include "fit/cost.h"
#include "rubid/fit/load.h"
#include "rubid/fit/problem.h"
#include "rubid/fit/run.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

namespace fs = std::filesystem;

struct Record {
  std::string store, truth;
};

// `rubid synth` with the DAQ settings: 4096 Hz, 0.5 um noise, TTL 5 V for 5 deg, rest
// start, 4 s dwell, 20 rpm/s; d 0.1 mm, db 30 um, piecewise (Kc 2000k, mu 0.1).
Record Synth(const std::string& name, const std::string& range, const std::string& extra = "") {
  const fs::path dir = fs::temp_directory_path() / ("rubid_daq_" + std::to_string(getpid()));
  fs::create_directories(dir);
  Record r{(dir / (name + ".h5")).string(), (dir / (name + "_truth.csv")).string()};
  if (fs::exists(r.store)) return r;
  const std::string cmd = std::string(RUBID_CLI) + " synth --clearance 0.1mm " + range +
                          " --rate 20 --sample-rate 4096 --noise 0.5um --keyphasor ttl"
                          " --start rest --dwell 4s --set db=30um --set beta=40deg --seed 3"
                          " " + extra + " --name " + name + " -o " + r.store + " --truth " + r.truth +
                          " > " + (dir / "synth.log").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return r;
}

// Exact mark times from the truth CSV (column time_s).
std::vector<double> TrueMarks(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<double> t;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string mark, time;
    std::getline(ss, mark, ',');
    std::getline(ss, time, ',');
    t.push_back(std::stod(time));
  }
  return t;
}

FitConfig TruthConfig(const std::string& store) {
  FitConfig c = DefaultFitConfig();
  c.data = {store};
  c.free.clear();
  c.parameters["e"].value = 36e-6;
  c.parameters["beta"].value = 40.0 * kPi / 180.0;
  c.parameters["db"].value = 30e-6;
  c.parameters["Kc"].value = 2000 * 35000.0;
  c.parameters["mu"].value = 0.1;
  c.features.clear();  // as fits/rk4.toml: pk-pk and 1X phases, sigma from the noise
  for (const char* f : {"pp_x", "pp_y", "phase_1x_x", "phase_1x_y"}) {
    FeatureSetting s;
    s.name = f;
    s.floor = DefaultSigmaFloor(f);
    c.features.push_back(s);
  }
  c.bins.non_stationary = NonStationary::kKeep;
  c.forward.start = StartState::kMeasured;
  return c;
}

// Weighted rms of the replay at the truth.
double ReplayRms(const FitConfig& c, const FitSweep& sweep) {
  SweepTarget t;
  std::string why;
  EXPECT_TRUE(MakeSweepTarget(c, ContactLaw::kPiecewiseLinear, sweep, &t, &why)) << why;
  std::vector<double> r;
  const std::vector<FreeParameter> none;
  // As the fit compares them: the model's features with the probe noise's mean effect.
  EXPECT_TRUE(ComputeNoiseBias(&t, none, nullptr, c.forward, c.noise_bias_draws, &why)) << why;
  EXPECT_TRUE(EvaluateSweep(t, none, nullptr, c.forward, &r, nullptr, &why)) << why;
  double s2 = 0.0;
  for (double v : r) s2 += v * v;
  return std::sqrt(s2 / std::max<size_t>(1, r.size()));
}

// The detected marks replaced by the exact ones nearest to them.
FitSweep WithExactMarks(FitSweep s, const std::vector<double>& exact) {
  for (double& t : s.rev_start_s) {
    const auto it = std::lower_bound(exact.begin(), exact.end(), t);
    double best = it == exact.end() ? exact.back() : *it;
    if (it != exact.begin() && std::fabs(*(it - 1) - t) < std::fabs(best - t)) best = *(it - 1);
    t = best;
  }
  return s;
}

// ratio: how much worse than the exact marks' replay the estimated marks' may be. Bins in the
// jump are sensitive to microseconds of mark error and to the noise's realisation, so the ratio
// scatters from record to record (measured: 0.84-1.43 over five run-ups, docs/uncertainty.md).
void ExpectFaithfulReplay(const Record& rec, double ratio) {
  FitConfig c = TruthConfig(rec.store);
  std::vector<FitSweep> fitted, held;
  std::string why;
  ASSERT_TRUE(LoadFitData(c, &fitted, &held, &why)) << why;
  ASSERT_EQ(fitted.size(), 1u);
  const double estimated = ReplayRms(c, fitted[0]);
  const double exact = ReplayRms(c, WithExactMarks(fitted[0], TrueMarks(rec.truth)));
  std::cerr << "replay at the truth: weighted rms " << estimated << " (marks as estimated), "
            << exact << " (exact marks)\n";
  EXPECT_LT(exact, 1.5);  // the probe noise, not the replay, limits the fit
  EXPECT_LT(estimated, 1.5);
  EXPECT_LE(estimated, ratio * exact);
  // The public replay at a model (the study's truth column) takes every value from the model,
  // not from the config: the same rms as the config set by hand above.
  Model truth;
  truth.law = ContactLaw::kPiecewiseLinear;
  truth.d = 0.1e-3;
  truth.e = 36e-6;
  truth.beta = 40.0 * kPi / 180.0;
  truth.db = 30e-6;
  truth.Kc = 2000 * 35000.0;
  truth.mu = 0.1;
  FitConfig other = c;
  other.parameters["Kc"].value = 1.0e6;  // overridden by the model's
  double at = -1.0;
  ASSERT_TRUE(ReplayRmsAt(other, fitted, ContactLaw::kPiecewiseLinear, truth, &at, &why)) << why;
  EXPECT_NEAR(at, estimated, 1e-12 * estimated);
}

// The run-down: from rest at 2100 rpm the start-up transient reaches the stop and the
// rotor rubs from the first revolution on.
TEST(DaqRecord, ReplayAtTheTruthFollowsARunDownFromRest) {
  ExpectFaithfulReplay(Synth("down", "--from 2100 --to 1500 --direction down"), 1.1);
}

// A run-up with what else a DAQ records: probes at +-45 deg, dropped keyphasor pulses, probe
// spikes, a recording started 1.3 s into the dwell (not at a mark).
TEST(DaqRecord, ReplayAtTheTruthFollowsARunUpWithArtefacts) {
  ExpectFaithfulReplay(Synth("up", "--from 1400 --to 1900",
                             "--probe-angles -45,45 --drop-pulses 0.01 --spike-rate 2 "
                             "--spike 25um --record-start 1.3s"),
                       1.5);
}

}  // namespace
}  // namespace rubid
