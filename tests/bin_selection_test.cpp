// Bin selection: the user's speed ranges and exclusions, and the flags on bins that are not
// stationary, on sweeps built revolution by revolution with a known pattern (a smooth response
// whose neighbours explain each bin, plus one trend, one spike, one dwell).
#include "rubid/fit/bin_selection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fit_test_support.h"
#include "rubid/fit/config.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/problem.h"
#include "fit/cost.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

struct BinSpec {
  double rpm0, rate_per_rev;  // speed of the first revolution, change per revolution (rpm)
  int revs;
  double amp0, amp_per_rev;   // 1X zero-pk amplitude, m, and its change per revolution
  int spike_rev = -1;         // a revolution with a 40 um spike on x
};

// Marks, bins, measured features and revolution scatter as the loader fills them; `lead`
// revolutions before the first bin (the record started earlier) belong to no bin.
FitSweep MakeSweep(const std::vector<BinSpec>& specs, int lead = 60, double noise = 0.5e-6) {
  FitSweep s;
  s.name = "made";
  s.samples_per_rev = 32;
  s.bin_rpm = 10;
  s.noise_m = noise;
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss(0.0, noise);
  double t = 0.0;
  s.rev_start_s.push_back(t);
  for (int n = 0; n < lead; ++n) s.rev_start_s.push_back(t += 60.0 / specs.front().rpm0);
  for (const BinSpec& b : specs) {
    SynchronousRecord rec;
    rec.samples_per_rev = s.samples_per_rev;
    std::vector<int> revs;
    for (int r = 0; r < b.revs; ++r) {
      const double rpm = b.rpm0 + b.rate_per_rev * r, amp = b.amp0 + b.amp_per_rev * r;
      revs.push_back(static_cast<int>(s.rev_start_s.size()) - 1);
      s.rev_start_s.push_back(t += 60.0 / rpm);
      rec.rpm.push_back(rpm);
      for (int j = 0; j < s.samples_per_rev; ++j) {
        const double th = 2 * kPi * j / s.samples_per_rev;
        rec.x.push_back(amp * std::cos(th) + gauss(rng) + (r == b.spike_rev && j == 5 ? 40e-6 : 0));
        rec.y.push_back(amp * std::sin(th) + gauss(rng));
      }
    }
    s.bins.push_back(revs);
    s.measured.push_back(ExtractFeatures(rec, FeatureOptions{}));
    s.scatter.push_back(RevolutionScatter(rec));
  }
  s.orbit_bins = {0, static_cast<int>(specs.size()) - 1};
  s.measured_orbits.resize(2);
  return s;
}

// A run-up through a resonance-like rise: 10 rpm bins of 14 revolutions, the amplitude
// growing steadily with speed (a bin's own rise is what its neighbours' slope says).
std::vector<BinSpec> SmoothRamp(int bins = 9) {
  std::vector<BinSpec> v;
  for (int b = 0; b < bins; ++b) {
    const double rpm = 1500 + 10 * b, amp = 40e-6 + 14 * b * 1e-6;
    v.push_back({rpm - 5, 10.0 / 14, 14, amp, 1e-6});
  }
  return v;
}

TEST(BinSelection, SmoothSweepIsStationary) {
  const FitSweep s = MakeSweep(SmoothRamp());
  for (const std::string& r : NonStationaryReasons(BinSelectionSettings{}, s)) EXPECT_EQ(r, "");
}

TEST(BinSelection, FlagsTheBinWhoseTrendItsNeighboursDoNotExplain) {
  std::vector<BinSpec> v = SmoothRamp();
  v[4].amp_per_rev = 6e-6;  // +78 um inside one bin: a jump, or a transient
  const std::vector<std::string> r = NonStationaryReasons(BinSelectionSettings{}, MakeSweep(v));
  EXPECT_NE(r[4].find("amplitude trend"), std::string::npos) << r[4];
  EXPECT_EQ(r[1], "");
  EXPECT_EQ(r[7], "");
}

TEST(BinSelection, FlagsAProbeSpike) {
  std::vector<BinSpec> v = SmoothRamp();
  v[2].spike_rev = 6;
  const std::vector<std::string> r = NonStationaryReasons(BinSelectionSettings{}, MakeSweep(v));
  EXPECT_NE(r[2].find("outlying revolution: a probe spike"), std::string::npos) << r[2];
  EXPECT_EQ(r[3], "");
}

