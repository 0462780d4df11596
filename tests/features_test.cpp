// Response features on synthetic revolution-synchronous signals of known content.
#include "rubid/features/features.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace rubid {
namespace {

constexpr double kPiTest = 3.14159265358979323846;
double Deg(double rad) { return rad * 180.0 / kPiTest; }
double Rad(double deg) { return deg * kPiTest / 180.0; }

// a cos(order * theta - phase): a is the sinusoid amplitude (half the pk-pk), phase in deg.
struct Component {
  double order, amplitude, phase_deg;
};

double Evaluate(double dc, const std::vector<Component>& parts, double theta) {
  double v = dc;
  for (const Component& c : parts) v += c.amplitude * std::cos(c.order * theta - Rad(c.phase_deg));
  return v;
}

// theta = 2 pi (n + j / S): sample 0 of each revolution at the keyphasor mark.
SynchronousRecord MakeRecord(int S, int revs, double dc_x, const std::vector<Component>& x,
                             double dc_y, const std::vector<Component>& y) {
  SynchronousRecord r;
  r.samples_per_rev = S;
  for (int n = 0; n < revs; ++n) {
    for (int j = 0; j < S; ++j) {
      const double theta = 2.0 * kPiTest * (n + static_cast<double>(j) / S);
      r.x.push_back(Evaluate(dc_x, x, theta));
      r.y.push_back(Evaluate(dc_y, y, theta));
    }
    r.rpm.push_back(1000.0 + 10.0 * n);
  }
  return r;
}

void ExpectRelative(double expected, double actual, double tol, const char* what) {
  EXPECT_LE(std::abs(actual - expected), tol * std::abs(expected))
      << what << ": expected " << expected << ", got " << actual;
}

// Circular difference of two angles in degrees, in [0, 180].
double AngleDiffDeg(double a, double b) { return std::abs(std::remainder(a - b, 360.0)); }

const std::vector<Component> kX = {{1.0, 30e-6, 40.0},  {2.0, 8e-6, 100.0},  {3.0, 3e-6, 200.0},
                                   {0.5, 5e-6, 30.0},   {1.0 / 3, 2e-6, 300.0}};
const std::vector<Component> kY = {{1.0, 22e-6, 310.0}, {2.0, 1.5e-6, 5.0},  {3.0, 4e-6, 77.0},
                                   {0.5, 0.7e-6, 250.0}, {1.0 / 3, 9e-6, 123.0}};

TEST(Features, RecoversHarmonicAndSubharmonicContent) {
  const SynchronousRecord r = MakeRecord(64, 12, 1e-4, kX, -3e-5, kY);
  const Features f = ExtractFeatures(r, FeatureOptions{});
  const double tol = 1e-12;
  EXPECT_EQ(f.n_revs, 12);
  ExpectRelative(1e-4, f.mean_x, tol, "mean_x");
  ExpectRelative(-3e-5, f.mean_y, tol, "mean_y");
  ExpectRelative(2 * kX[0].amplitude, f.amp_1x_x, tol, "amp_1x_x");
  ExpectRelative(2 * kX[1].amplitude, f.amp_2x_x, tol, "amp_2x_x");
  ExpectRelative(2 * kX[2].amplitude, f.amp_3x_x, tol, "amp_3x_x");
  ExpectRelative(2 * kX[3].amplitude, f.amp_half_x, tol, "amp_half_x");
  ExpectRelative(2 * kX[4].amplitude, f.amp_third_x, tol, "amp_third_x");
  ExpectRelative(2 * kY[0].amplitude, f.amp_1x_y, tol, "amp_1x_y");
  ExpectRelative(2 * kY[1].amplitude, f.amp_2x_y, tol, "amp_2x_y");
  ExpectRelative(2 * kY[2].amplitude, f.amp_3x_y, tol, "amp_3x_y");
  ExpectRelative(2 * kY[3].amplitude, f.amp_half_y, tol, "amp_half_y");
  ExpectRelative(2 * kY[4].amplitude, f.amp_third_y, tol, "amp_third_y");
  ExpectRelative(40.0, f.phase_1x_x, tol, "phase_1x_x");
  ExpectRelative(310.0, f.phase_1x_y, tol, "phase_1x_y");
  EXPECT_DOUBLE_EQ(f.speed_rpm, 1055.0);  // mean of 1000 + 10 n, n = 0..11
}

TEST(Features, DftUsesLastWholeMultipleOfSixRevolutions) {
  SynchronousRecord r = MakeRecord(64, 14, 0.0, kX, 0.0, kY);
  r.x[5] += 1e-3;  // a spike in revolution 0, outside the DFT window
  const Features f = ExtractFeatures(r, FeatureOptions{});
  EXPECT_EQ(f.n_revs, 12);
  ExpectRelative(2 * kX[0].amplitude, f.amp_1x_x, 1e-12, "amp_1x_x");
  ExpectRelative(2 * kX[4].amplitude, f.amp_third_x, 1e-12, "amp_third_x");
  ExpectRelative(40.0, f.phase_1x_x, 1e-12, "phase_1x_x");
  EXPECT_GT(f.pp_x, 1e-3);                 // pk-pk sees every sample
  EXPECT_DOUBLE_EQ(f.speed_rpm, 1075.0);  // mean of 1000 + 10 n, n = 2..13
}

TEST(Features, FewerThanSixRevolutionsUseAllOfThem) {
  const std::vector<Component> half = {{1.0, 10e-6, 60.0}, {0.5, 4e-6, 10.0}};
  const Features f4 = ExtractFeatures(MakeRecord(32, 4, 0.0, half, 0.0, half), FeatureOptions{});
  EXPECT_EQ(f4.n_revs, 4);
  ExpectRelative(20e-6, f4.amp_1x_x, 1e-12, "amp_1x_x (4 revs)");
  ExpectRelative(8e-6, f4.amp_half_x, 1e-12, "amp_half_x (4 revs)");
  EXPECT_EQ(f4.amp_third_x, 0.0);  // 1/3X is off the bins of 4 revolutions

  const std::vector<Component> third = {{1.0, 10e-6, 60.0}, {1.0 / 3, 4e-6, 10.0}};
  const Features f3 = ExtractFeatures(MakeRecord(32, 3, 0.0, third, 0.0, third), FeatureOptions{});
  EXPECT_EQ(f3.n_revs, 3);
  ExpectRelative(8e-6, f3.amp_third_x, 1e-12, "amp_third_x (3 revs)");
  EXPECT_EQ(f3.amp_half_x, 0.0);
}

TEST(Features, BentlyPhaseLagOfKnownCosine) {
  // S = 360: sample j is at j deg, so the positive peak of the 1X signal sits on a sample.
  for (int phase : {0, 10, 90, 179, 180, 270, 359}) {
    const SynchronousRecord r = MakeRecord(360, 1, 0.0, {{1.0, 5e-6, double(phase)}}, 0.0,
                                           {{1.0, 5e-6, 0.0}});
    const Features f = ExtractFeatures(r, FeatureOptions{});
    EXPECT_GE(f.phase_1x_x, 0.0);
    EXPECT_LT(f.phase_1x_x, 360.0);
    EXPECT_LT(AngleDiffDeg(f.phase_1x_x, phase), 1e-10) << "phase " << phase;
    // Convention check independent of the formula: the peak follows the mark by the lag.
    const auto peak = std::max_element(r.x.begin(), r.x.end()) - r.x.begin();
    EXPECT_EQ(peak, phase);
  }
  // sin(theta) peaks a quarter revolution after the mark.
  SynchronousRecord r;
  r.samples_per_rev = 128;
  for (int j = 0; j < 6 * 128; ++j) {
    r.x.push_back(3e-6 * std::sin(2 * kPiTest * j / 128));
    r.y.push_back(-3e-6 * std::sin(2 * kPiTest * j / 128));
  }
  r.rpm.assign(6, 1600.0);
  const Features f = ExtractFeatures(r, FeatureOptions{});
  EXPECT_NEAR(f.phase_1x_x, 90.0, 1e-10);
  EXPECT_NEAR(f.phase_1x_y, 270.0, 1e-10);
}

TEST(Features, UnwrapPhaseKeepsStepsBelowHalfTurn) {
  const std::vector<double> truth = {350.0, 420.0, 560.0, 700.0, 820.0, 700.0, 530.0, 380.0, 200.0};
  std::vector<double> p;
  for (double t : truth) p.push_back(std::fmod(t, 360.0));
  p.insert(p.begin() + 3, std::numeric_limits<double>::quiet_NaN());
  UnwrapPhaseDeg(&p);
  ASSERT_EQ(p.size(), truth.size() + 1);
  EXPECT_TRUE(std::isnan(p[3]));
  p.erase(p.begin() + 3);
  for (std::size_t i = 0; i < truth.size(); ++i) EXPECT_NEAR(p[i], truth[i], 1e-12) << i;

  std::vector<double> falling = {10.0, 350.0, 290.0, 200.0, 30.0};
  UnwrapPhaseDeg(&falling);
  const std::vector<double> expected = {10.0, -10.0, -70.0, -160.0, -330.0};
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(falling[i], expected[i], 1e-12);
}

TEST(Features, RefinedPeakToPeakOfSampledSinusoid) {
  // S = 256, h = 2 pi / S; peaks between samples (phases swept over more than one spacing).
  // Raw samples miss by up to 1 - cos(h / 2) ~ h^2 / 8 = 7.5e-5 relative; the parabola vertex errs
  // by O(h^4): measured max 7.1e-9 relative, bound 1e-8.
  const double A = 25e-6;
  double worst_refined = 0.0, worst_raw = 0.0;
  for (double phase = 0.1; phase < 2.0; phase += 0.173) {
    const SynchronousRecord r =
        MakeRecord(256, 6, 1e-5, {{1.0, A, phase}}, 0.0, {{1.0, A, phase + 0.5}});
    FeatureOptions raw;
    raw.refine_peaks = false;
    worst_refined = std::max(worst_refined,
                             std::abs(ExtractFeatures(r, FeatureOptions{}).pp_x - 2 * A) / (2 * A));
    worst_raw = std::max(worst_raw, std::abs(ExtractFeatures(r, raw).pp_x - 2 * A) / (2 * A));
  }
  EXPECT_LT(worst_refined, 1e-8);
  EXPECT_GT(worst_raw, 1e-5);  // the refinement matters
  std::printf("pk-pk relative error at S = 256: refined %.3g, raw samples %.3g\n", worst_refined,
              worst_raw);
}

TEST(Features, PeakToPeakOfClippedSignalIsTheClipRange) {
  const double A = 10e-6, top = 0.8 * A, bottom = -0.6 * A;
  SynchronousRecord r = MakeRecord(128, 6, 0.0, {{1.0, A, 33.3}}, 0.0, {{1.0, A, 0.0}});
  for (double& v : r.x) v = std::clamp(v, bottom, top);
  for (bool refine : {true, false}) {
    FeatureOptions options;
    options.refine_peaks = refine;
    EXPECT_DOUBLE_EQ(ExtractFeatures(r, options).pp_x, top - bottom) << "refine " << refine;
  }
}

// 1X plus a component of the given order, 24 revolutions: periods up to 8 can be checked.
int PeriodOf(double order, double amplitude, const FeatureOptions& options = FeatureOptions{}) {
  const std::vector<Component> parts = {{1.0, 20e-6, 30.0}, {2.0, 3e-6, 0.0}, {order, amplitude, 45.0}};
  return ExtractFeatures(MakeRecord(64, 24, 0.0, parts, 0.0, parts), options).period;
}

TEST(Features, PeriodClassifier) {
  EXPECT_EQ(PeriodOf(3.0, 5e-6), 1);
  EXPECT_EQ(PeriodOf(0.5, 5e-6), 2);
  EXPECT_EQ(PeriodOf(1.0 / 3, 5e-6), 3);
  EXPECT_EQ(PeriodOf(0.25, 5e-6), 4);
  EXPECT_EQ(PeriodOf((std::sqrt(5.0) - 1) / 2, 5e-6), 0);  // incommensurate: quasi-periodic
  FeatureOptions short_search;
  short_search.max_period = 2;
  EXPECT_EQ(PeriodOf(1.0 / 3, 5e-6, short_search), 0);
}

TEST(Features, PeriodNoiseAllowance) {
  const std::vector<Component> parts = {{1.0, 20e-6, 30.0}};
  SynchronousRecord r = MakeRecord(64, 12, 0.0, parts, 0.0, parts);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-0.2e-6, 0.2e-6);  // 0.5 % of pk-pk
  for (double& v : r.x) v += noise(rng);
  for (double& v : r.y) v += noise(rng);
  EXPECT_EQ(ExtractFeatures(r, FeatureOptions{}).period, 0);
  FeatureOptions measured;
  measured.period_noise_m = 0.6e-6;  // > the largest |dz| = sqrt(2) * 0.4 um
  EXPECT_EQ(ExtractFeatures(r, measured).period, 1);
}

