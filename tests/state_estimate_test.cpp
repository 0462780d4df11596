// The state estimator against the simulator's own state: a rotor started from rest at 2100 rpm
// (d = 0.1 mm: it rubs), probes sampled at 4096 Hz with 0.5 um noise.
#include "rubid/measurements/state_estimate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "raw_record_support.h"

namespace rubid {
namespace {

test::RecordSpec RubbingStart() {
  test::RecordSpec spec;
  spec.model.d = 1e-4;
  spec.duration_s = 1.5;  // about 50 revolutions: the start-up transient, then rubbing
  spec.lead_revs = 1.0;
  return spec;
}

struct Errors {
  double position_rms_m = 0, velocity_rms_m = 0;  // velocity error over omega (m)
  double sigma_position_m = 0, sigma_velocity_m = 0;  // mean predicted
  int n = 0;
};

// Estimate at every mark of the record but the first (a centred window needs samples before it).
Errors Measure(const test::TrueRecord& rec, const test::RecordSpec& spec,
               const StateEstimateOptions& o) {
  Errors e;
  const std::vector<double>& marks = rec.sweep.rev_start_s;
  for (size_t n = 1; n + 1 < marks.size(); ++n) {
    StateEstimate s;
    std::string why;
    const double period = marks[n + 1] - marks[n];
    EXPECT_TRUE(EstimateState(rec.raw, marks[n], period, spec.probe_angle_x_deg,
                              spec.probe_angle_y_deg, spec.noise_m, o, &s, &why))
        << why;
    const State& t = rec.at_mark[n];
    const double w = 2 * kPi / period;
    e.position_rms_m += std::pow(s.x_m - t.x, 2) + std::pow(s.y_m - t.y, 2);
    e.velocity_rms_m += (std::pow(s.vx_m_per_s - t.vx, 2) + std::pow(s.vy_m_per_s - t.vy, 2)) / (w * w);
    e.sigma_position_m += s.sigma_position_m;
    e.sigma_velocity_m += s.sigma_velocity_m_per_s / w;
    ++e.n;
  }
  e.position_rms_m = std::sqrt(e.position_rms_m / (2 * e.n));
  e.velocity_rms_m = std::sqrt(e.velocity_rms_m / (2 * e.n));
  e.sigma_position_m /= e.n;
  e.sigma_velocity_m /= e.n;
  return e;
}

// Both probe layouts: the contact frame's own (0, 90 deg) and the rig's usual -45/+45 deg.
TEST(StateEstimate, RecoversTheSimulatedStateFromNoisySamples) {
  for (double px : {0.0, -45.0}) {
    test::RecordSpec spec = RubbingStart();
    spec.probe_angle_x_deg = px;
    spec.probe_angle_y_deg = px + 90;
    const test::TrueRecord rec = test::SimulateRecord(spec);
    ASSERT_GT(rec.max_y_m, spec.model.d);  // it rubs: contact kinks inside some windows
    const Errors e = Measure(rec, spec, StateEstimateOptions{});
    std::printf("probes %g/%g deg, %d marks: position error %.3f um rms (predicted %.3f), "
                "velocity error / omega %.3f um rms (predicted %.3f)\n",
                px, px + 90, e.n, e.position_rms_m * 1e6, e.sigma_position_m * 1e6,
                e.velocity_rms_m * 1e6, e.sigma_velocity_m * 1e6);
    EXPECT_GT(e.n, 40);
    EXPECT_LT(e.position_rms_m, 0.3e-6);
    EXPECT_LT(e.velocity_rms_m, 0.8e-6);
    // The predicted errors are the noise's: within a factor 2 of the errors made.
    EXPECT_LT(e.position_rms_m, 2 * e.sigma_position_m);
    EXPECT_GT(e.position_rms_m, 0.5 * e.sigma_position_m);
    EXPECT_LT(e.velocity_rms_m, 2 * e.sigma_velocity_m);
    EXPECT_GT(e.velocity_rms_m, 0.5 * e.sigma_velocity_m);
  }
}

// Without noise what is left is the cubic's truncation error: small against the noise's.
TEST(StateEstimate, TruncationErrorIsSmallAgainstTheNoise) {
  test::RecordSpec spec = RubbingStart();
  spec.noise_m = 0.0;
  const test::TrueRecord rec = test::SimulateRecord(spec);
  const Errors e = Measure(rec, spec, StateEstimateOptions{});
  std::printf("noise-free: position error %.4f um rms, velocity error / omega %.4f um rms\n",
              e.position_rms_m * 1e6, e.velocity_rms_m * 1e6);
  EXPECT_LT(e.position_rms_m, 0.1e-6);
  EXPECT_LT(e.velocity_rms_m, 0.2e-6);
}

// At the record's very first sample the window lies after the instant: less precise, still good.
TEST(StateEstimate, WindowAfterTheInstantAtTheRecordStart) {
  test::RecordSpec spec = RubbingStart();
  spec.lead_revs = 0.0;
  const test::TrueRecord rec = test::SimulateRecord(spec);
  const std::vector<double>& marks = rec.sweep.rev_start_s;
  StateEstimate s;
  std::string why;
  ASSERT_TRUE(EstimateState(rec.raw, marks[0], marks[1] - marks[0], 0, 90, spec.noise_m,
                            StateEstimateOptions{}, &s, &why)) << why;
  EXPECT_NE(s.side, kWindowCentred);
  const double w = 2 * kPi / (marks[1] - marks[0]);
  std::printf("one-sided at rest: position %.3f %.3f um (sigma %.3f), velocity / omega %.3f %.3f um"
              " (sigma %.3f)\n", s.x_m * 1e6, s.y_m * 1e6, s.sigma_position_m * 1e6,
              s.vx_m_per_s / w * 1e6, s.vy_m_per_s / w * 1e6, s.sigma_velocity_m_per_s / w * 1e6);
  for (double v : {s.x_m, s.y_m}) EXPECT_LT(std::abs(v), 4 * s.sigma_position_m);
  for (double v : {s.vx_m_per_s, s.vy_m_per_s}) EXPECT_LT(std::abs(v), 4 * s.sigma_velocity_m_per_s);
  EXPECT_LT(s.sigma_position_m, 1e-6);
  EXPECT_LT(s.sigma_velocity_m_per_s / w, 3e-6);
}

TEST(StateEstimate, RefusesAWindowTheRecordDoesNotCover) {
  test::RecordSpec spec = RubbingStart();
  spec.duration_s = 0.2;
  const test::TrueRecord rec = test::SimulateRecord(spec);
  StateEstimate s;
  std::string why;
  EXPECT_FALSE(EstimateState(rec.raw, rec.raw.time_s.back() - 1e-4, 0.0286, 0, 90, 0,
                             StateEstimateOptions{}, &s, &why));
  EXPECT_NE(why.find("do not cover"), std::string::npos) << why;
  EXPECT_NE(why.find("state at t = "), std::string::npos) << why;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

// A contact near the mark bends the centred cubic, and its misfit biases the state there (a
// velocity error of up to half the orbit's velocity on calibration task 10's rubbing bins).
// Against the simulator's own state at the marks of rubbing records (every revolution near the
// critical speed; the unbalance angle moves the contact about the mark): where a contact falls in
// the centred window, the estimate read from the half window that fits is closer to the truth;
// where none falls within a quarter revolution, the estimate is no worse.
TEST(StateEstimate, ContactInTheWindowIsReadFromTheSmoothSide) {
  const StateEstimateOptions centred_only;
  std::vector<double> kinked_new, kinked_old, clean_new, clean_old;
  int one_sided = 0, identical = 0;
  for (int beta_deg = 0; beta_deg < 360; beta_deg += 45) {
    test::RecordSpec spec = RubbingStart();
    spec.rpm0 = 1600.0;
    spec.duration_s = 1.0;
    spec.model.beta = beta_deg * kPi / 180.0;
    spec.start = LinearSteadyState(spec.model, RpmToRadPerSec(spec.rpm0), 0.0);
    spec.probe_angle_x_deg = -45;
    spec.probe_angle_y_deg = 45;
    StateEstimateOptions aware;
    aware.stop_y_m = spec.model.d;
    const test::TrueRecord rec = test::SimulateRecord(spec);
    const std::vector<double>& marks = rec.sweep.rev_start_s;
    for (size_t n = 1; n + 1 < marks.size(); ++n) {
      const double period = marks[n + 1] - marks[n];
      const double w = 2 * kPi / period, h = 0.125 * period;
      StateEstimate a, b;
      std::string why;
      ASSERT_TRUE(EstimateState(rec.raw, marks[n], period, -45, 45, spec.noise_m, aware, &a,
                                &why)) << why;
      ASSERT_TRUE(EstimateState(rec.raw, marks[n], period, -45, 45, spec.noise_m, centred_only,
                                &b, &why)) << why;
      const State& t = rec.at_mark[n];
      auto verr = [&](const StateEstimate& s) {  // velocity error over omega, m
        return std::hypot(s.vx_m_per_s - t.vx, s.vy_m_per_s - t.vy) / w;
      };
      if (test::CountIn(rec.contact_entries_s, marks[n] - 2 * h, marks[n] + 2 * h) == 0) {
        clean_new.push_back(verr(a));
        clean_old.push_back(verr(b));
        identical += a.vx_m_per_s == b.vx_m_per_s && a.y_m == b.y_m;
      } else if (test::CountIn(rec.contact_entries_s, marks[n] - h, marks[n] + h) > 0) {
        one_sided += a.side != kWindowCentred;
        kinked_new.push_back(verr(a));
        kinked_old.push_back(verr(b));
      }
    }
  }
  const int kinked = static_cast<int>(kinked_new.size());
  std::printf("%d marks with a contact in the centred window (%d read one-sided): velocity / omega "
              "error median %.2f um, centred only %.2f um; %zu contact-free marks: %.3f um, %.3f "
              "um (%d the same)\n", kinked, one_sided, Median(kinked_new) * 1e6, Median(kinked_old) * 1e6,
              clean_new.size(), Median(clean_new) * 1e6, Median(clean_old) * 1e6, identical);
  ASSERT_GE(kinked, 20);
  ASSERT_GE(clean_new.size(), 20u);
  EXPECT_GE(one_sided, kinked / 2);
  EXPECT_LT(Median(kinked_new), 0.3 * Median(kinked_old));
  EXPECT_GE(identical, 0.9 * clean_new.size()) << "the centred window, bit for bit";
  EXPECT_LT(Median(clean_new), 1.1 * Median(clean_old) + 0.05e-6);
}

// A record that starts settled (the free branch at 2100 rpm, raw samples from the first mark on):
// the folded estimate is accepted and beats the local one at the record's first sample; a record
// in its start-up transient is refused as not periodic.
TEST(StateEstimate, PeriodicStartIsFoldedOverTheFirstRevolutions) {
  test::RecordSpec spec = RubbingStart();
  spec.start = LinearSteadyState(spec.model, RpmToRadPerSec(spec.rpm0), 0.0);
  spec.lead_revs = 0.0;
  spec.probe_angle_x_deg = -45;
  spec.probe_angle_y_deg = 45;
  double periodic_v = 0, local_v = 0, periodic_x = 0, local_x = 0;
  const int seeds = 8;
  for (int seed = 1; seed <= seeds; ++seed) {
    spec.seed = seed;
    const test::TrueRecord rec = test::SimulateRecord(spec);
    ASSERT_TRUE(rec.contact_entries_s.empty());
    const std::vector<double>& marks = rec.sweep.rev_start_s;
    const double w = 2 * kPi / (marks[1] - marks[0]);
    StateEstimate p, l;
    std::string why;
    ASSERT_TRUE(EstimatePeriodicState(rec.raw, marks, -45, 45, spec.noise_m,
                                      PeriodicStateOptions{}, &p, &why)) << why;
    ASSERT_TRUE(EstimateState(rec.raw, marks[0], marks[1] - marks[0], -45, 45, spec.noise_m,
                              StateEstimateOptions{}, &l, &why)) << why;
    const State& t = rec.at_mark[0];
    periodic_x += std::pow(p.x_m - t.x, 2) + std::pow(p.y_m - t.y, 2);
    local_x += std::pow(l.x_m - t.x, 2) + std::pow(l.y_m - t.y, 2);
    periodic_v += (std::pow(p.vx_m_per_s - t.vx, 2) + std::pow(p.vy_m_per_s - t.vy, 2)) / (w * w);
    local_v += (std::pow(l.vx_m_per_s - t.vx, 2) + std::pow(l.vy_m_per_s - t.vy, 2)) / (w * w);
  }
  for (double* v : {&periodic_x, &local_x, &periodic_v, &local_v}) *v = std::sqrt(*v / (2 * seeds));
  std::printf("settled, first sample at the mark, %d seeds: folded position %.3f um rms, velocity / "
              "omega %.3f um; local %.3f um, %.3f um\n", seeds, periodic_x * 1e6, periodic_v * 1e6,
              local_x * 1e6, local_v * 1e6);
  EXPECT_LT(periodic_x, 0.15e-6);
  EXPECT_LT(periodic_v, 0.4e-6);
  EXPECT_LT(periodic_v, 0.5 * local_v);

  const test::RecordSpec rest = RubbingStart();
  const test::TrueRecord transient = test::SimulateRecord(rest);
  StateEstimate p;
  std::string why;
  EXPECT_FALSE(EstimatePeriodicState(transient.raw, transient.sweep.rev_start_s, 0, 90,
                                     rest.noise_m, PeriodicStateOptions{}, &p, &why));
  EXPECT_NE(why.find("not periodic"), std::string::npos) << why;
}

}  // namespace
}  // namespace rubid
