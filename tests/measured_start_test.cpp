// The replay starts where the record starts (start_state = "measured"): records made
// by the simulator from rest at 2100 rpm with d = 0.1 mm (the Table 1 rig, piecewise-linear
// contact Kc = 2000 k, mu = 0.1, e = 36 um) land on the rubbing branch; replayed at the TRUE
// parameters from the state estimated off their raw samples they match, while the linear
// steady state (the old start) follows the free branch and misfits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fit_test_support.h"
#include "raw_record_support.h"
#include "fit/cost.h"
#include "rubid/fit/load.h"
#include "rubid/simulate/sweep.h"

namespace rubid {
namespace {

Model Table1() {
  Model m;  // m 1.25 kg, c 8.5 kg/s, k 35 N/mm, e 36 um, Kc 2000 k, mu 0.1 (model.h defaults)
  m.d = 1e-4;
  return m;
}

test::RecordSpec RunDownFromRest() {
  test::RecordSpec spec;
  spec.model = Table1();
  spec.rpm0 = 2100;
  spec.rate_rpm_per_s = -20;
  spec.duration_s = 3.0;  // 2100 -> 2040 rpm: three 20-rpm bins of ~35 revolutions
  spec.lead_revs = 0.0;   // the record begins at the first mark (the rest start itself)
  spec.seed = 3;
  return spec;
}

struct Replay {
  double weighted_rms = 0;     // fit residuals at the truth: pk-pk x and y, 1X phases
  double max_pp_error_m = 0;   // largest |model - noise-free truth| pk-pk over bins and axes
  double max_pp_error_sigma = 0;  // the same, each over its bin's pk-pk sigma (noise, scatter)
  int last_bin_contacts = 0;   // contact entries during the last bin (> 0: rubbing)
  bool measured = false;       // the replay started from the measured state
};

// The last bin (in time) of a record: [start, end) in record time.
std::pair<double, double> LastBinSpan(const FitSweep& s) {
  const std::vector<int>& last = *std::max_element(
      s.bins.begin(), s.bins.end(), [](auto& a, auto& b) { return a.front() < b.front(); });
  return {s.rev_start_s[last.front()], s.rev_start_s[last.back() + 1]};
}

// The record replayed at the true parameters with the given start.
Replay ReplayAtTruth(const test::TrueRecord& rec, StartState start) {
  FitConfig config = test::TestConfig({"e"}, {"pp_x", "pp_y", "phase_1x_x", "phase_1x_y"});
  config.forward.start = start;
  config.forward.settle_revs = 40;
  config.forward.integrator.record_events = true;
  config.parameters["e"].value = Table1().e;
  std::vector<FreeParameter> free;
  SweepTarget target;
  std::string why;
  EXPECT_TRUE(FreeParameters(config, ContactLaw::kPiecewiseLinear, {rec.sweep}, &free, &why)) << why;
  EXPECT_TRUE(MakeSweepTarget(config, ContactLaw::kPiecewiseLinear, rec.sweep, &target, &why)) << why;
  std::vector<double> x;
  for (const FreeParameter& f : free) x.push_back(f.ToInternal(f.start));
  EXPECT_TRUE(ComputeNoiseBias(&target, free, x.data(), config.forward, config.noise_bias_draws, &why)) << why;
  std::vector<double> r;
  ForwardResult fr;
  EXPECT_TRUE(EvaluateSweep(target, free, x.data(), config.forward, &r, &fr, &why)) << why;
  Replay out;
  out.measured = StartsMeasured(config.forward, rec.sweep);
  double s2 = 0;
  for (double v : r) s2 += v * v;
  out.weighted_rms = std::sqrt(s2 / std::max<size_t>(1, r.size()));
  const double noise_pp = std::sqrt(2.0) * rec.sweep.noise_m;  // sigma "auto" of a pk-pk
  for (size_t b = 0; b < fr.features.size(); ++b) {
    const double ex = std::abs(fr.features[b].pp_x - rec.truth[b].pp_x);
    const double ey = std::abs(fr.features[b].pp_y - rec.truth[b].pp_y);
    out.max_pp_error_m = std::max({out.max_pp_error_m, ex, ey});
    out.max_pp_error_sigma = std::max({out.max_pp_error_sigma,
                                       ex / std::max(noise_pp, rec.sweep.scatter[b].pp_x),
                                       ey / std::max(noise_pp, rec.sweep.scatter[b].pp_y)});
  }
  // Replay time is record time less the (smoothed) first mark; a bin spans whole revolutions.
  const double t0 = SmoothMarks(rec.sweep.rev_start_s, config.forward.smooth_marks_revs).front();
  const auto [a, b] = LastBinSpan(rec.sweep);
  for (const SimulationStats::Event& e : fr.stats.log) {
    if (e.kind == 0 && e.mode_after.contact && e.t >= a - t0 && e.t < b - t0) ++out.last_bin_contacts;
  }
  return out;
}

// The record's initial state as the fit's load estimates it (the replay's smoothed first mark).
void EstimateStart(test::TrueRecord* rec, const test::RecordSpec& spec) {
  std::string why;
  ASSERT_TRUE(EstimateInitialState(rec->raw, spec.probe_angle_x_deg, spec.probe_angle_y_deg,
                                   ForwardOptions{}.smooth_marks_revs, nullptr, &rec->sweep, &why))
      << why;
}

void Report(const char* what, const test::TrueRecord& rec, const Replay& m, const Replay& l) {
  const auto [a, b] = LastBinSpan(rec.sweep);
  std::printf("%s: truth %d contacts in the last bin; measured start: weighted rms %.3f, max pk-pk "
              "error %.3f um (%.3f sigma), %d contacts in the last bin; linear start: weighted rms "
              "%.2f, max pk-pk error %.2f um (%.1f sigma), %d contacts\n",
              what, test::CountIn(rec.contact_entries_s, a, b), m.weighted_rms,
              m.max_pp_error_m * 1e6, m.max_pp_error_sigma, m.last_bin_contacts, l.weighted_rms,
              l.max_pp_error_m * 1e6, l.max_pp_error_sigma, l.last_bin_contacts);
}

// Truth and measured replay rub in the last bin as often (one contact a revolution or so).
void ExpectRubsToTheEnd(const test::TrueRecord& rec, const Replay& m) {
  const auto [a, b] = LastBinSpan(rec.sweep);
  const int truth = test::CountIn(rec.contact_entries_s, a, b);
  EXPECT_GT(truth, 10);
  EXPECT_NEAR(m.last_bin_contacts, truth, 0.05 * truth);
}

TEST(MeasuredStart, RunDownFromRestStaysOnTheRubbingBranch) {
  const test::RecordSpec spec = RunDownFromRest();
  test::TrueRecord rec = test::SimulateRecord(spec);
  EstimateStart(&rec, spec);
  const Replay m = ReplayAtTruth(rec, StartState::kMeasured);
  const Replay l = ReplayAtTruth(rec, StartState::kLinear);
  Report("from rest", rec, m, l);
  EXPECT_TRUE(m.measured);
  EXPECT_FALSE(l.measured);
  // The truth rubs to the end, and the measured replay with it; the linear start never touches.
  ExpectRubsToTheEnd(rec, m);
  EXPECT_EQ(l.last_bin_contacts, 0);
  EXPECT_LT(m.weighted_rms, 1.5);
  EXPECT_LT(m.max_pp_error_sigma, 0.5);  // seeds 1-10: 0.08-0.30
  EXPECT_GT(l.weighted_rms, 10.0);
}

TEST(MeasuredStart, RecordBeginningMidTransientIsReplayedFaithfully) {
  // The operator pressed the button 12 revolutions after the rest start, in the transient.
  test::RecordSpec spec = RunDownFromRest();
  spec.first_rev = 12;
  spec.lead_revs = 0.5;  // raw samples before the first mark: a centred window
  spec.probe_angle_x_deg = -45;
  spec.probe_angle_y_deg = 45;
  spec.seed = 4;
  test::TrueRecord rec = test::SimulateRecord(spec);
  EstimateStart(&rec, spec);
  const Replay m = ReplayAtTruth(rec, StartState::kMeasured);
  const Replay l = ReplayAtTruth(rec, StartState::kLinear);
  Report("mid-transient", rec, m, l);
  ExpectRubsToTheEnd(rec, m);
  EXPECT_LT(m.weighted_rms, 1.5);
  EXPECT_LT(m.max_pp_error_sigma, 0.5);
  EXPECT_GT(l.weighted_rms, 10.0);
}

TEST(MeasuredStart, RecordOnTheFreeBranchStaysThere) {
  // Settled on the free branch at 2100 rpm (the linear orbit, 85 um, clears the 100 um stop).
  test::RecordSpec spec = RunDownFromRest();
  spec.start = LinearSteadyState(spec.model, RpmToRadPerSec(spec.rpm0), 0.0);
  spec.first_rev = 3;
  spec.lead_revs = 0.5;
  spec.seed = 5;
  test::TrueRecord rec = test::SimulateRecord(spec);
  EstimateStart(&rec, spec);
  const Replay m = ReplayAtTruth(rec, StartState::kMeasured);
  const Replay l = ReplayAtTruth(rec, StartState::kLinear);
  Report("free branch", rec, m, l);
  EXPECT_TRUE(rec.contact_entries_s.empty());
  EXPECT_TRUE(m.measured);
  EXPECT_EQ(m.last_bin_contacts, 0);
  EXPECT_LT(m.weighted_rms, 1.5);
  EXPECT_LT(m.max_pp_error_sigma, 0.5);
}

TEST(MeasuredStart, SweepWithoutOneFallsBackToTheLinearStart) {
  // No raw channels (a simulated store): kMeasured replays exactly as kLinear does.
  const test::TrueRecord rec = test::SimulateRecord(RunDownFromRest());
  ASSERT_FALSE(rec.sweep.initial_state.has_value());
  ForwardOptions measured = test::TestForward(), linear = test::TestForward();
  measured.start = StartState::kMeasured;
  linear.start = StartState::kLinear;
  EXPECT_FALSE(StartsMeasured(measured, rec.sweep));
  ForwardResult a, b;
  ASSERT_TRUE(SimulateSweep(Table1(), rec.sweep, measured, &a).ok);
  ASSERT_TRUE(SimulateSweep(Table1(), rec.sweep, linear, &b).ok);
  ASSERT_EQ(a.features.size(), b.features.size());
  for (size_t i = 0; i < a.features.size(); ++i) {
    EXPECT_EQ(a.features[i].pp_y, b.features[i].pp_y);
  }
}

// A measured state past a rebound stop (noise, or a fitted d below the set clearance) starts on
// the stop: the replay runs and the shaft never goes beyond it.
TEST(MeasuredStart, ReboundStartPastTheStopStartsOnIt) {
  test::TrueRecord rec = test::SimulateRecord(RunDownFromRest());
  InitialState past;
  past.y_m = Table1().d + 5e-6;
  past.vy_m_per_s = 0.01;
  rec.sweep.initial_state = past;
  Model rebound = Table1();
  rebound.law = ContactLaw::kRebound;
  ForwardOptions o = test::TestForward();
  o.start = StartState::kMeasured;
  o.orbit_revs = 1 << 30;
  ForwardResult fr;
  const SimulationStatus st = SimulateSweep(rebound, rec.sweep, o, &fr);
  ASSERT_TRUE(st.ok) << st.message;
  double max_y = 0;
  for (const SynchronousRecord& r : fr.orbits)
    for (double y : r.y) max_y = std::max(max_y, y);
  EXPECT_LE(max_y, rebound.d + 1e-9);
  EXPECT_GT(fr.stats.impacts, 0);
}

// The bundled (SYNTHETIC) stores were made from the linear steady state settled 200 revolutions
// at the first speed (measurements/README.md): the state the load estimates from their raw
// channels is that settled state, within its standard errors (1 um noise, 2560 Hz).
TEST(MeasuredStart, BundledRecordsStartWhereTheirSynthesisSettled) {
  FitConfig config;
  std::string why;
  ASSERT_TRUE(LoadFitConfig(std::string(RUBID_SOURCE_DIR) + "/fits/rk4.toml", &config, &why)) << why;
  config.orbit_revs = 0;
  std::vector<FitSweep> fitted, heldout;
  ASSERT_TRUE(LoadFitData(config, &fitted, &heldout, &why)) << why;
  ASSERT_EQ(fitted.size(), 4u);
  for (const FitSweep& s : fitted) {
    ASSERT_TRUE(s.initial_state.has_value()) << s.name << ": " << s.initial_state_note;
    const InitialState& m = *s.initial_state;
    Model truth;  // Kc 2000 k, mu 0.1, e 36 um (defaults), beta 30 deg, db 20 um
    truth.beta = 30.0 * kPi / 180.0;
    truth.db = 20e-6;
    truth.d = s.clearance_m;
    const std::vector<double> marks = SmoothMarks(s.rev_start_s, config.forward.smooth_marks_revs);
    const double rpm0 = 60.0 / (marks[1] - marks[0]);
    Phase settled;
    ASSERT_TRUE(Settle(truth, rpm0, StartState::kLinear, 200, IntegratorOptions{}, &settled).ok);
    const State& t = settled.s;
    const double w = RpmToRadPerSec(rpm0);
    std::printf("%s at %.1f rpm: measured - settled: x %.2f y %.2f um, vx/w %.2f vy/w %.2f um "
                "(sigma %.2f, %.2f um)\n", s.name.c_str(), rpm0, (m.x_m - t.x) * 1e6,
                (m.y_m - t.y) * 1e6, (m.vx_m_per_s - t.vx) / w * 1e6, (m.vy_m_per_s - t.vy) / w * 1e6,
                m.sigma_position_m * 1e6, m.sigma_velocity_m_per_s / w * 1e6);
    EXPECT_LT(std::abs(m.x_m - t.x), 4 * m.sigma_position_m) << s.name;
    EXPECT_LT(std::abs(m.y_m - t.y), 4 * m.sigma_position_m) << s.name;
    EXPECT_LT(std::abs(m.vx_m_per_s - t.vx), 4 * m.sigma_velocity_m_per_s) << s.name;
    EXPECT_LT(std::abs(m.vy_m_per_s - t.vy), 4 * m.sigma_velocity_m_per_s) << s.name;
  }
}

}  // namespace
}  // namespace rubid