template <typename T>
SynchronousRecordT<T> JetSignal(const T& a, const T& phi, int S, int revs) {
  using std::cos;
  SynchronousRecordT<T> r;
  r.samples_per_rev = S;
  for (int n = 0; n < revs; ++n) {
    for (int j = 0; j < S; ++j) {
      const double th = 2.0 * kPiTest * (n + static_cast<double>(j) / S);
      r.x.push_back(a * cos(th - phi) + 0.3 * a * a * cos(2 * th - 2.0 * phi + 0.4) +
                    0.2 * cos(0.5 * th + 1.0));
      r.y.push_back(0.7 * cos(th - 0.2) + 0.25 * a * cos(3 * th - phi));
    }
    r.rpm.push_back(1500.0);
  }
  return r;
}

TEST(Features, JetDerivativesMatchFiniteDifferences) {
  using J = ceres::Jet<double, 2>;
  const double a = 1.3, phi = 0.7, h = 1e-6;
  const int S = 64, revs = 6;
  const FeaturesT<J> fj = ExtractFeatures(JetSignal(J(a, 0), J(phi, 1), S, revs), FeatureOptions{});
  auto eval = [&](double aa, double pp) {
    return ExtractFeatures(JetSignal(aa, pp, S, revs), FeatureOptions{});
  };
  const Features f0 = eval(a, phi);
  EXPECT_DOUBLE_EQ(fj.pp_x.a, f0.pp_x);
  EXPECT_DOUBLE_EQ(fj.amp_1x_x.a, f0.amp_1x_x);

  struct Check {
    const char* name;
    J FeaturesT<J>::*jet;
    double Features::*value;
  };
  const Check checks[] = {{"pp_x", &FeaturesT<J>::pp_x, &Features::pp_x},
                          {"pp_y", &FeaturesT<J>::pp_y, &Features::pp_y},
                          {"amp_1x_x", &FeaturesT<J>::amp_1x_x, &Features::amp_1x_x},
                          {"phase_1x_x", &FeaturesT<J>::phase_1x_x, &Features::phase_1x_x},
                          {"amp_2x_x", &FeaturesT<J>::amp_2x_x, &Features::amp_2x_x},
                          {"amp_3x_y", &FeaturesT<J>::amp_3x_y, &Features::amp_3x_y}};
  for (const Check& c : checks) {
    const double d_a = ((eval(a + h, phi).*c.value) - (eval(a - h, phi).*c.value)) / (2 * h);
    const double d_phi = ((eval(a, phi + h).*c.value) - (eval(a, phi - h).*c.value)) / (2 * h);
    const J& j = fj.*c.jet;
    const double scale = std::max({1.0, std::abs(d_a), std::abs(d_phi)});
    EXPECT_NEAR(j.v[0], d_a, 1e-7 * scale) << c.name << " d/da";
    EXPECT_NEAR(j.v[1], d_phi, 1e-7 * scale) << c.name << " d/dphi";
  }
  // Known exactly: 1X pk-pk = 2a, phase lag = phi (deg), so d/da = 2 and d phase/d phi = 180/pi.
  EXPECT_NEAR(fj.amp_1x_x.v[0], 2.0, 1e-12);
  EXPECT_NEAR(fj.amp_1x_x.v[1], 0.0, 1e-12);
  EXPECT_NEAR(fj.phase_1x_x.v[1], Deg(1.0), 1e-10);
  EXPECT_GT(std::abs(fj.pp_x.v[1]), 1e-3);  // pk-pk of x depends on phi through the 2X term
}

