#include "rubid/features/reduce.h"
#include "rubid/features/feature_table.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <complex>

#include "measurement_fixtures.h"

namespace rubid {
namespace {

using testing::kTwoPi;
using testing::MakeSynthetic;
using testing::SyntheticSpec;

constexpr double kDeg = 360.0 / kTwoPi;

// Phase difference folded into (-180, 180], deg.
double PhaseDiff(double a_deg, double b_deg) {
  double d = std::fmod(a_deg - b_deg, 360.0);
  if (d > 180.0) d -= 360.0;
  if (d <= -180.0) d += 360.0;
  return d;
}

bool Reduce(const RawRecord& raw, SweepDirection dir, const ReduceOptions& o, ReducedSweep* out,
            std::string* error) {
  Revolutions revs;
  if (!RevolutionsFromKeyphasor(raw.time_s, raw.keyphasor_V, KeyphasorOptions(), &revs, error))
    return false;
  return ReduceRecord(raw, revs, dir, o, out, error);
}

TEST(Reduce, RecoversKnownSinusoidAtConstantSpeed) {
  SyntheticSpec s;  // 1500 rpm, 5 kHz: 200 raw samples per revolution
  s.noise_m = 0.5e-6;
  s.kp_noise_V = 0.1;
  s.edge_frac = 0.02;
  const RawRecord raw = MakeSynthetic(s);
  ReducedSweep out;
  std::string error;
  ASSERT_TRUE(Reduce(raw, SweepDirection::kUp, ReduceOptions(), &out, &error)) << error;
  ASSERT_EQ(out.bins.size(), 1u);
  const Features& f = out.bins[0];
  EXPECT_NEAR(f.speed_rpm, 1500.0, 0.5);
  EXPECT_GE(f.n_revs, 45);
  EXPECT_NEAR(f.amp_1x_x, 2 * 50e-6, 0.5e-6);  // pk-pk
  EXPECT_NEAR(f.amp_1x_y, 2 * 30e-6, 0.5e-6);
  EXPECT_NEAR(PhaseDiff(f.phase_1x_x, 0.7 * kDeg), 0.0, 0.5);
  EXPECT_NEAR(PhaseDiff(f.phase_1x_y, 2.0 * kDeg), 0.0, 0.5);
  EXPECT_NEAR(f.amp_2x_x, 2 * 5e-6, 0.3e-6);
  EXPECT_NEAR(f.amp_2x_y, 0.0, 0.3e-6);
  EXPECT_NEAR(f.amp_half_x, 0.0, 0.3e-6);
  EXPECT_NEAR(f.mean_x, 3e-6, 0.2e-6);
  EXPECT_NEAR(f.mean_y, -2e-6, 0.2e-6);
  // Direct pk-pk: y is a pure sinusoid; noise can only widen it, by a few sigma at each end.
  EXPECT_GT(f.pp_y, 2 * 30e-6);
  EXPECT_LT(f.pp_y, 2 * 30e-6 + 8 * 0.5e-6);
  EXPECT_NEAR(out.noise_estimate_m, 0.5e-6, 0.1e-6);
  EXPECT_EQ(f.period, 1);  // with the noise-aware repeat tolerance
}

// x = 50 cos(theta - 0.7) um, y = 30 cos(theta - 2) um: the forward and reverse 1X are
// |X + i Y| and |conj(X) + i conj(Y)| pk-pk of the probes' 1X phasors X, Y (zero-pk: x = Re X e^{i theta}). The same
// spectrum comes back from the raw channels of a stored sweep (a store from before it).
TEST(Reduce, FullSpectrumPerBinFromTheProbePhasorsAndFromRaw) {
  SyntheticSpec s;
  s.noise_m = 0.5e-6;
  const RawRecord raw = MakeSynthetic(s);
  Revolutions revs;
  std::string error;
  ASSERT_TRUE(RevolutionsFromKeyphasor(raw.time_s, raw.keyphasor_V, KeyphasorOptions(), &revs, &error)) << error;
  ReducedSweep out;
  ASSERT_TRUE(ReduceRecord(raw, revs, SweepDirection::kUp, ReduceOptions(), &out, &error)) << error;
  ASSERT_EQ(out.spectra.size(), out.bins.size());
  const std::complex<double> X = std::polar(50e-6, -0.7), Y = std::polar(30e-6, -2.0);
  const std::complex<double> i(0.0, 1.0);
  const FullSpectrum& f = out.spectra[0];
  EXPECT_EQ(f.n_revs % 6, 0);
  for (std::size_t k = 0; k < f.order.size(); ++k) {
    if (f.order[k] == 1.0) EXPECT_NEAR(f.amp_pp[k], std::abs(X + i * Y), 0.5e-6);
    if (f.order[k] == -1.0) EXPECT_NEAR(f.amp_pp[k], std::abs(std::conj(X) + i * std::conj(Y)), 0.5e-6);
  }
  Sweep sweep;
  sweep.info.name = "synthetic";
  sweep.info.samples_per_rev = ReduceOptions().samples_per_rev;
  sweep.reduced = MakeReducedTable(out.bins);
  AddRevolutionSpans(out.first_rev, out.rev_count, &sweep.reduced);
  sweep.revolution_start_s = revs.start_s;
  sweep.revolution_used = revs.used;
  FullSpectrumTable from_raw;
  EXPECT_FALSE(FullSpectrumFromRaw(sweep, &from_raw, &error));  // no raw channels loaded
  EXPECT_NE(error.find("no raw channels"), std::string::npos) << error;
  sweep.raw = raw;
  ASSERT_TRUE(FullSpectrumFromRaw(sweep, &from_raw, &error)) << error;
  const FullSpectrumTable stored = MakeFullSpectrumTable(out.spectra);
  ASSERT_EQ(from_raw.amp_pp_um.size(), stored.amp_pp_um.size());
  for (std::size_t k = 0; k < stored.amp_pp_um.size(); ++k) EXPECT_NEAR(from_raw.amp_pp_um[k], stored.amp_pp_um[k], 1e-9);
}

TEST(Reduce, RunUpIsBinnedAndTracksAmplitudeAndUnwrappedPhase) {
  SyntheticSpec s;
  s.rpm0 = 1200.0;
  s.rate_rpm_per_s = 50.0;  // 1200 -> 1500 rpm in 6 s: ~4.5 revolutions per 10 rpm bin
  s.duration_s = 6.0;
  s.edge_frac = 0.02;
  s.ax = [](double rpm) { return 1e-6 * (20.0 + 0.1 * (rpm - 1200.0)); };
  s.phx = [](double rpm) { return kTwoPi * (rpm - 1200.0) / 300.0; };  // one full turn
  const RawRecord raw = MakeSynthetic(s);
  ReduceOptions o;
  ReducedSweep out;
  std::string error;
  ASSERT_TRUE(Reduce(raw, SweepDirection::kUp, o, &out, &error)) << error;
  ASSERT_GE(out.bins.size(), 29u);
  const ReducedTable table = MakeReducedTable(out.bins);
  const auto& speed = table.Find("speed_rpm")->values;
  const auto& amp = table.Find("amp_1x_x_um")->values;
  const auto& phase = table.Find("phase_1x_x_deg")->values;
  for (std::size_t i = 0; i < out.bins.size(); ++i) {
    if (i > 0) {
      EXPECT_GT(speed[i], speed[i - 1]);
      EXPECT_LT(std::fabs(phase[i] - phase[i - 1]), 180.0);  // unwrapped
    }
    EXPECT_NEAR(speed[i] / o.bin_rpm, std::round(speed[i] / o.bin_rpm), 0.3) << i;
    // Amplitude and phase change within a bin (0.2 um, 12 deg per 10 rpm), so the bin's values
    // are about those at its mean speed.
    EXPECT_NEAR(amp[i], 2 * (20.0 + 0.1 * (speed[i] - 1200.0)), 0.5) << speed[i];
    EXPECT_NEAR(PhaseDiff(phase[i], 360.0 * (speed[i] - 1200.0) / 300.0), 0.0, 4.0) << speed[i];
  }
  EXPECT_GT(phase.back() - phase.front(), 320.0);  // it went round, not folded back
  // Bins are consecutive, non-overlapping runs of revolutions in time order.
  ASSERT_EQ(out.first_rev.size(), out.bins.size());
  for (std::size_t i = 0; i < out.bins.size(); ++i) {
    EXPECT_GE(out.rev_count[i], o.min_revs_per_bin);
    EXPECT_GE(out.rev_count[i], out.bins[i].n_revs);
    if (i > 0) EXPECT_GE(out.first_rev[i], out.first_rev[i - 1] + out.rev_count[i - 1]);
  }
}

TEST(Reduce, ProbeAnglesRotateIntoTheContactFrame) {
  SyntheticSpec s;
  s.probe_x_deg = 45.0;   // RK-4 style, probes 45 deg either side of vertical
  s.probe_y_deg = 135.0;
  s.edge_frac = 0.02;
  const RawRecord raw = MakeSynthetic(s);
  ReduceOptions o;
  ReducedSweep wrong, right;
  std::string error;
  ASSERT_TRUE(Reduce(raw, SweepDirection::kUp, o, &wrong, &error)) << error;
  o.probe_angle_x_deg = 45.0;
  o.probe_angle_y_deg = 135.0;
  ASSERT_TRUE(Reduce(raw, SweepDirection::kUp, o, &right, &error)) << error;
  EXPECT_NEAR(right.bins[0].amp_1x_x, 2 * 50e-6, 0.3e-6);
  EXPECT_NEAR(right.bins[0].amp_1x_y, 2 * 30e-6, 0.3e-6);
  EXPECT_NEAR(PhaseDiff(right.bins[0].phase_1x_y, 2.0 * kDeg), 0.0, 0.5);
  EXPECT_NEAR(right.bins[0].mean_y, -2e-6, 0.1e-6);
  EXPECT_GT(std::fabs(wrong.bins[0].amp_1x_y - 2 * 30e-6), 10e-6);
}

TEST(Reduce, SlowRollVectorIsSubtracted) {
  // Runout (a 1X vector independent of speed) on top of a response that vanishes at slow roll.
  SyntheticSpec s;
  s.knots = {{0.0, 300.0}, {2.0, 300.0}, {4.0, 1500.0}, {5.0, 1500.0}};  // slow roll, ramp, hold
  s.sample_rate_hz = 2000.0;
  s.edge_frac = 0.03;
  s.a2 = 0.0;
  const double runout = 8e-6, runout_phase = 1.2;
  s.ax = [&](double rpm) {
    const double resp = 40e-6 * std::pow(rpm / 1500.0, 2);
    return std::abs(std::polar(resp, 0.3) + std::polar(runout, runout_phase));
  };
  s.phx = [&](double rpm) {
    const double resp = 40e-6 * std::pow(rpm / 1500.0, 2);
    return std::arg(std::polar(resp, 0.3) + std::polar(runout, runout_phase));
  };
  const RawRecord raw = MakeSynthetic(s);
  ReduceOptions o;
  o.slow_roll = SlowRoll::kVector;
  ReducedSweep out;
  std::string error;
  ASSERT_TRUE(Reduce(raw, SweepDirection::kUp, o, &out, &error)) << error;
  const Features& slow = out.bins.front();
  const Features& fast = out.bins.back();
  const double slow_resp = 40e-6 * std::pow(slow.speed_rpm / 1500.0, 2);
  const double fast_resp = 40e-6 * std::pow(fast.speed_rpm / 1500.0, 2);
  // Compensated: what is left is the response minus the response at slow roll (~1.6 um).
  EXPECT_NEAR(fast.amp_1x_x, 2 * (fast_resp - slow_resp), 0.4e-6);
  EXPECT_NEAR(PhaseDiff(fast.phase_1x_x, 0.3 * kDeg), 0.0, 1.0);
  EXPECT_LT(slow.amp_1x_x, 0.2e-6);
  EXPECT_EQ(std::count_if(out.notes.begin(), out.notes.end(), [](const std::string& n) {
              return n.find("slow-roll vector compensation from the bin at 300.0 rpm") != std::string::npos;
            }), 1) << out.notes.front();
}

TEST(Reduce, DirectionMustMatchTheSpeedTrend) {
  SyntheticSpec s;
  s.rpm0 = 1500.0;
  s.rate_rpm_per_s = -100.0;
  s.edge_frac = 0.02;
  const RawRecord raw = MakeSynthetic(s);
  ReducedSweep out;
  std::string error;
  EXPECT_FALSE(Reduce(raw, SweepDirection::kUp, ReduceOptions(), &out, &error));
  EXPECT_NE(error.find("direction is 'up'"), std::string::npos) << error;
  ASSERT_TRUE(Reduce(raw, SweepDirection::kDown, ReduceOptions(), &out, &error)) << error;
  for (std::size_t i = 1; i < out.bins.size(); ++i)
    EXPECT_LT(out.bins[i].speed_rpm, out.bins[i - 1].speed_rpm);  // in sweep order
}

TEST(Reduce, MissingPulseRevolutionIsNotUsed) {
  SyntheticSpec s;
  s.edge_frac = 0.02;
  const RawRecord raw = MakeSynthetic(s);
  std::vector<double> edges;
  std::string error;
  ASSERT_TRUE(FindKeyphasorEdges(raw.time_s, raw.keyphasor_V, KeyphasorOptions(), &edges, &error));
  const int total = static_cast<int>(edges.size()) - 1;
  edges.erase(edges.begin() + 10);
  Revolutions revs;
  ASSERT_TRUE(RevolutionsFromEdges(edges, 2e-4, KeyphasorOptions(), &revs, &error));
  TrackedRecord tracked;
  std::vector<std::string> notes;
  ASSERT_TRUE(OrderTrack(raw, revs, ReduceOptions(), &tracked, &notes, &error)) << error;
  EXPECT_EQ(tracked.record.revs(), total - 2);  // the double-length revolution is left out
  EXPECT_EQ(std::count(tracked.rev_index.begin(), tracked.rev_index.end(), 9), 0);
  EXPECT_EQ(std::count(tracked.rev_index.begin(), tracked.rev_index.end(), 10), 0);
  ReducedSweep out;
  ASSERT_TRUE(ReduceRecord(raw, revs, SweepDirection::kUp, ReduceOptions(), &out, &error)) << error;
  ASSERT_EQ(out.bins.size(), 1u);
  // The bin is one run of consecutive used revolutions: the longer side of the gap.
  EXPECT_EQ(out.rev_count[0], total - 11);
  EXPECT_EQ(out.first_rev[0], 11);
  EXPECT_LE(out.bins[0].n_revs, out.rev_count[0]);
  EXPECT_NEAR(out.bins[0].amp_1x_x, 2 * 50e-6, 0.3e-6);
  EXPECT_NEAR(out.bins[0].pp_y, 2 * 30e-6, 0.3e-6);  // no spurious half-revolution jump
}

TEST(Reduce, DataGapExcludesItsRevolution) {
  SyntheticSpec s;
  s.edge_frac = 0.02;
  RawRecord raw = MakeSynthetic(s);
  Revolutions revs;
  std::string error;
  ASSERT_TRUE(RevolutionsFromKeyphasor(raw.time_s, raw.keyphasor_V, KeyphasorOptions(), &revs, &error));
  // Drop 20 samples (4 ms) from the middle of revolution 5.
  const double mid = 0.5 * (revs.start_s[5] + revs.start_s[6]);
  const auto i = static_cast<std::ptrdiff_t>(mid * s.sample_rate_hz);
  for (auto* ch : {&raw.x_m, &raw.y_m, &raw.keyphasor_V}) ch->erase(ch->begin() + i, ch->begin() + i + 20);
  raw.time_s.erase(raw.time_s.begin() + i, raw.time_s.begin() + i + 20);
  TrackedRecord tracked;
  std::vector<std::string> notes;
  ASSERT_TRUE(OrderTrack(raw, revs, ReduceOptions(), &tracked, &notes, &error)) << error;
  EXPECT_EQ(tracked.record.revs(), revs.count() - 1);
  EXPECT_EQ(std::count(tracked.rev_index.begin(), tracked.rev_index.end(), 5), 0);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("data gap"), std::string::npos);
}

TEST(Reduce, InvalidOptionsAreRejected) {
  ReduceOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.probe_angle_y_deg = 2.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("parallel"), std::string::npos);
  o = ReduceOptions();
  o.bin_rpm = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  o = ReduceOptions();
  o.samples_per_rev = 4;
  EXPECT_FALSE(o.IsValid(&why));
}

TEST(Reduce, TableRoundTripsToFeatures) {
  Features f;
  f.speed_rpm = 1600;
  f.n_revs = 12;
  f.pp_x = 300e-6;
  f.phase_1x_y = 350.0;
  f.period = 2;
  Features g = f;
  g.phase_1x_y = 10.0;  // unwraps to 370
  const ReducedTable t = MakeReducedTable({f, g});
  EXPECT_DOUBLE_EQ(t.Find("phase_1x_y_deg")->values[1], 370.0);
  EXPECT_DOUBLE_EQ(t.Find("pp_x_um")->values[0], 300.0);
  EXPECT_EQ(t.Find("pp_x_um")->unit, "um");
  EXPECT_TRUE(t.Find("period")->integer);
  std::vector<Features> back;
  std::string error;
  ASSERT_TRUE(FeaturesFromTable(t, &back, &error)) << error;
  EXPECT_NEAR(back[1].phase_1x_y, 10.0, 1e-9);
  EXPECT_NEAR(back[0].pp_x, 300e-6, 1e-15);
  EXPECT_EQ(back[0].period, 2);
  EXPECT_EQ(back[0].n_revs, 12);
}

}  // namespace
}  // namespace rubid
