#include "rubid/measurements/shaft_angle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "rubid/fit/fit_data.h"
#include "rubid/fit/forward.h"  // SmoothMarks: the local quadratic it replaces, for comparison
#include "rubid/model/model.h"

namespace rubid {
namespace {

constexpr double kFs = 4096.0;  // TTL keyphasor sampled with the probes
constexpr double kDt = 1.0 / kFs;

// A piece of a speed profile: the speed goes linearly from rpm0 to rpm1 in duration_s.
struct Segment {
  double duration_s, rpm0, rpm1;
};

// Exact times of theta = 2 pi n (n = 0, 1, ...) for a piecewise-linear speed profile starting at
// t0, and the (fractional) revolution numbers where one segment ends and the next begins.
std::vector<double> ExactMarks(const std::vector<Segment>& profile, double t0,
                               std::vector<double>* boundaries_rev) {
  std::vector<double> marks;
  double t_start = t0, rev_start = 0.0;
  long n = 0;
  for (const Segment& s : profile) {
    const double r0 = s.rpm0 / 60.0, a = (s.rpm1 - s.rpm0) / 60.0 / s.duration_s;  // rev/s, rev/s^2
    const double revs = r0 * s.duration_s + 0.5 * a * s.duration_s * s.duration_s;
    for (; n <= rev_start + revs; ++n) {
      const double d = n - rev_start;  // revolutions into the segment: r0 tau + a tau^2 / 2 = d
      marks.push_back(t_start + 2.0 * d / (r0 + std::sqrt(r0 * r0 + 2.0 * a * d)));
    }
    t_start += s.duration_s;
    rev_start += revs;
    if (boundaries_rev) boundaries_rev->push_back(rev_start);
  }
  if (boundaries_rev) boundaries_rev->pop_back();  // the record's end is no break
  return marks;
}

// A TTL edge at t seen through samples at (i + phase) / kFs: the detector's half-level crossing
// between the last low and the first high sample is their midpoint.
std::vector<double> Quantise(const std::vector<double>& t, double phase) {
  std::vector<double> q(t.size());
  for (size_t i = 0; i < t.size(); ++i)
    q[i] = (std::floor(t[i] * kFs - phase) + 0.5 + phase) / kFs;
  return q;
}

// Drops the given marks as a missing pulse does: the keyphasor splits the long revolution into
// equal parts (interpolated marks, not detected).
std::vector<std::uint8_t> DropPulses(const std::vector<int>& missing, std::vector<double>* marks) {
  std::vector<std::uint8_t> detected(marks->size(), 1);
  for (int j : missing) detected[j] = 0;
  for (size_t j = 0; j < marks->size(); ++j) {
    if (detected[j]) continue;
    size_t a = j, b = j;
    while (!detected[a]) --a;
    while (!detected[b]) ++b;
    (*marks)[j] = (*marks)[a] + ((*marks)[b] - (*marks)[a]) * double(j - a) / double(b - a);
  }
  return detected;
}

double RmsDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s / a.size());
}

double MaxDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

// Largest error of the per-revolution speed 60 / (t[n+1] - t[n]), rpm.
double MaxRpmError(const std::vector<double>& est, const std::vector<double>& exact) {
  double m = 0.0;
  for (size_t n = 0; n + 1 < est.size(); ++n)
    m = std::max(m, std::fabs(60.0 / (est[n + 1] - est[n]) - 60.0 / (exact[n + 1] - exact[n])));
  return m;
}

struct Outcome {
  double raw_rms, quadratic_rms, spline_rms, max_rpm_error;
};

