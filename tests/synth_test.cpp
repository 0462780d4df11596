// rubid synth: simulated record -> CSV -> import -> store, against a direct simulation.
#include "rubid/simulate/synth.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <map>
#include <sstream>

#include "measurement_fixtures.h"
#include "rubid/measurements/keyphasor.h"
#include "rubid/measurements/store.h"
#include "rubid/simulate/sweep.h"
#include "rubid/util/units.h"
#include "rubid/features/feature_table.h"

namespace rubid {
namespace {

using testing::TempDir;

int RunRubid(const std::string& args, std::string* err) {
  TempDir d;
  const std::string e = d.File("err");
  const int status = std::system((std::string(RUBID_CLI) + " " + args + " >/dev/null 2>" + e).c_str());
  std::ifstream f(e);
  err->assign(std::istreambuf_iterator<char>(f), {});
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const NamedValue* FindAttr(const SweepInfo& in, const std::string& name) {
  for (const NamedValue& nv : in.synthesis)
    if (nv.name == name) return &nv;
  return nullptr;
}

// pk-pk of a channel over record times [t0, t1).
double PkPk(const RawRecord& r, const std::vector<float>& ch, double t0, double t1) {
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (r.time_s[i] >= t0 && r.time_s[i] < t1) lo = std::min<double>(lo, ch[i]), hi = std::max<double>(hi, ch[i]);
  return hi - lo;
}
double Max(const RawRecord& r, const std::vector<float>& ch, double t0, double t1) {
  double hi = -HUGE_VAL;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (r.time_s[i] >= t0 && r.time_s[i] < t1) hi = std::max<double>(hi, ch[i]);
  return hi;
}

// Cubic (4-point Lagrange) interpolation of a uniformly sampled channel at time t.
double InterpolateAt(const RawRecord& r, const std::vector<float>& ch, double t) {
  const double dt = r.time_s[1] - r.time_s[0];
  const auto i = static_cast<std::size_t>(std::clamp(std::floor(t / dt) - 1.0, 0.0, double(r.size() - 4)));
  const double u = t / dt - i;
  double sum = 0.0;
  for (int j = 0; j < 4; ++j) {
    double w = 1.0;
    for (int m = 0; m < 4; ++m)
      if (m != j) w *= (u - m) / (j - m);
    sum += w * ch[i + j];
  }
  return sum;
}

// The store's reduced bins; fails the test on error.
std::vector<Features> ReadBins(const std::string& h5, SweepInfo* info = nullptr) {
  std::vector<Sweep> sweeps;
  std::string error;
  EXPECT_TRUE(ReadStore(h5, false, &sweeps, &error)) << error;
  std::vector<Features> bins;
  if (sweeps.empty()) return bins;
  EXPECT_TRUE(FeaturesFromTable(sweeps[0].reduced, &bins, &error)) << error;
  if (info) *info = sweeps[0].info;
  return bins;
}

// Rows of a CSV with a header, as numbers.
std::vector<std::map<std::string, double>> ReadNumericCsv(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) names.push_back(c);
  std::vector<std::map<std::string, double>> rows;
  while (std::getline(f, line)) {
    std::stringstream ls(line);
    std::map<std::string, double> row;
    std::string c;
    for (std::size_t k = 0; k < names.size() && std::getline(ls, c, ','); ++k) row[names[k]] = std::stod(c);
    rows.push_back(row);
  }
  return rows;
}

// A short record with the defaults of the tests below: no contact unless asked (d = 1 mm).
SynthOptions Short(double from, double to, double rate) {
  SynthOptions o;
  o.model.d = 1e-3;
  o.from_rpm = from;
  o.to_rpm = to;
  o.rate_rpm_per_s = rate;
  o.sample_rate_hz = 4096.0;
  o.settle_revs = 20;
  o.noise_m = 0.0;
  return o;
}

TEST(Synth, ImportedPkPkMatchesADirectSimulationOfTheSameRunUp) {
  // Through the critical speed with rub at 0.1 mm: 1400 -> 1800 rpm at 40 rpm/s.
  TempDir dir;
  const std::string h5 = dir.File("syn.h5"), csv = dir.File("syn.csv");
  std::string err;
  ASSERT_EQ(RunRubid("synth --law piecewise --set Kc=2000k --set mu=0.1 --clearance 0.1mm "
                     "--from 1400 --to 1800 --rate 40 --sample-rate 2560 --noise 1um --seed 7 "
                     "--name up -o " + h5 + " --csv " + csv, &err), 0) << err;
  std::vector<Sweep> sweeps;
  std::string error;
  ASSERT_TRUE(ReadStore(h5, false, &sweeps, &error)) << error;
  ASSERT_EQ(sweeps.size(), 1u);
  const Sweep& s = sweeps[0];
  EXPECT_TRUE(s.info.synthetic);
  EXPECT_EQ(s.info.source, "syn.csv");
  EXPECT_TRUE(s.info.findings.empty()) << s.info.findings.front();
  ASSERT_NE(FindAttr(s.info, "noise_m"), nullptr);
  EXPECT_DOUBLE_EQ(std::get<double>(FindAttr(s.info, "noise_m")->value), 1e-6);
  EXPECT_EQ(std::get<std::int64_t>(FindAttr(s.info, "seed")->value), 7);
  EXPECT_DOUBLE_EQ(std::get<double>(FindAttr(s.info, "Kc_N_per_m")->value), 7e7);
  EXPECT_EQ(std::get<std::string>(FindAttr(s.info, "law")->value), "piecewise");
  EXPECT_NEAR(s.info.noise_estimate_m, 1e-6, 0.3e-6);
  EXPECT_TRUE(std::filesystem::exists(csv));

  // The same run-up simulated directly, features per bin from exact keyphasor marks.
  Model model;
  model.d = 1e-4;
  SweepOptions so;
  so.integrator.rtol = 1e-9;
  std::vector<SweepPoint> direct;
  const SpeedProfile profile = SpeedProfile::Ramp(1400.0, 40.0, 10.0);
  ASSERT_TRUE(ContinuousSweep(model, profile, 10.0, StartState::kLinear, 200, so, &direct).ok);
  std::map<long, Features> by_bin;
  for (const SweepPoint& p : direct) by_bin[std::lround(p.features.speed_rpm / 10.0)] = p.features;

  std::vector<Features> bins;
  ASSERT_TRUE(FeaturesFromTable(s.reduced, &bins, &error)) << error;
  ASSERT_GE(bins.size(), 35u);
  int compared = 0;
  double max_pp_y = 0.0;
  for (const Features& f : bins) {
    const auto it = by_bin.find(std::lround(f.speed_rpm / 10.0));
    if (it == by_bin.end()) continue;
    const Features& g = it->second;
    ++compared;
    max_pp_y = std::max(max_pp_y, g.pp_y);
    // Noise (1 um rms) widens a direct pk-pk by a few sigma at each end; the raw sampling
    // (2560 Hz, ~100 samples per revolution) and resampling cost little beside it.
    EXPECT_NEAR(f.pp_x, g.pp_x, 8e-6 + 0.01 * g.pp_x) << f.speed_rpm;
    EXPECT_NEAR(f.pp_y, g.pp_y, 8e-6 + 0.01 * g.pp_y) << f.speed_rpm;
    EXPECT_NEAR(f.amp_1x_x, g.amp_1x_x, 2e-6 + 0.01 * g.amp_1x_x) << f.speed_rpm;
  }
  EXPECT_GE(compared, 35);
  EXPECT_GT(max_pp_y, 150e-6);  // the run went through the critical: there was something to match
}

TEST(Synth, NegativeRateIsARunDown) {
  TempDir dir;
  const std::string h5 = dir.File("down.h5");
  std::string err;
  ASSERT_EQ(RunRubid("synth --clearance 0.5mm --from 1500 --to 1700 --rate -100 --noise 0.5um "
                     "-o " + h5, &err), 0) << err;
  std::vector<Sweep> sweeps;
  std::string error;
  ASSERT_TRUE(ReadStore(h5, false, &sweeps, &error)) << error;
  EXPECT_EQ(sweeps[0].info.name, "down");
  EXPECT_EQ(sweeps[0].info.direction, SweepDirection::kDown);
  const auto& speed = sweeps[0].reduced.Find("speed_rpm")->values;
  ASSERT_GE(speed.size(), 10u);
  EXPECT_GT(speed.front(), 1680.0);
  for (std::size_t i = 1; i < speed.size(); ++i) EXPECT_LT(speed[i], speed[i - 1]);
  EXPECT_EQ(dir.List(), std::vector<std::string>{"down.h5"});  // the temporary CSV is gone
}

TEST(Synth, BadArgumentsFailWithoutOutput) {
  TempDir dir;
  const std::string h5 = dir.File("x.h5");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--clearance 0.1mm --set d=0.2mm", "give the clearance with --clearance"},
      {"--clearance 0.1mm --set Kc=-5", "Kc"},
      {"--clearance 0.1mm --sample-rate 300", "fewer than 16 samples"},
      {"--clearance 0.1mm --rate -20 --direction up", "run-down"},
      {"--clearance 0.1mm --from 1500 --to 1500", "different speeds"},
      {"--clearance 1", "clearance"},
      {"--clearance 0.1mm --keyphasor square", "use notch or ttl"},
      {"--clearance 0.1mm --start moving", "use settled, rest or rub"},
      {"--clearance 0.1mm --keyphasor ttl --ttl-width 1", "shorter than one sample"},
      {"--clearance 0.1mm --from 1500 --to 1600 --rate 100 --dwell 1s --record-start 3s", "--record-start"},
      {"--clearance 0.1mm --dwell 4rpm", "--dwell"},
      {"--clearance 0.1mm --drop-pulses 0.5", "--drop-pulses"},
      {"--clearance 0.1mm --spike-rate 2", "--spike > 0"},
      {"--clearance 0.1mm --runout 5", "--runout"},
      {"--clearance 0.1mm --csv " + dir.File("a.csv") + " --truth " + dir.File("a.csv"), "--truth names the same file"},
  };
  for (const auto& [args, expect] : cases) {
    std::string err;
    EXPECT_NE(RunRubid("synth " + args + " -o " + h5, &err), 0) << args;
    EXPECT_NE(err.find(expect), std::string::npos) << args << ": " << err;
    EXPECT_TRUE(dir.List().empty()) << args;
  }
  // A store that cannot be written takes the CSV with it.
  std::string err;
  EXPECT_NE(RunRubid("synth --clearance 0.1mm --from 1500 --to 1600 --rate 100 -o /nonexistent/x.h5 "
                     "--csv " + dir.File("x.csv"), &err), 0);
  EXPECT_NE(err.find("/nonexistent"), std::string::npos) << err;
  EXPECT_TRUE(dir.List().empty());
}

TEST(Synth, TtlKeyphasorIsSampledOnTheGridAndDetectedWithinASample) {
  SynthOptions o = Short(1500.0, 1560.0, 30.0);
  o.keyphasor = SynthKeyphasor::kTtl;
  o.keyphasor_noise_V = 0.05;
  RawRecord r;
  SynthTruth truth;
  std::string error;
  ASSERT_TRUE(SynthesizeRecord(o, &r, nullptr, &error, &truth)) << error;
  // High exactly while the shaft angle is within the first 5 deg of a revolution.
  const SpeedProfile profile = SpeedProfile::Ramp(1500.0, 30.0, 2.0);
  int high = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double rev = profile.Theta(r.time_s[i]) / (2 * kPi);
    const bool in_pulse = rev - std::floor(rev) < 5.0 / 360.0;
    high += in_pulse;
    EXPECT_NEAR(r.keyphasor_V[i], in_pulse ? 5.0 : 0.0, 0.3) << r.time_s[i];  // 6 sigma of noise
  }
  EXPECT_GE(high, 48 * 2);  // 5 deg at ~1530 rpm and 4096 Hz: 2.2 samples a pulse
  // Settled start: t = 0 is mark 0, and the truth's state there is the record's first sample.
  ASSERT_FALSE(truth.mark_s.empty());
  EXPECT_EQ(truth.mark_s[0], 0.0);
  EXPECT_EQ(static_cast<float>(truth.mark_state[0].x), r.x_m[0]);
  // The detector finds every pulse (the one under way at t = 0 gives no edge), each within a
  // sample interval of its mark.
  Revolutions revs;
  ASSERT_TRUE(RevolutionsFromKeyphasor(r.time_s, r.keyphasor_V, KeyphasorOptions(), &revs, &error)) << error;
  EXPECT_TRUE(revs.findings.empty());
  ASSERT_EQ(revs.start_s.size() + 1, truth.mark_s.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < revs.start_s.size(); ++k)
    worst = std::max(worst, std::fabs(revs.start_s[k] - truth.mark_s[k + 1]));
  EXPECT_LE(worst, 0.6 / o.sample_rate_hz);  // the edge is within a sample; its crossing mid-way
  EXPECT_GT(worst, 0.05 / o.sample_rate_hz);  // on the grid: the jitter is there (unlike a notch's)
}

