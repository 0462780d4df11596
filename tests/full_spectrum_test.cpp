// Full spectrum against analytic orbits: forward and reverse circles, a straight line, a
// reverse 1/2X, and the x probe's 1X rebuilt from the forward and reverse 1X.
#include "rubid/features/full_spectrum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <random>
#include <stdexcept>

namespace rubid {
namespace {

constexpr double kPiTest = 3.14159265358979323846;

// S samples per revolution, theta = 2 pi (n + j / S), sample 0 at the keyphasor mark.
SynchronousRecord Record(int S, int revs, const std::function<std::complex<double>(double)>& z) {
  SynchronousRecord r;
  r.samples_per_rev = S;
  for (int n = 0; n < revs; ++n) {
    for (int j = 0; j < S; ++j) {
      const std::complex<double> v = z(2.0 * kPiTest * (n + static_cast<double>(j) / S));
      r.x.push_back(v.real());
      r.y.push_back(v.imag());
    }
    r.rpm.push_back(1500.0);
  }
  return r;
}

double At(const FullSpectrum& s, double order) {
  for (std::size_t i = 0; i < s.order.size(); ++i)
    if (std::abs(s.order[i] - order) < 1e-9) return s.amp_pp[i];
  ADD_FAILURE() << "order " << order << " not on the grid";
  return std::nan("");
}

// Every order but `keep` is zero to rounding (relative to scale).
void ExpectOnly(const FullSpectrum& s, const std::vector<double>& keep, double scale) {
  for (std::size_t i = 0; i < s.order.size(); ++i) {
    bool kept = false;
    for (double k : keep) kept = kept || std::abs(s.order[i] - k) < 1e-9;
    if (!kept) EXPECT_LT(s.amp_pp[i], 1e-12 * scale) << "order " << s.order[i];
  }
}

TEST(FullSpectrum, GridIsSignedOrdersWithoutZero) {
  const std::vector<double> o = FullSpectrumOrders({});
  ASSERT_EQ(o.size(), 48u);  // 24 reverse, 24 forward, 1/6X steps to 4X
  EXPECT_DOUBLE_EQ(o.front(), -4.0);
  EXPECT_DOUBLE_EQ(o.back(), 4.0);
  for (double v : o) EXPECT_NE(v, 0.0);
}

TEST(FullSpectrum, ForwardCircleIsOnlyForwardOneX) {
  const double a = 40e-6, phase = 0.7;  // radius, m; phase at the mark, rad
  const FullSpectrum s = ComputeFullSpectrum(
      Record(128, 12, [&](double th) { return std::polar(a, th + phase); }));
  EXPECT_EQ(s.n_revs, 12);
  EXPECT_NEAR(At(s, 1.0), 2 * a, 1e-12 * a);  // pk-pk: the circle's diameter
  ExpectOnly(s, {1.0}, a);
  for (std::size_t i = 0; i < s.order.size(); ++i)
    if (std::abs(s.order[i] - 1.0) < 1e-9) EXPECT_NEAR(s.phase_deg[i], phase * 180 / kPiTest, 1e-9);
}

TEST(FullSpectrum, ReverseCircleIsOnlyReverseOneX) {
  const double a = 25e-6;
  const FullSpectrum s = ComputeFullSpectrum(
      Record(128, 6, [&](double th) { return std::polar(a, -th); }));
  EXPECT_NEAR(At(s, -1.0), 2 * a, 1e-12 * a);
  ExpectOnly(s, {-1.0}, a);
}

TEST(FullSpectrum, LineSplitsIntoHalfForwardHalfReverse) {
  const double a = 30e-6;  // x = a cos(theta): pk-pk 2a
  const FullSpectrum s = ComputeFullSpectrum(
      Record(64, 18, [&](double th) { return std::complex<double>(a * std::cos(th), 0.0); }));
  EXPECT_NEAR(At(s, 1.0), a, 1e-12 * a);  // half the x pk-pk each
  EXPECT_NEAR(At(s, -1.0), a, 1e-12 * a);
  ExpectOnly(s, {1.0, -1.0}, a);
}

TEST(FullSpectrum, ReverseHalfXAndForwardTwoXFallOnTheirOrders) {
  const double a = 10e-6, b = 4e-6;
  // 15 revolutions: the window is the last 12 (a multiple of 6), where the 1/2X is periodic.
  const FullSpectrum s = ComputeFullSpectrum(Record(128, 15, [&](double th) {
    return std::polar(a, -0.5 * th) + std::polar(b, 2.0 * th + 1.0) + std::complex<double>(5e-6, -3e-6);
  }));
  EXPECT_EQ(s.n_revs, 12);
  EXPECT_NEAR(At(s, -0.5), 2 * a, 1e-12 * a);
  EXPECT_NEAR(At(s, 2.0), 2 * b, 1e-12 * a);
  ExpectOnly(s, {-0.5, 2.0}, a);  // the orbit centre stays out of the spectrum
}

TEST(FullSpectrum, OrdersOffTheWindowOrPastNyquistAreNaN) {
  // 4 revolutions: 1/2X and 1/4 steps are on bins, 1/6X and 1/3X are not.
  const FullSpectrum few = ComputeFullSpectrum(
      Record(128, 4, [&](double th) { return std::polar(1e-6, th); }));
  EXPECT_EQ(few.n_revs, 4);
  EXPECT_TRUE(std::isnan(At(few, 1.0 / 3)));
  EXPECT_TRUE(std::isnan(At(few, -1.0 / 6)));
  EXPECT_FALSE(std::isnan(At(few, -0.5)));
  EXPECT_NEAR(At(few, 1.0), 2e-6, 1e-18);
  // 8 samples per revolution: orders at or above 4X (Nyquist) are NaN, 3.5X is not.
  const FullSpectrum coarse = ComputeFullSpectrum(
      Record(8, 6, [&](double th) { return std::polar(1e-6, th); }));
  EXPECT_TRUE(std::isnan(At(coarse, 4.0)));
  EXPECT_TRUE(std::isnan(At(coarse, -4.0)));
  EXPECT_FALSE(std::isnan(At(coarse, 3.5)));
}

// The x probe's 1X is X_1 = (Z_+ + conj(Z_-)) / 2, so its pk-pk is 2 |Z_+ + conj(Z_-)| (Z the
// complex components): checked against ExtractFeatures on an orbit of several orders.
TEST(FullSpectrum, ForwardAndReverseOneXRebuildTheProbeOneX) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::complex<double> cp(u(rng), u(rng)), cm(u(rng), u(rng)), c2(u(rng), u(rng));
  const SynchronousRecord r = Record(128, 12, [&](double th) {
    return 1e-5 * (cp * std::polar(1.0, th) + cm * std::polar(1.0, -th) + c2 * std::polar(1.0, -2 * th));
  });
  const FullSpectrum s = ComputeFullSpectrum(r);
  std::complex<double> zp, zm;
  for (std::size_t i = 0; i < s.order.size(); ++i) {
    const std::complex<double> z = std::polar(0.5 * s.amp_pp[i], s.phase_deg[i] * kPiTest / 180);
    if (std::abs(s.order[i] - 1.0) < 1e-9) zp = z;
    if (std::abs(s.order[i] + 1.0) < 1e-9) zm = z;
  }
  const Features f = ExtractFeatures(r, FeatureOptions{});
  EXPECT_NEAR(2.0 * std::abs(zp + std::conj(zm)), f.amp_1x_x, 1e-9 * f.amp_1x_x);
  EXPECT_NEAR(2.0 * std::abs(zp - std::conj(zm)), f.amp_1x_y, 1e-9 * f.amp_1x_y);
}

TEST(FullSpectrum, RefusesBrokenRecordsAndOptions) {
  SynchronousRecord r = Record(16, 6, [](double th) { return std::polar(1.0, th); });
  r.x.pop_back();
  EXPECT_THROW(ComputeFullSpectrum(r), std::invalid_argument);
  FullSpectrumOptions o;
  o.orders_per_x = 0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("orders_per_x"), std::string::npos);
  EXPECT_THROW(ComputeFullSpectrum(Record(16, 6, [](double th) { return std::polar(1.0, th); }), o),
               std::invalid_argument);
}

}  // namespace
}  // namespace rubid
