#include "rubid/measurements/keyphasor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "measurement_fixtures.h"

namespace rubid {
namespace {

using testing::MakeSynthetic;
using testing::SyntheticSpec;
using testing::TrueEdges;

// Largest distance from each true edge to the nearest found one.
double WorstEdgeError(const std::vector<double>& found, const std::vector<double>& truth) {
  double worst = 0.0;
  for (double t : truth) {
    double best = 1e9;
    for (double f : found) best = std::min(best, std::fabs(f - t));
    worst = std::max(worst, best);
  }
  return worst;
}

// Timing noise of one interpolated edge: voltage noise over the edge slope, s rms.
double EdgeJitter(const SyntheticSpec& s, double rpm) {
  return s.kp_noise_V / (std::fabs(s.pulse_V) / (s.edge_frac * 60.0 / rpm));
}

TEST(Keyphasor, HeavyNoiseOnAWidePulseStillGivesOneEdgePerRevolution) {
  SyntheticSpec s;
  s.rpm0 = 1800.0;
  s.sample_rate_hz = 4000.0;  // the 5% notch is ~7 samples wide
  s.kp_noise_V = 1.2;         // 12% of the notch depth: a single threshold would chatter
  const RawRecord r = MakeSynthetic(s);
  std::vector<double> edges;
  std::string error;
  ASSERT_TRUE(FindKeyphasorEdges(r.time_s, r.keyphasor_V, KeyphasorOptions(), &edges, &error)) << error;
  EXPECT_EQ(edges.size(), TrueEdges(s).size());
}

TEST(Keyphasor, NoisyPulseSeveralSamplesWideGivesInterpolatedEdges) {
  SyntheticSpec s;
  s.rpm0 = 1800.0;
  s.sample_rate_hz = 4000.0;  // 133 samples per revolution; the 5% notch is ~7 samples wide
  s.kp_noise_V = 0.3;
  s.edge_frac = 0.02;         // edges ~2.7 samples long: interpolation is meaningful
  const double jitter = EdgeJitter(s, s.rpm0);
  const RawRecord r = MakeSynthetic(s);
  std::vector<double> edges;
  std::string error;
  ASSERT_TRUE(FindKeyphasorEdges(r.time_s, r.keyphasor_V, KeyphasorOptions(), &edges, &error)) << error;
  const std::vector<double> truth = TrueEdges(s);
  ASSERT_EQ(edges.size(), truth.size());
  // Interpolated edge times are far better than the sample interval (250 us): within the
  // timing noise the voltage noise implies.
  EXPECT_LT(WorstEdgeError(edges, truth), 5.0 * jitter);
  EXPECT_LT(5.0 * jitter, 0.5 / s.sample_rate_hz);

  Revolutions revs;
  ASSERT_TRUE(RevolutionsFromKeyphasor(r.time_s, r.keyphasor_V, KeyphasorOptions(), &revs, &error));
  EXPECT_TRUE(revs.findings.empty());
  for (int n = 0; n < revs.count(); ++n) {
    EXPECT_NEAR(revs.Rpm(n), 1800.0, 1800.0 * 5.0 * std::sqrt(2.0) * jitter / (60.0 / 1800.0)) << n;
    EXPECT_EQ(revs.used[n], 1);
  }
}

TEST(Keyphasor, PositivePulseAndRampedSpeed) {
  SyntheticSpec s;
  s.rpm0 = 1200.0;
  s.rate_rpm_per_s = 300.0;
  s.pulse_V = -5.0;  // a projection: the pulse goes up
  s.edge_frac = 0.02;
  const RawRecord r = MakeSynthetic(s);
  Revolutions revs;
  std::string error;
  ASSERT_TRUE(RevolutionsFromKeyphasor(r.time_s, r.keyphasor_V, KeyphasorOptions(), &revs, &error)) << error;
  const std::vector<double> truth = TrueEdges(s);
  ASSERT_EQ(revs.start_s.size(), truth.size());
  EXPECT_LT(WorstEdgeError(revs.start_s, truth), 5.0 * EdgeJitter(s, 1200.0));
  for (int n = 0; n < revs.count(); ++n) {
    const double mid = 0.5 * (truth[n] + truth[n + 1]);
    const double rpm = 1200.0 + 300.0 * mid;
    EXPECT_NEAR(revs.Rpm(n), rpm, rpm * 5.0 * std::sqrt(2.0) * EdgeJitter(s, rpm) / (60.0 / rpm)) << n;
  }
}

TEST(Keyphasor, MissingPulseIsReportedAndItsRevolutionsExcluded) {
  SyntheticSpec s;
  s.edge_frac = 0.02;
  const RawRecord r = MakeSynthetic(s);
  const std::vector<double> truth = TrueEdges(s);
  std::vector<double> edges;
  std::string error;
  ASSERT_TRUE(FindKeyphasorEdges(r.time_s, r.keyphasor_V, KeyphasorOptions(), &edges, &error));
  ASSERT_EQ(edges.size(), truth.size());
  edges.erase(edges.begin() + 20);  // the notch that the probe missed
  Revolutions revs;
  ASSERT_TRUE(RevolutionsFromEdges(edges, 1.0 / s.sample_rate_hz, KeyphasorOptions(), &revs, &error));
  ASSERT_EQ(revs.findings.size(), 1u);
  EXPECT_EQ(revs.findings[0].kind, KeyphasorFinding::Kind::kMissingPulse);
  EXPECT_NEAR(revs.findings[0].time_s, truth[19], 1e-4);
  EXPECT_NE(revs.findings[0].message.find("missing keyphasor pulse"), std::string::npos);
  EXPECT_NE(revs.findings[0].message.find("1 pulse missing"), std::string::npos);
  // Split into two shaft revolutions (indices stay those of the shaft), both excluded.
  ASSERT_EQ(revs.start_s.size(), truth.size());
  EXPECT_NEAR(revs.start_s[20], truth[20], 1e-4);
  EXPECT_EQ(revs.used[19], 0);
  EXPECT_EQ(revs.used[20], 0);
  EXPECT_EQ(std::count(revs.used.begin(), revs.used.end(), 0), 2);
}

TEST(Keyphasor, GlitchIsReportedAndRemoved) {
  SyntheticSpec s;
  s.edge_frac = 0.02;
  RawRecord r = MakeSynthetic(s);
  const std::vector<double> truth = TrueEdges(s);
  // A spike of two samples a third of a revolution after event 10.
  const auto i = static_cast<std::size_t>((truth[10] + 0.33 * 0.04) * s.sample_rate_hz);
  r.keyphasor_V[i] = r.keyphasor_V[i + 1] = -10.0f;
  Revolutions revs;
  std::string error;
  ASSERT_TRUE(RevolutionsFromKeyphasor(r.time_s, r.keyphasor_V, KeyphasorOptions(), &revs, &error)) << error;
  ASSERT_EQ(revs.findings.size(), 1u);
  EXPECT_EQ(revs.findings[0].kind, KeyphasorFinding::Kind::kGlitch);
  EXPECT_NEAR(revs.findings[0].time_s, r.time_s[i], 2.0 / s.sample_rate_hz);
  ASSERT_EQ(revs.start_s.size(), truth.size());  // the extra edge is gone
  EXPECT_LT(WorstEdgeError(revs.start_s, truth), 5.0 * EdgeJitter(s, s.rpm0));
  EXPECT_EQ(std::count(revs.used.begin(), revs.used.end(), 0), 0);
}

TEST(Keyphasor, GlitchBeforeTheFirstTrueEdgeIsRemoved) {
  std::vector<double> edges{0.0};
  for (int k = 0; k < 20; ++k) edges.push_back(0.3 + 0.04 * k);  // 0.0 is a glitch: 0.3 s early
  edges[0] = 0.3 - 0.012;
  Revolutions revs;
  std::string error;
  ASSERT_TRUE(RevolutionsFromEdges(edges, 1e-4, KeyphasorOptions(), &revs, &error)) << error;
  ASSERT_EQ(revs.findings.size(), 1u);
  EXPECT_NEAR(revs.start_s.front(), 0.3, 1e-12);
  EXPECT_EQ(revs.count(), 19);
}

TEST(Keyphasor, TooFewPulsesFlatSignalAndNoiseOnlyAreErrors) {
  KeyphasorOptions o;
  std::string error;
  Revolutions revs;
  EXPECT_FALSE(RevolutionsFromEdges({0.0, 0.04, 0.08}, 1e-4, o, &revs, &error));
  EXPECT_NE(error.find("only 3 keyphasor pulses"), std::string::npos) << error;

  std::vector<double> t(1000);
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = i * 1e-3;
  std::vector<float> flat(t.size(), 0.0f);
  EXPECT_FALSE(RevolutionsFromKeyphasor(t, flat, o, &revs, &error));
  EXPECT_NE(error.find("no pulses"), std::string::npos) << error;

  std::mt19937_64 rng(3);
  std::normal_distribution<float> n(0.0f, 0.1f);
  std::vector<float> noise(t.size());
  for (float& v : noise) v = n(rng);
  EXPECT_FALSE(RevolutionsFromKeyphasor(t, noise, o, &revs, &error));
  EXPECT_NE(error.find("no pulses"), std::string::npos) << error;
}

TEST(Keyphasor, SpeedOutOfRangeIsAnError) {
  // 100 rev/s sampled at 500 Hz: 5 samples per revolution.
  std::vector<double> edges;
  for (int k = 0; k < 20; ++k) edges.push_back(0.01 * k);
  KeyphasorOptions o;
  Revolutions revs;
  std::string error;
  EXPECT_FALSE(RevolutionsFromEdges(edges, 1.0 / 500, o, &revs, &error));
  EXPECT_NE(error.find("out of range for the sample rate"), std::string::npos) << error;
  o.max_rpm = 3000.0;
  EXPECT_FALSE(RevolutionsFromEdges(edges, 1e-5, o, &revs, &error));
  EXPECT_NE(error.find("6000 rpm"), std::string::npos) << error;
  EXPECT_NE(error.find("above 3000 rpm"), std::string::npos) << error;
}

TEST(Keyphasor, SpeedChannelIsIntegratedIntoRevolutions) {
  // Speed ramp 600 -> 1200 rpm over 4 s: theta(t) = 10 t + 1.25 t^2 revolutions.
  std::vector<double> t;
  std::vector<float> rpm;
  for (int i = 0; i <= 4000; ++i) {
    t.push_back(i * 1e-3);
    rpm.push_back(static_cast<float>(600.0 + 150.0 * t.back()));
  }
  Revolutions revs;
  std::string error;
  ASSERT_TRUE(RevolutionsFromSpeed(t, rpm, KeyphasorOptions(), &revs, &error)) << error;
  const double turns = 10.0 * 4 + 1.25 * 16;  // 60 revolutions
  EXPECT_EQ(revs.count(), static_cast<int>(turns));
  for (int n = 0; n < revs.count(); ++n) {
    const double tn = (-10.0 + std::sqrt(100.0 + 5.0 * n)) / 2.5;  // 10 t + 1.25 t^2 = n
    EXPECT_NEAR(revs.start_s[n], tn, 1e-6) << n;
  }
}

// A TTL keyphasor (no slope: 0 V, then 5 V within one sample) sampled with the probes: the
// half-level crossing interpolated between the last low and the first high sample is their
// midpoint, so the edge time is unbiased and off by at most half a sample (uniformly: the
// sample interval over sqrt(12) rms). The shaft-angle estimate (shaft_angle.h) relies on it.
TEST(Keyphasor, TtlEdgeIsTheMidpointOfTheStraddlingSamples) {
  const double fs = 4096.0, rpm = 1234.5, period = 60.0 / rpm, phase = 0.0123;
  std::vector<double> t;
  std::vector<float> v;
  for (int i = 0; i < 4096 * 6; ++i) {
    t.push_back(i / fs);
    const double turns = (t.back() - phase) / period;
    v.push_back(turns >= 0.0 && turns - std::floor(turns) < 0.1 ? 5.0f : 0.0f);
  }
  std::vector<double> edges;
  std::string error;
  ASSERT_TRUE(FindKeyphasorEdges(t, v, KeyphasorOptions(), &edges, &error)) << error;
  double sum = 0.0, sq = 0.0;
  int n = 0;
  for (double e : edges) {
    const double mark = phase + std::round((e - phase) / period) * period;  // the true edge
    const double low = std::floor(mark * fs) / fs;                           // last low sample
    EXPECT_NEAR(e, low + 0.5 / fs, 1e-12);
    sum += e - mark, sq += (e - mark) * (e - mark), ++n;
  }
  ASSERT_GT(n, 100);
  const double rms = std::sqrt(sq / n), expected = 1.0 / fs / std::sqrt(12.0);
  EXPECT_LT(std::fabs(sum / n), 4.0 * expected / std::sqrt(n));  // unbiased
  EXPECT_NEAR(rms, expected, 0.1 * expected);
}

}  // namespace
}  // namespace rubid