TEST(Synth, RestStartGrowsFromZeroAndTheDwellHoldsTheSpeed) {
  SynthOptions o = Short(1200.0, 1260.0, 30.0);
  o.start = SynthStart::kRest;
  o.dwell_s = 2.0;
  RawRecord r;
  SynthTruth truth;
  std::string error;
  ASSERT_TRUE(SynthesizeRecord(o, &r, nullptr, &error, &truth)) << error;
  EXPECT_EQ(r.size(), static_cast<std::size_t>(4.0 * o.sample_rate_hz) + 1);
  EXPECT_EQ(r.x_m[0], 0.0f);
  EXPECT_EQ(r.y_m[0], 0.0f);
  const double omega = RpmToRadPerSec(1200.0), linear = LinearSteadyPkPk(o.model, omega);
  // From rest, the unbalance force moves the rotor as e w^2 t^2 / 2 at first.
  const double t2 = 2.0 / o.sample_rate_hz;
  EXPECT_NEAR(std::hypot(r.x_m[2], r.y_m[2]), o.model.e * omega * omega * t2 * t2 / 2, 0.05e-6);
  // The start-up transient decays (time constant 2 m / c = 0.29 s) toward the Jeffcott orbit.
  const double rev = 0.05;
  std::vector<double> dev(4, 0.0);
  for (int b = 0; b < 4; ++b)
    for (int k = 0; k < 8; ++k)
      dev[b] += std::fabs(PkPk(r, r.x_m, (8 * b + k) * rev, (8 * b + k + 1) * rev) - linear) / 8;
  EXPECT_GT(dev[0], 0.1 * linear);
  for (int b = 1; b < 4; ++b) EXPECT_LT(dev[b], 0.6 * dev[b - 1]) << b;
  EXPECT_NEAR(PkPk(r, r.x_m, 2.0 - rev, 2.0), linear, 0.01 * linear);
  // The dwell in the marks: 1200 rpm exactly until t = 2 s, then the ramp; the detected
  // revolutions agree to the notch's timing noise.
  int held = 0, ramped = 0;
  for (std::size_t k = 0; k + 1 < truth.mark_s.size(); ++k) {
    const double a = truth.mark_s[k], b = truth.mark_s[k + 1], rpm = 60.0 / (b - a);
    if (b <= 2.0) {
      ++held;
      EXPECT_NEAR(rpm, 1200.0, 1e-6) << a;
    } else if (a >= 2.0) {
      ++ramped;
      EXPECT_NEAR(rpm, 1200.0 + 30.0 * (0.5 * (a + b) - 2.0), 0.01) << a;
    }
  }
  EXPECT_EQ(held, 40);
  EXPECT_GE(ramped, 40);
  Revolutions revs;
  ASSERT_TRUE(RevolutionsFromKeyphasor(r.time_s, r.keyphasor_V, KeyphasorOptions(), &revs, &error)) << error;
  ASSERT_GE(revs.start_s.size() + 1, truth.mark_s.size());  // the mark at the last sample has no edge
  ASSERT_LE(revs.start_s.size(), truth.mark_s.size());
  for (int n = 0; n < revs.count(); ++n)
    EXPECT_NEAR(revs.Rpm(n), 60.0 / (truth.mark_s[n + 1] - truth.mark_s[n]), 0.5) << n;
  EXPECT_DOUBLE_EQ(truth.ramp_start_s, 2.0);
}