TEST(BinSelection, FlagsADwellInsideARampButNotAStep) {
  std::vector<BinSpec> v = SmoothRamp();
  v[3].rate_per_rev = 0.0;  // the speed holds for a whole bin
  v[3].revs = 40;
  v[3].amp_per_rev = 0.0;
  const std::vector<std::string> r = NonStationaryReasons(BinSelectionSettings{}, MakeSweep(v));
  EXPECT_NE(r[3].find("speed dwells"), std::string::npos) << r[3];
  // A stepped sweep: every bin holds, none is a dwell.
  std::vector<BinSpec> steps = SmoothRamp();
  for (BinSpec& b : steps) b.rate_per_rev = 0.0, b.revs = 40, b.amp_per_rev = 0.0;
  for (const std::string& reason : NonStationaryReasons(BinSelectionSettings{}, MakeSweep(steps))) {
    EXPECT_EQ(reason.find("speed"), std::string::npos) << reason;
  }
}

TEST(BinSelection, FlagsTheStartTransient) {
  // No lead: the first bin ends 0.56 s after the record starts, within 3 x 2m/c = 0.88 s.
  const std::vector<std::string> r =
      NonStationaryReasons(BinSelectionSettings{}, MakeSweep(SmoothRamp(), 0));
  EXPECT_NE(r[0].find("start transient"), std::string::npos) << r[0];
  EXPECT_EQ(r[3], "");
}

TEST(BinSelection, SpeedRangeAndExcludeLeaveBinsOutWithTheReason) {
  FitSweep s = MakeSweep(SmoothRamp());
  BinSelectionSettings o;
  o.all.range = SpeedInterval{1505, 1600};  // drops 1500
  o.per_sweep["made"].exclude = {{1540, 1540}};
  o.per_sweep["made"].exclude_single = {true};
  ASSERT_TRUE(SelectBins(o, &s, nullptr));
  ASSERT_EQ(s.left_out.size(), 2u);
  EXPECT_NE(s.left_out[0].reason.find("speed_range"), std::string::npos);
  EXPECT_NEAR(s.left_out[1].speed_rpm, 1540, 1);
  EXPECT_NE(s.left_out[1].reason.find("excluded (for this sweep)"), std::string::npos);
  EXPECT_EQ(s.bins.size(), 7u);
  EXPECT_EQ(s.measured.size(), 7u);
  EXPECT_EQ(s.scatter.size(), 7u);
  std::string why;
  EXPECT_TRUE(s.IsValid(&why)) << why;
  // The orbit of the removed first bin went with it; the last one's index moved down.
  ASSERT_EQ(s.orbit_bins.size(), 1u);
  EXPECT_EQ(s.orbit_bins[0], 6);
  EXPECT_EQ(s.measured_orbits.size(), 1u);
}

TEST(BinSelection, NoBinLeftIsAnError) {
  FitSweep s = MakeSweep(SmoothRamp());
  BinSelectionSettings o;
  o.all.range = SpeedInterval{3000, 4000};
  std::string why;
  EXPECT_FALSE(SelectBins(o, &s, &why));
  EXPECT_NE(why.find("sweep 'made': no speed bin left"), std::string::npos) << why;
}

TEST(BinSelection, DownweightInflatesSigmaAndExcludeRemoves) {
  std::vector<BinSpec> v = SmoothRamp();
  v[4].amp_per_rev = 6e-6;
  FitSweep down = MakeSweep(v), out = down, kept = down;
  BinSelectionSettings o;
  ASSERT_TRUE(SelectBins(o, &down, nullptr));
  EXPECT_EQ(down.bin_sigma_factor[4], 3.0);
  EXPECT_EQ(down.bin_sigma_factor[3], 1.0);
  o.non_stationary = NonStationary::kKeep;
  ASSERT_TRUE(SelectBins(o, &kept, nullptr));
  FitConfig c = test::TestConfig({"e"});
  SweepTarget td, tk;
  std::string why;
  down.clearance_m = kept.clearance_m = 1e-4;
  ASSERT_TRUE(MakeSweepTarget(c, ContactLaw::kPiecewiseLinear, down, &td, &why)) << why;
  ASSERT_TRUE(MakeSweepTarget(c, ContactLaw::kPiecewiseLinear, kept, &tk, &why)) << why;
  EXPECT_DOUBLE_EQ(td.sigma[4 * 2], 3.0 * tk.sigma[4 * 2]);
  EXPECT_DOUBLE_EQ(td.sigma[3 * 2], tk.sigma[3 * 2]);
  o.non_stationary = NonStationary::kExclude;
  ASSERT_TRUE(SelectBins(o, &out, nullptr));
  ASSERT_EQ(out.left_out.size(), 1u);
  EXPECT_NE(out.left_out[0].reason.find("not stationary: amplitude trend"), std::string::npos);
}

