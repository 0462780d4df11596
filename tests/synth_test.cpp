// rubid synth: simulated record -> CSV -> import -> store, against a direct simulation.
#include "rubid/measurements/synth.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <map>

#include "measurement_fixtures.h"
#include "rubid/measurements/keyphasor.h"
#include "rubid/measurements/store.h"
#include "rubid/simulate/sweep.h"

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