TEST(Synth, RecordStartShiftsTheTimeAxisAndTheTruth) {
  SynthOptions o = Short(1500.0, 1530.0, 30.0);
  o.start = SynthStart::kRest;
  o.dwell_s = 1.0;
  RawRecord base, late;
  SynthTruth tb, tl;
  std::string error;
  ASSERT_TRUE(SynthesizeRecord(o, &base, nullptr, &error, &tb)) << error;
  o.record_start_s = 0.7321;  // mid-transient, mid-dwell, between marks
  ASSERT_TRUE(SynthesizeRecord(o, &late, nullptr, &error, &tl)) << error;
  EXPECT_EQ(late.time_s[0], 0.0);
  EXPECT_NEAR(late.time_s.back(), 2.0 - 0.7321, 1.0 / o.sample_rate_hz);
  EXPECT_NEAR(tl.ramp_start_s, 1.0 - 0.7321, 1e-12);
  // The first mark is not at t = 0; marks are the base record's, 0.7321 s earlier.
  ASSERT_GE(tl.mark_s.size(), 30u);
  EXPECT_GT(tl.mark_s[0], 0.01);
  EXPECT_LT(tl.mark_s[0], 60.0 / 1500.0);
  const std::size_t off = tb.mark_s.size() - tl.mark_s.size();
  for (std::size_t k = 0; k < tl.mark_s.size(); ++k) {
    EXPECT_NEAR(tl.mark_s[k], tb.mark_s[k + off] - 0.7321, 1e-9);
    EXPECT_NEAR(tl.mark_state[k].x, tb.mark_state[k + off].x, 1e-9);
    EXPECT_NEAR(tl.mark_state[k].vy, tb.mark_state[k + off].vy, 1e-6);
  }
  // The record agrees with the truth at the first mark on its own time axis (a sample's shift
  // would cost ~4 um here).
  EXPECT_NEAR(InterpolateAt(late, late.x_m, tl.mark_s[0]), tl.mark_state[0].x, 0.05e-6);
  EXPECT_NEAR(InterpolateAt(late, late.y_m, tl.mark_s[0]), tl.mark_state[0].y, 0.05e-6);
  // Mid-transient: the state at the first mark is not yet the steady state's.
  const State steady = LinearSteadyState(o.model, RpmToRadPerSec(1500.0), 0.0);
  EXPECT_GT(std::hypot(tl.mark_state[0].x - steady.x, tl.mark_state[0].y - steady.y), 2e-6);
}