TEST(BinSelection, ParsesSpeedsWithUnits) {
  SpeedInterval r;
  bool single;
  std::string why;
  ASSERT_TRUE(ParseSpeedInterval("1200:2000", &r, &single, &why));
  EXPECT_FALSE(single);
  EXPECT_NEAR(r.lo_rpm, 1200, 1e-9);
  EXPECT_NEAR(r.hi_rpm, 2000, 1e-9);
  ASSERT_TRUE(ParseSpeedInterval("25Hz", &r, &single, &why));
  EXPECT_TRUE(single);
  EXPECT_NEAR(r.lo_rpm, 1500, 1e-9);
  EXPECT_FALSE(ParseSpeedInterval("2000:1200", &r, &single, &why));
  EXPECT_NE(why.find("lower speed exceeds"), std::string::npos);
  EXPECT_FALSE(ParseSpeedInterval("12mm:2000", &r, &single, &why));
}

TEST(BinSelection, ConfigAndCommandLine) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(ParseFitConfig("data = [\"x.h5\"]\n[bins]\nspeed_range = \"1200:2000\"\n"
                             "exclude = [1590, \"1600:1620\"]\nnon_stationary = \"exclude\"\n"
                             "[bins.sweeps.\"d0.1mm_down\"]\nspeed_range = [1300, \"1900rpm\"]\n",
                             "t.toml", &c, &why)) << why;
  ASSERT_TRUE(c.bins.all.range);
  EXPECT_NEAR(c.bins.all.range->hi_rpm, 2000, 1e-9);
  ASSERT_EQ(c.bins.all.exclude.size(), 2u);
  EXPECT_TRUE(c.bins.all.exclude_single[0]);
  EXPECT_FALSE(c.bins.all.exclude_single[1]);
  EXPECT_EQ(c.bins.non_stationary, NonStationary::kExclude);
  ASSERT_TRUE(c.bins.per_sweep.count("d0.1mm_down"));
  EXPECT_NEAR(c.bins.per_sweep["d0.1mm_down"].range->lo_rpm, 1300, 1e-9);
  EXPECT_FALSE(ParseFitConfig("data = [\"x.h5\"]\n[bins]\n\nspeed_range = \"2000\"\n", "t.toml", &c, &why));
  EXPECT_NE(why.find("t.toml:4: bins.speed_range"), std::string::npos) << why;
  FitOverrides o;
  o.speed_ranges = {"up=1100:1500"};
  o.excludes = {"1590"};
  o.non_stationary = "keep";
  FitConfig d = DefaultFitConfig();
  ASSERT_TRUE(ApplyOverrides(o, &d, &why)) << why;
  EXPECT_NEAR(d.bins.per_sweep["up"].range->hi_rpm, 1500, 1e-9);
  EXPECT_EQ(d.bins.non_stationary, NonStationary::kKeep);
  o.non_stationary = "drop";
  EXPECT_FALSE(ApplyOverrides(o, &d, &why));
  EXPECT_NE(why.find("--non-stationary 'drop'"), std::string::npos) << why;
}

// The loss per bin: one bin corrupted by 60 um (a spike the despiker missed, ~80 sigma) pulls
// a per-sweep fit off the truth; with Huber per bin it loses its grip.
TEST(BinSelection, OneBadBinLosesItsGripUnderThePerBinLoss) {
  Model truth;
  truth.beta = 0.4;
  FitSweep sweep = test::SynthesizeBetween(truth, 1400, 1560);  // below the rub: e alone
  sweep.measured[3].pp_y += 60e-6;
  FitConfig c = test::TestConfig({"e"});
  c.parameters["e"].value = 30e-6;
  c.starts = 1;
  c.uncertainty.profile.clear();
  c.irregular_scatter = 0;  // near the critical speed every bin's pk-pk scatters
  LawFit trivial, huber;
  std::string why;
  c.loss = LossKind::kTrivial;
  ASSERT_TRUE(FitLaw(c, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &trivial, &why)) << why;
  c.loss = LossKind::kHuber;
  ASSERT_TRUE(FitLaw(c, ContactLaw::kPiecewiseLinear, {sweep}, {}, nullptr, &huber, &why)) << why;
  const double e_trivial = trivial.parameters[0].value, e_huber = huber.parameters[0].value;
  EXPECT_LT(std::fabs(e_huber - truth.e), 0.3 * std::fabs(e_trivial - truth.e))
      << "e trivial " << e_trivial * 1e6 << " um, huber " << e_huber * 1e6 << " um";
}

}  // namespace
}  // namespace rubid