// The quantised record with missing pulses through the estimator; the errors against the exact
// marks, printed for the record (docs/measurement-format.md quotes them).
Outcome Check(const char* what, const std::vector<Segment>& profile,
              const std::vector<int>& missing) {
  std::vector<double> boundaries;
  const std::vector<double> exact = ExactMarks(profile, 0.123, &boundaries);
  std::vector<double> marks = Quantise(exact, 0.37);
  Outcome o;
  o.raw_rms = RmsDiff(marks, exact);
  const std::vector<std::uint8_t> detected = DropPulses(missing, &marks);
  o.quadratic_rms = RmsDiff(SmoothMarks(marks, 9), exact);
  ShaftAngleOptions opt;
  opt.sample_interval_s = kDt;
  ShaftAngle est;
  std::string error;
  EXPECT_TRUE(EstimateShaftAngle(marks, detected, opt, &est, &error)) << error;
  o.spline_rms = RmsDiff(est.start_s, exact);
  o.max_rpm_error = MaxRpmError(est.start_s, exact);
  std::printf("%s: %zu marks, raw jitter %.1f us rms, local quadratic (9) %.1f us, spline %.2f us "
              "(max %.1f us), max speed error %.3f rpm, residual rms %.1f us (expected %.1f), "
              "breaks", what, exact.size(), o.raw_rms * 1e6, o.quadratic_rms * 1e6,
              o.spline_rms * 1e6, MaxDiff(est.start_s, exact) * 1e6, o.max_rpm_error,
              est.residual_rms_s * 1e6, est.expected_rms_s * 1e6);
  for (double b : est.breaks_rev) std::printf(" %.2f", b);
  std::printf(" (true");
  for (double b : boundaries) std::printf(" %.2f", b);
  std::printf(")\n");
  // Every true break found within two revolutions, and nothing else.
  EXPECT_EQ(est.breaks_rev.size(), boundaries.size());
  for (size_t i = 0; i < boundaries.size() && i < est.breaks_rev.size(); ++i)
    EXPECT_NEAR(est.breaks_rev[i], boundaries[i], 2.0);
  // The reported residual rms is the quantisation's: the fit neither follows the jitter nor
  // leaves a misfit.
  EXPECT_NEAR(est.residual_rms_s, kDt / std::sqrt(12.0), 0.05 * kDt / std::sqrt(12.0));
  EXPECT_EQ(est.detected, detected);
  return o;
}

TEST(ShaftAngle, RunUpFromADwellRecoversMarksFarBelowTheJitter) {
  const Outcome o = Check("run-up", {{4.0, 1100, 1100}, {50.0, 1100, 2100}, {3.0, 2100, 2100}},
                          {500, 1200, 1201});
  EXPECT_NEAR(o.raw_rms, kDt / std::sqrt(12.0), 0.05 * kDt / std::sqrt(12.0));
  EXPECT_LT(o.spline_rms, 10e-6);
  EXPECT_LT(o.spline_rms, 0.5 * o.quadratic_rms);
  EXPECT_LT(o.max_rpm_error, 0.5);
}

TEST(ShaftAngle, RunDownRecoversMarksFarBelowTheJitter) {
  const Outcome o = Check("run-down", {{3.0, 2100, 2100}, {40.0, 2100, 1100}, {4.0, 1100, 1100}},
                          {300, 900});
  EXPECT_LT(o.spline_rms, 10e-6);
  EXPECT_LT(o.spline_rms, 0.5 * o.quadratic_rms);
  EXPECT_LT(o.max_rpm_error, 0.5);
}

TEST(ShaftAngle, NoiseFreeMarksAreReproduced) {
  std::vector<double> boundaries;
  const std::vector<double> exact =
      ExactMarks({{4.0, 1100, 1100}, {50.0, 1100, 2100}, {3.0, 2100, 2100}}, 0.123, &boundaries);
  ShaftAngle est;
  std::string error;
  ASSERT_TRUE(EstimateShaftAngle(exact, {}, ShaftAngleOptions(), &est, &error)) << error;
  std::printf("noise-free: max error %.3g s, breaks", MaxDiff(est.start_s, exact));
  for (double b : est.breaks_rev) std::printf(" %.4f", b);
  std::printf("\n");
  EXPECT_LT(MaxDiff(est.start_s, exact), 2e-9);
  ASSERT_EQ(est.breaks_rev.size(), boundaries.size());
  for (size_t i = 0; i < boundaries.size(); ++i) EXPECT_NEAR(est.breaks_rev[i], boundaries[i], 0.05);
}

TEST(ShaftAngle, ConstantSpeedIsRecoveredWithItsPhase) {
  const double rpm = 1100.0, period = 60.0 / rpm;
  const std::vector<double> exact = ExactMarks({{20.0, rpm, rpm}}, 0.0317, nullptr);
  const std::vector<double> marks = Quantise(exact, 0.81);
  ShaftAngleOptions opt;
  opt.sample_interval_s = kDt;
  ShaftAngle est;
  std::string error;
  ASSERT_TRUE(EstimateShaftAngle(marks, {}, opt, &est, &error)) << error;
  EXPECT_TRUE(est.breaks_rev.empty());
  // Speed from the first to the last estimated mark, and the phase of the first mark (deg).
  const double n = static_cast<double>(exact.size() - 1);
  EXPECT_NEAR(60.0 * n / (est.start_s.back() - est.start_s.front()), rpm, 0.01);
  EXPECT_NEAR(360.0 * (est.start_s.front() - exact.front()) / period, 0.0, 0.1);
  // Every mark within a fraction of the jitter (a straight line through 367 marks: ~6 us).
  EXPECT_LT(RmsDiff(est.start_s, exact), 0.2 * kDt / std::sqrt(12.0));
  EXPECT_NEAR(est.residual_rms_s, kDt / std::sqrt(12.0), 0.05 * kDt / std::sqrt(12.0));
}