TEST(Synth, DroppedPulsesAreReportedByImportAtTheirTimes) {
  TempDir dir;
  const std::string h5 = dir.File("drop.h5"), truth_csv = dir.File("truth.csv");
  std::string err;
  ASSERT_EQ(RunRubid("synth --clearance 1mm --from 1500 --to 1600 --rate 50 --sample-rate 4096 "
                     "--noise 0.5um --keyphasor ttl --drop-pulses 0.05 -o " + h5 + " --truth " +
                     truth_csv, &err), 0) << err;
  const auto rows = ReadNumericCsv(truth_csv);
  ASSERT_GT(rows.size(), 50u);
  std::vector<double> expected;  // the revolution before a missing pulse starts at the mark before it
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_NEAR(rows[i].at("speed_rpm"), 1500.0 + 50.0 * rows[i].at("time_s"), 1e-4);
    if (rows[i].at("pulse") == 0.0) {
      ASSERT_GT(i, 0u);
      ASSERT_LT(i + 1, rows.size());
      EXPECT_EQ(rows[i - 1].at("pulse"), 1.0);
      expected.push_back(rows[i - 1].at("time_s"));
    }
  }
  EXPECT_EQ(expected.size(), static_cast<std::size_t>(std::lround(0.05 * rows.size())));
  SweepInfo info;
  ReadBins(h5, &info);
  std::vector<double> found;
  for (const std::string& f : info.findings)
    if (f.rfind("missing keyphasor pulse", 0) == 0) found.push_back(std::stod(f.substr(f.find("from t = ") + 9)));
  ASSERT_EQ(found.size(), expected.size());
  for (std::size_t k = 0; k < found.size(); ++k) EXPECT_NEAR(found[k], expected[k], 1.0 / 4096) << k;
}