TEST(Features, ExtractOrbitRemovesMeanAndMarksKeyphasor) {
  const std::vector<Component> parts = {{1.0, 20e-6, 30.0}, {0.5, 4e-6, 0.0}};
  const SynchronousRecord r = MakeRecord(32, 8, 5e-5, parts, -2e-5, parts);
  const Orbit o = ExtractOrbit(r, 2, 4);
  ASSERT_EQ(o.x.size(), 4u * 32);
  ASSERT_EQ(o.dot_x.size(), 4u);
  double sx = 0.0, sy = 0.0;
  for (std::size_t i = 0; i < o.x.size(); ++i) {
    sx += o.x[i];
    sy += o.y[i];
    EXPECT_NEAR(o.x[i] - r.x[2 * 32 + i], -5e-5, 1e-15);  // 4 revs hold whole 1/2X cycles
  }
  EXPECT_NEAR(sx, 0.0, 1e-15);
  EXPECT_NEAR(sy, 0.0, 1e-15);
  for (int n = 0; n < 4; ++n) {
    EXPECT_DOUBLE_EQ(o.dot_x[n], o.x[n * 32]);
    EXPECT_DOUBLE_EQ(o.dot_y[n], o.y[n * 32]);
  }
  EXPECT_DOUBLE_EQ(o.speed_rpm, 1035.0);  // mean of 1020..1050
  EXPECT_THROW(ExtractOrbit(r, 6, 3), std::out_of_range);
  EXPECT_THROW(ExtractOrbit(r, -1, 2), std::out_of_range);
}

