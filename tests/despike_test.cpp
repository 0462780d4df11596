// Despiking at import: injected spikes found where they were put, the rotor's own sharp turns
// (impacts on the stop) and smooth peaks left alone.
#include "rubid/measurements/despike.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "rubid/simulate/synth.h"

namespace rubid {
namespace {

struct Injected {
  std::size_t first;
  int samples;
};

// A sinusoid of amplitude a (m) at n samples a revolution with Gaussian noise.
std::vector<float> Sinusoid(std::size_t count, double a, double n, double noise, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<float> v(count);
  for (std::size_t i = 0; i < count; ++i) v[i] = static_cast<float>(a * std::sin(2 * M_PI * i / n) + noise * g(rng));
  return v;
}

// Spikes of 15-30 um, 1-3 samples, random sign, every ~250 samples.
std::vector<Injected> Inject(std::vector<float>* v, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> height(15e-6, 30e-6);
  std::uniform_int_distribution<int> len(1, 3), sign(0, 1), jitter(0, 100);
  std::vector<Injected> out;
  for (std::size_t at = 200; at + 50 < v->size(); at += 200 + jitter(rng)) {
    const Injected s{at, len(rng)};
    const double h = sign(rng) ? height(rng) : -height(rng);
    for (int j = 0; j < s.samples; ++j) (*v)[at + j] = static_cast<float>((*v)[at + j] + h);
    out.push_back(s);
  }
  return out;
}

TEST(Despike, FindsInjectedSpikesOnASteepSignalAndOnlyThem) {
  // 400 um at 117 samples a revolution (2100 rpm at 4096 Hz): up to 21 um a sample, as steep as
  // the spikes are high, so a plain running median would miss most of them.
  const std::vector<float> clean = Sinusoid(60000, 400e-6, 117.0, 0.5e-6, 1);
  std::vector<float> v = clean;
  const std::vector<Injected> injected = Inject(&v, 2);
  ASSERT_GE(injected.size(), 150u);
  const std::vector<float> spiky = v;
  DespikeResult r;
  DespikeChannel(DespikeOptions(), &v, &r);
  EXPECT_NEAR(r.sigma, 1.3 * 0.5e-6, 0.1e-6);  // sample - reference: 1.3 x the white noise
  ASSERT_EQ(r.spikes(), injected.size());
  std::set<std::size_t> replaced;
  for (std::size_t k = 0; k < injected.size(); ++k) {
    EXPECT_EQ(r.spike_first[k], injected[k].first) << k;
    EXPECT_EQ(r.spike_samples[k], injected[k].samples) << k;
    for (int j = 0; j < injected[k].samples; ++j) replaced.insert(injected[k].first + j);
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (replaced.count(i)) EXPECT_NEAR(v[i], clean[i], 2.5e-6) << i;  // 5 sigma: noise of both
    else EXPECT_EQ(v[i], clean[i]) << i;
  }
  // The plain Hampel filter (9-sample running median, 6 sigma) on the same channel.
  int plain = 0;
  for (const Injected& s : injected) {
    std::vector<float> w(spiky.begin() + s.first - 4, spiky.begin() + s.first + 5);
    std::nth_element(w.begin(), w.begin() + 4, w.end());
    plain += std::fabs(spiky[s.first] - w[4]) > 6 * 0.5e-6;
  }
  EXPECT_LT(plain, 0.8 * injected.size());
  // Back as read.
  RestoreChannel(r, &v);
  EXPECT_EQ(v, spiky);
}

TEST(Despike, SmoothPeaksAreLeftAloneAtFewSamplesPerRevolution) {
  for (double n : {24.0, 40.0, 117.0}) {
    for (double noise : {0.0, 0.5e-6}) {
      std::vector<float> v = Sinusoid(20000, 100e-6, n, noise, 3);
      const std::vector<float> before = v;
      DespikeResult r;
      DespikeChannel(DespikeOptions(), &v, &r);
      EXPECT_EQ(r.spikes(), 0u) << n << " samples/rev, noise " << noise;
      EXPECT_EQ(v, before);
    }
  }
}

// A record on the rubbing branch: at 2100 rpm, 0.1 mm, the rotor hits the stop every revolution.
SynthOptions Rubbing(double sample_rate_hz) {
  SynthOptions o;
  o.model.d = 1e-4;
  o.from_rpm = 2100.0, o.to_rpm = 2080.0, o.rate_rpm_per_s = 20.0;
  o.direction = SweepDirection::kDown;
  o.start = SynthStart::kRub;
  o.settle_revs = 100;
  o.sample_rate_hz = sample_rate_hz;
  o.noise_m = 0.5e-6;
  return o;
}

TEST(Despike, LeavesTheImpactsOfARubbingRotorAlone) {
  RawRecord rec;
  std::string error;
  // At 2560 Hz (73 samples a revolution) the turns are sharpest: second differences of 25 um
  // against the noise's 1.2 um rms.
  ASSERT_TRUE(SynthesizeRecord(Rubbing(2560.0), &rec, nullptr, &error)) << error;
  double kink = 0.0;
  for (std::size_t i = 1; i + 1 < rec.size(); ++i)
    kink = std::max(kink, std::fabs(double(rec.y_m[i - 1]) - 2.0 * rec.y_m[i] + rec.y_m[i + 1]));
  EXPECT_GT(kink, 15e-6);
  for (std::vector<float>* ch : {&rec.x_m, &rec.y_m}) {
    DespikeResult r;
    DespikeChannel(DespikeOptions(), ch, &r);
    EXPECT_EQ(r.spikes(), 0u) << (ch == &rec.x_m ? "x" : "y");
  }
}

TEST(Despike, FindsTheSpikesSynthPutIntoARubbingRecord) {
  SynthOptions o = Rubbing(4096.0);
  o.from_rpm = 2100.0, o.to_rpm = 2000.0;  // 5 s
  RawRecord clean, spiky;
  std::string error;
  ASSERT_TRUE(SynthesizeRecord(o, &clean, nullptr, &error)) << error;
  o.spike_rate_per_s = 20.0;
  o.spike_m = 20e-6;
  SynthTruth truth;
  ASSERT_TRUE(SynthesizeRecord(o, &spiky, nullptr, &error, &truth)) << error;
  ASSERT_GE(truth.spikes.size(), 60u);
  DespikeResult rx, ry;
  DespikeChannel(DespikeOptions(), &spiky.x_m, &rx);
  DespikeChannel(DespikeOptions(), &spiky.y_m, &ry);
  std::set<std::pair<int, std::size_t>> found, put;
  for (std::size_t i : rx.spike_first) found.insert({0, i});
  for (std::size_t i : ry.spike_first) found.insert({1, i});
  for (const SynthSpike& s : truth.spikes) put.insert({s.probe, s.first_sample});
  // None made up. Some missed: a spike within a few samples of an impact, whose own departure
  // from the reference is larger, is not told from it (measured: 3% at 4096 Hz, 10% at 2560 Hz).
  for (const auto& f : found) EXPECT_EQ(put.count(f), 1u) << f.first << " " << f.second;
  EXPECT_GE(found.size(), 0.9 * put.size());
  // What was replaced is the spike-free record to noise level, but for a spike on an impact's
  // apex: the local quadratic cuts the apex (measured: 11 um of a 20 um spike, once in 5 s).
  std::size_t replaced = 0, close = 0;
  for (const DespikeResult* r : {&rx, &ry})
    for (std::size_t i : r->index) {
      const float got = (r == &rx ? spiky.x_m : spiky.y_m)[i], want = (r == &rx ? clean.x_m : clean.y_m)[i];
      ++replaced;
      close += std::fabs(got - want) < 2.5e-6;
      EXPECT_LT(std::fabs(got - want), 0.6 * o.spike_m) << i;
    }
  EXPECT_GE(close, 0.95 * replaced);
  const std::string note = DespikeFinding("y", DespikeOptions(), ry, spiky.time_s);
  EXPECT_EQ(note.rfind("despiked y: " + std::to_string(ry.spikes()) + " spike", 0), 0u) << note;
}

}  // namespace
}  // namespace rubid