TEST(Synth, DespikedImportMatchesTheSpikeFreeRecord) {
  // Through the critical speed with rub (impacts on the stop: sharp turns the despiker must keep).
  TempDir dir;
  const std::string common = "synth --clearance 0.1mm --from 1400 --to 1800 --rate 40 --sample-rate 2560 "
                             "--noise 0.5um --seed 3 ";
  std::string err;
  ASSERT_EQ(RunRubid(common + "-o " + dir.File("clean.h5"), &err), 0) << err;
  ASSERT_EQ(RunRubid(common + "--spike-rate 4 --spike 30um -o " + dir.File("spiky.h5"), &err), 0) << err;
  ASSERT_EQ(RunRubid(common + "--spike-rate 4 --spike 30um --no-despike -o " + dir.File("raw.h5"), &err), 0) << err;
  SweepInfo clean_info, spiky_info;
  const auto clean = ReadBins(dir.File("clean.h5"), &clean_info);
  const auto spiky = ReadBins(dir.File("spiky.h5"), &spiky_info);
  const auto raw = ReadBins(dir.File("raw.h5"));
  ASSERT_EQ(clean.size(), spiky.size());
  ASSERT_EQ(clean.size(), raw.size());
  ASSERT_GE(clean.size(), 35u);
  double worst = 0.0, worst_raw = 0.0;
  for (std::size_t b = 0; b < clean.size(); ++b) {
    worst = std::max({worst, std::fabs(spiky[b].pp_x - clean[b].pp_x), std::fabs(spiky[b].pp_y - clean[b].pp_y)});
    worst_raw = std::max({worst_raw, std::fabs(raw[b].pp_x - clean[b].pp_x), std::fabs(raw[b].pp_y - clean[b].pp_y)});
  }
  EXPECT_LT(worst, 1.5e-6);     // 3 sigma of the probe noise
  EXPECT_GT(worst_raw, 10e-6);  // without despiking the spikes show in the pk-pk
  for (const std::string& f : clean_info.findings) EXPECT_EQ(f.find("despiked"), std::string::npos) << f;
  int despike_notes = 0;
  for (const std::string& f : spiky_info.findings) despike_notes += f.rfind("despiked", 0) == 0;
  EXPECT_EQ(despike_notes, 2);  // x and y
  // raw/ keeps the record as read, spikes included.
  std::vector<Sweep> with_raw, clean_raw;
  std::string error;
  ASSERT_TRUE(ReadStore(dir.File("spiky.h5"), true, &with_raw, &error)) << error;
  ASSERT_TRUE(ReadStore(dir.File("clean.h5"), true, &clean_raw, &error)) << error;
  ASSERT_TRUE(with_raw[0].raw && clean_raw[0].raw);
  int differ = 0;
  for (std::size_t i = 0; i < with_raw[0].raw->size(); ++i)
    differ += std::fabs(with_raw[0].raw->x_m[i] - clean_raw[0].raw->x_m[i]) > 20e-6 ||
              std::fabs(with_raw[0].raw->y_m[i] - clean_raw[0].raw->y_m[i]) > 20e-6;
  EXPECT_GE(differ, 40);  // ~40 spikes of 1-3 samples in 10 s
}