TEST(Features, RejectsMalformedRecordsAndOptions) {
  SynchronousRecord r = MakeRecord(16, 3, 0.0, {{1.0, 1e-6, 0.0}}, 0.0, {{1.0, 1e-6, 0.0}});
  SynchronousRecord bad = r;
  bad.x.pop_back();
  EXPECT_THROW(ExtractFeatures(bad, FeatureOptions{}), std::invalid_argument);
  bad = r;
  bad.rpm.pop_back();
  EXPECT_THROW(ExtractFeatures(bad, FeatureOptions{}), std::invalid_argument);
  bad = r;
  bad.x.resize(15);
  bad.y.resize(15);
  EXPECT_THROW(ExtractFeatures(bad, FeatureOptions{}), std::invalid_argument);
  EXPECT_THROW(ExtractFeatures(SynchronousRecord{}, FeatureOptions{}), std::invalid_argument);

  FeatureOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.max_period = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("max_period"), std::string::npos);
  EXPECT_THROW(ExtractFeatures(r, o), std::invalid_argument);
  o = FeatureOptions{};
  o.period_noise_m = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("period_noise_m"), std::string::npos);
  o = FeatureOptions{};
  o.period_tolerance = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(o.IsValid(&why));
}

}  // namespace
}  // namespace rubid