TEST(ShaftAngle, DetectedMarksFindTheSplitOfAMissingPulse) {
  std::vector<double> marks = ExactMarks({{2.0, 1200, 1300}}, 0.0, nullptr);
  const std::vector<std::uint8_t> truth = DropPulses({10, 20, 21}, &marks);
  std::vector<std::uint8_t> used(marks.size() - 1, 1);
  for (int r : {9, 10, 19, 20, 21}) used[r] = 0;
  used[30] = used[31] = 0;  // a glitch-excluded pair: its mark is real
  EXPECT_EQ(DetectedMarks(marks, used), truth);
}

TEST(ShaftAngle, RefusesTooFewOrDisorderedMarks) {
  ShaftAngle est;
  std::string error;
  EXPECT_FALSE(EstimateShaftAngle({0.0, 0.05, 0.1, 0.15}, {}, ShaftAngleOptions(), &est, &error));
  EXPECT_NE(error.find("at least 5"), std::string::npos) << error;
  EXPECT_FALSE(EstimateShaftAngle({0.0, 0.05, 0.1, 0.09, 0.2, 0.25}, {}, ShaftAngleOptions(),
                                  &est, &error));
  EXPECT_NE(error.find("do not increase (mark 3)"), std::string::npos) << error;
  ShaftAngleOptions bad;
  bad.knot_spacing_revs = 0.5;
  EXPECT_FALSE(bad.IsValid(&error));
}

// The fit's replay at the true parameters on a record whose marks a 4096 Hz TTL keyphasor
// quantised: on the estimated marks the features stay as close to the replay on the exact marks
// as the mark error allows, far closer than on the local quadratic (the former default).
TEST(ShaftAngle, ReplayOnEstimatedMarksMatchesTheExactMarks) {
  Model truth;  // Table 1 of the paper: rubs through the critical speed (~1600 rpm)
  FitSweep exact;
  exact.name = "ttl";
  exact.clearance_m = truth.d;
  exact.samples_per_rev = 32;
  exact.bin_rpm = 20;
  exact.rev_start_s = ExactMarks({{4.0, 1300, 1300}, {25.0, 1300, 1800}}, 0.0, nullptr);
  BinningOptions b;
  b.bin_rpm = exact.bin_rpm;
  exact.bins = BinLikeReduction(exact.rev_start_s, {}, b);
  exact.measured.resize(exact.bins.size());
  ForwardOptions f;
  f.settle_revs = 30;
  auto replay = [&](const std::vector<double>& marks, MarkSource source) {
    FitSweep s = exact;
    s.rev_start_s = marks;
    ForwardOptions o = f;
    o.marks = source;
    ForwardResult r;
    const SimulationStatus st = SimulateSweep(truth, s, o, &r);
    EXPECT_TRUE(st.ok) << st.message;
    return r.features;
  };
  const std::vector<Features> ref = replay(exact.rev_start_s, MarkSource::kDetected);
  const std::vector<double> quantised = Quantise(exact.rev_start_s, 0.37);
  ShaftAngleOptions opt;
  opt.sample_interval_s = kDt;
  ShaftAngle est;
  std::string error;
  ASSERT_TRUE(EstimateShaftAngle(quantised, {}, opt, &est, &error)) << error;
  auto pp_error = [&](const std::vector<Features>& got, double* worst) {
    double s = 0.0;
    *worst = 0.0;
    for (size_t i = 0; i < ref.size(); ++i) {
      for (double d : {got[i].pp_x - ref[i].pp_x, got[i].pp_y - ref[i].pp_y}) {
        s += d * d;
        *worst = std::max(*worst, std::fabs(d));
      }
    }
    return std::sqrt(s / (2.0 * ref.size()));
  };
  double worst_lq = 0.0, worst_spline = 0.0, worst_raw = 0.0;
  const double raw = pp_error(replay(quantised, MarkSource::kDetected), &worst_raw);
  const double lq = pp_error(replay(quantised, MarkSource::kLocalQuadratic), &worst_lq);
  const double spline = pp_error(replay(est.start_s, MarkSource::kSpline), &worst_spline);
  std::printf("replay at the truth, %zu bins, pk-pk error against the exact marks: detected %.3f um "
              "rms (%.2f worst), local quadratic (9) %.3f um rms (%.2f worst), spline %.3f um rms "
              "(%.2f worst)\n", ref.size(), raw * 1e6, worst_raw * 1e6, lq * 1e6, worst_lq * 1e6,
              spline * 1e6, worst_spline * 1e6);
  // A bin near a bifurcation of the rub answers even the spline's few us with a few um (the
  // worst bin); over the sweep the error is well below the local quadratic's.
  EXPECT_LT(spline, 0.75 * lq);
  EXPECT_LT(lq, raw);
}

}  // namespace
}  // namespace rubid