TEST(Synth, ProbesAt45DegreesReduceLikeProbesAt0And90) {
  TempDir dir;
  const std::string common = "synth --clearance 0.1mm --from 1400 --to 1800 --rate 40 --sample-rate 2560 "
                             "--noise 0.5um --seed 5 ";
  std::string err;
  ASSERT_EQ(RunRubid(common + "-o " + dir.File("a.h5"), &err), 0) << err;
  ASSERT_EQ(RunRubid(common + "--probe-angles -45,45 -o " + dir.File("b.h5") + " --csv " + dir.File("b.csv"), &err), 0) << err;
  SweepInfo info;
  const auto a = ReadBins(dir.File("a.h5"));
  const auto b = ReadBins(dir.File("b.h5"), &info);
  EXPECT_EQ(info.probe_angle_x_deg, -45.0);
  EXPECT_EQ(info.probe_angle_y_deg, 45.0);
  ASSERT_EQ(a.size(), b.size());
  double max_pp_y = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    max_pp_y = std::max(max_pp_y, a[k].pp_y);
    EXPECT_NEAR(b[k].pp_x, a[k].pp_x, 3e-6 + 0.01 * a[k].pp_x) << a[k].speed_rpm;
    EXPECT_NEAR(b[k].pp_y, a[k].pp_y, 3e-6 + 0.01 * a[k].pp_y) << a[k].speed_rpm;
    EXPECT_NEAR(b[k].amp_1x_y, a[k].amp_1x_y, 1e-6 + 0.01 * a[k].amp_1x_y) << a[k].speed_rpm;
  }
  EXPECT_GT(max_pp_y, 150e-6);
  // rubid import of the kept CSV with the stored angles gives the same table; with the wrong
  // angles (the record read as if seen along x and y) it does not.
  ASSERT_EQ(RunRubid("import " + dir.File("b.csv") + " --clearance 0.1mm --direction up "
                     "--probe-angles -45,45 -o " + dir.File("c.h5"), &err), 0) << err;
  ASSERT_EQ(RunRubid("import " + dir.File("b.csv") + " --clearance 0.1mm --direction up -o " +
                     dir.File("d.h5"), &err), 0) << err;
  const auto c = ReadBins(dir.File("c.h5")), d = ReadBins(dir.File("d.h5"));
  ASSERT_EQ(c.size(), b.size());
  double wrong = 0.0;
  for (std::size_t k = 0; k < b.size(); ++k) {
    EXPECT_DOUBLE_EQ(c[k].pp_y, b[k].pp_y);
    if (k < d.size()) wrong = std::max(wrong, std::fabs(d[k].pp_y - b[k].pp_y));
  }
  EXPECT_GT(wrong, 20e-6);
}

TEST(Synth, RunoutHasTheGivenPkPkAndTurnsWithTheShaft) {
  // e = 0: the rotor stays at rest, the probes read only the runout.
  SynthOptions o = Short(300.0, 310.0, 20.0);
  o.model.e = 0.0;
  o.sample_rate_hz = 2560.0;  // 512 samples a revolution at 300 rpm
  o.dwell_s = 2.0;
  o.runout_m = 8e-6;
  RawRecord r;
  std::string error;
  ASSERT_TRUE(SynthesizeRecord(o, &r, nullptr, &error)) << error;
  EXPECT_NEAR(PkPk(r, r.x_m, 0.0, 0.2), 8e-6, 0.01e-6);
  EXPECT_NEAR(PkPk(r, r.y_m, 0.0, 0.2), 8e-6, 0.01e-6);
  // Fixed on the shaft: the probe at 90 deg sees what the one at 0 deg saw a quarter turn before.
  for (std::size_t i = 128; i < 1024; ++i) EXPECT_NEAR(r.y_m[i], r.x_m[i - 128], 1e-11) << i;
  // Through the import: the slow-roll bins read the runout's pk-pk (0.1 um noise).
  TempDir dir;
  std::string err;
  ASSERT_EQ(RunRubid("synth --set e=0 --runout 8um --clearance 0.1mm --from 300 --to 400 --rate 20 "
                     "--noise 0.1um -o " + dir.File("ro.h5"), &err), 0) << err;
  const auto bins = ReadBins(dir.File("ro.h5"));
  ASSERT_GE(bins.size(), 4u);
  for (const Features& f : bins) {
    EXPECT_NEAR(f.pp_x, 8e-6, 0.6e-6) << f.speed_rpm;
    EXPECT_GT(f.amp_2x_x, 0.2 * f.amp_1x_x) << f.speed_rpm;  // not only a 1X vector
  }
}

TEST(Synth, RunDownFromRestAt2100RpmEndsUpRubbingFromASettledStartItDoesNot) {
  // The paper's rig, Table 1, with the contact of its best fit.
  SynthOptions o;
  o.model.m = 1.25, o.model.c = 8.5, o.model.k = 35000.0, o.model.e = 36e-6;
  o.model.Kc = 2000.0 * o.model.k, o.model.mu = 0.1, o.model.db = 0.0, o.model.d = 1e-4;
  o.from_rpm = 2100.0, o.to_rpm = 2050.0, o.rate_rpm_per_s = 20.0;
  o.direction = SweepDirection::kDown;
  o.sample_rate_hz = 4096.0;
  o.noise_m = 0.0;
  o.dwell_s = 4.0;
  const double rev = 60.0 / 2100.0, d = o.model.d;
  const double linear = LinearSteadyPkPk(o.model, RpmToRadPerSec(2100.0));
  ASSERT_LT(linear, 2 * d);  // the linear orbit (170 um) clears the stop
  std::string error;
  for (SynthStart start : {SynthStart::kRest, SynthStart::kSettled, SynthStart::kRub}) {
    o.start = start;
    RawRecord r;
    ASSERT_TRUE(SynthesizeRecord(o, &r, nullptr, &error)) << error;
    const double pp_y = PkPk(r, r.y_m, 4.0 - rev, 4.0), top = Max(r, r.y_m, 4.0 - rev, 4.0);
    if (start == SynthStart::kSettled) {
      EXPECT_NEAR(pp_y, linear, 0.01 * linear);
      EXPECT_LT(top, 0.9 * d);
    } else {  // on the rubbing branch: at the stop, and a larger orbit than the linear one
      EXPECT_GT(top, d) << SynthStartName(start);
      EXPECT_GT(pp_y, 1.3 * linear) << SynthStartName(start);
    }
  }
}

TEST(Synth, KeyphasorMarksAndNoiseAreWhatWasAskedFor) {
  SynthOptions o;
  o.from_rpm = 1500.0;
  o.to_rpm = 1560.0;
  o.rate_rpm_per_s = 30.0;
  o.settle_revs = 20;
  o.noise_m = 0.0;
  RawRecord clean, noisy;
  std::string error;
  ASSERT_TRUE(SynthesizeRecord(o, &clean, nullptr, &error)) << error;
  o.noise_m = 2e-6;
  ASSERT_TRUE(SynthesizeRecord(o, &noisy, nullptr, &error)) << error;
  ASSERT_EQ(clean.size(), noisy.size());
  EXPECT_EQ(clean.size(), static_cast<std::size_t>(2.0 * o.sample_rate_hz) + 1);
  double sum2 = 0.0;
  for (std::size_t i = 0; i < clean.size(); ++i) sum2 += std::pow(noisy.x_m[i] - clean.x_m[i], 2);
  EXPECT_NEAR(std::sqrt(sum2 / clean.size()), 2e-6, 0.1e-6);

  // The detected keyphasor events sit on the profile's marks (theta = 2 pi n).
  const SpeedProfile profile = SpeedProfile::Ramp(1500.0, 30.0, 2.0);
  Revolutions revs;
  ASSERT_TRUE(RevolutionsFromKeyphasor(clean.time_s, clean.keyphasor_V, KeyphasorOptions(), &revs, &error)) << error;
  ASSERT_GE(revs.count(), 45);
  for (double t : revs.start_s) {
    const double n = std::round(profile.Theta(t) / (2 * kPi));
    // Within a thousandth of a revolution (0.4 deg of 1X phase).
    EXPECT_NEAR(t, profile.TimeAtAngle(2 * kPi * n), 1e-3 * 60.0 / 1500.0) << t;
  }
}

}  // namespace
}  // namespace rubid
