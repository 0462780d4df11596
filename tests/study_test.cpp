// Studies: the task list a study file generates, the exact text of a result, the sweep task
// against the linear Jeffcott response, and the threads engine's files, failures and checkpoint.
#include "rubid/study/run.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "cli_test_support.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

Study Parse(const std::string& text) {
  Study s;
  std::string why;
  EXPECT_TRUE(ParseStudy(text, "s.toml", ".", &s, &why)) << why;
  return s;
}

std::string Refusal(const std::string& text) {
  Study s;
  std::string why;
  EXPECT_FALSE(ParseStudy(text, "s.toml", ".", &s, &why));
  return why;
}

const char* kSpeeds = R"(
[speeds]
from_rpm = 1000
to_rpm = 1200
step_rpm = 100
direction = "up"
settle_revs = 20
measure_revs = 12
samples_per_rev = 32
)";

double Number(const TaskResult& r, const std::string& name) {
  for (const auto& [n, v] : r.numbers) {
    if (n == name) return v;
  }
  ADD_FAILURE() << "no column " << name;
  return std::nan("");
}

std::string String(const TaskResult& r, const std::string& name) {
  for (const auto& [n, v] : r.strings) {
    if (n == name) return v;
  }
  ADD_FAILURE() << "no column " << name;
  return "";
}

TEST(Study, GridGeneratesTasksRowMajorWithUnits) {
  const Study s = Parse(std::string("kind = \"sweep\"\nset = [\"k=40000\"]\n") + kSpeeds + R"(
[[grid]]
name = "Kc"
values = ["500k", "1000k", "2000k"]
[[grid]]
name = "e"
values = ["20um", 4e-5]
)");
  ASSERT_EQ(s.tasks.size(), 6u);
  // The first axis varies slowest; "500k" is 500 x the k set beside it.
  EXPECT_EQ(s.tasks[1].label, "Kc=500k e=4.0000000000000003e-05");
  EXPECT_DOUBLE_EQ(s.tasks[0].set[0].second, 500 * 40000.0);
  EXPECT_DOUBLE_EQ(s.tasks[0].set[1].second, 20e-6);
  EXPECT_DOUBLE_EQ(s.tasks[5].set[0].second, 2000 * 40000.0);
  EXPECT_DOUBLE_EQ(s.tasks[5].set[1].second, 40e-6);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(s.tasks[i].index, i);
  EXPECT_EQ(s.speeds.Up(), (std::vector<double>{1000, 1100, 1200}));
}

// Sobol's first point is the centre of the unit cube, then the quarter points.
TEST(Study, SobolDesignFillsTheRanges) {
  const Study s = Parse(std::string("kind = \"sweep\"\n") + kSpeeds + R"(
[sobol]
points = 16
[[sobol.range]]
name = "mu"
lower = 0.0
upper = 0.4
[[sobol.range]]
name = "Kc"
lower = "100k"
upper = "10000k"
log = true
)");
  ASSERT_EQ(s.tasks.size(), 16u);
  const double k = Model{}.k;
  EXPECT_DOUBLE_EQ(s.tasks[0].set[0].second, 0.2);
  EXPECT_NEAR(s.tasks[0].set[1].second, 1000 * k, 1e-6 * k);  // geometric midpoint
  for (const auto& t : s.tasks) {
    EXPECT_GE(t.set[0].second, 0.0);
    EXPECT_LE(t.set[0].second, 0.4);
    EXPECT_GE(t.set[1].second, 100 * k * (1 - 1e-12));
    EXPECT_LE(t.set[1].second, 10000 * k * (1 + 1e-12));
  }
  // A (0, 2)-sequence: every quarter of mu's range holds 4 of the first 16 points.
  int quarter[4] = {0, 0, 0, 0};
  for (const auto& t : s.tasks) ++quarter[std::min(3, static_cast<int>(t.set[0].second / 0.1))];
  for (int q : quarter) EXPECT_EQ(q, 4);
}

TEST(Study, BadSettingsNameTheFileLineAndKey) {
  EXPECT_NE(Refusal("kind = \"map\"\n").find("s.toml:1: kind"), std::string::npos);
  EXPECT_NE(Refusal(std::string("kind = \"sweep\"\n") + kSpeeds + "[[grid]]\nname = \"Kc\"\nvalues = [\"5mm\"]\n")
                .find("grid.values"), std::string::npos);
  EXPECT_NE(Refusal("kind = \"sweep\"\n[speeds]\nstep_rpm = -1\n").find("step_rpm"), std::string::npos);
  EXPECT_NE(Refusal("kind = \"sweep\"\nset = [\"mu=0.1\"]\n[[grid]]\nname = \"mu\"\nvalues = [0.2]\n")
                .find("both set"), std::string::npos);
  EXPECT_NE(Refusal("kind = \"sweep\"\nbogus = 1\n").find("bogus"), std::string::npos);
  EXPECT_NE(Refusal("kind = \"fit\"\ndata = \"/nonexistent/*.h5\"\n").find("no stores"), std::string::npos);
}

TEST(Study, TaskListHashFollowsTheTasksNotTheComments) {
  const std::string base = std::string("kind = \"sweep\"\n") + kSpeeds + "[[grid]]\nname = \"mu\"\nvalues = [0.1, 0.2]\n";
  const std::uint64_t h = Parse(base).hash;
  EXPECT_EQ(Parse("# a comment\n" + base).hash, h);
  EXPECT_NE(Parse(base + "[[grid]]\nname = \"e\"\nvalues = [\"20um\"]\n").hash, h);
  std::string other = base;
  other.replace(other.find("0.2]"), 3, "0.3");
  EXPECT_NE(Parse(other).hash, h);
}

// The DAQ's imperfections in [synth]: parsed with their units, in the task list's hash only when
// given (older studies keep theirs), refused with the key named when malformed.
TEST(Study, SynthImperfectionsParseAndEnterTheHash) {
  const std::string head = "kind = \"synthetic-fit\"\nlaw = \"piecewise\"\nset = [\"d=0.1mm\"]\nseeds = 1\n"
                           "[[grid]]\nname = \"Kc\"\nvalues = [\"1000k\"]\n[synth]\nnoise = \"0.5um\"\n";
  const Study plain = Parse(head);
  const Study daq = Parse(head + "probe_angles_deg = [-45, 45.0]\ndrop_pulses = 0.01\nspike_rate_per_s = 2\n"
                                 "spike = \"25um\"\nrecord_start_s = 1.3\nrunout = \"3um\"\n");
  EXPECT_EQ(daq.synth.probe_angle_x_deg, -45.0);
  EXPECT_EQ(daq.synth.probe_angle_y_deg, 45.0);
  EXPECT_EQ(daq.synth.drop_pulses, 0.01);
  EXPECT_EQ(daq.synth.spike_rate_per_s, 2.0);
  EXPECT_NEAR(daq.synth.spike_m, 25e-6, 1e-18);
  EXPECT_EQ(daq.synth.record_start_s, 1.3);
  EXPECT_NEAR(daq.synth.runout_m, 3e-6, 1e-18);
  EXPECT_EQ(plain.synth.probe_angle_x_deg, 0.0);
  EXPECT_NE(daq.hash, plain.hash);
  EXPECT_EQ(Parse(head + "probe_angles_deg = [0, 90]\n").hash, plain.hash);  // the defaults
  EXPECT_NE(Refusal(head + "probe_angles_deg = [45]\n").find("synth.probe_angles_deg"), std::string::npos);
  EXPECT_NE(Refusal(head + "spike = \"25 parsecs\"\n").find("synth.spike"), std::string::npos);
  EXPECT_NE(Refusal(head + "drop_pulses = 0.5\n").find("drop"), std::string::npos);  // SynthOptions::IsValid
}

// [synth] directions: which records a truth gets; alternate = true/false keeps its old meaning
// (and hash), and each choice is a different task list.
TEST(Study, SynthDirectionsParseAndEnterTheHash) {
  const std::string head = "kind = \"synthetic-fit\"\nlaw = \"piecewise\"\nset = [\"d=0.1mm\"]\nseeds = 1\n"
                           "[[grid]]\nname = \"Kc\"\nvalues = [\"1000k\"]\n[synth]\nnoise = \"0.5um\"\n";
  const Study plain = Parse(head);
  EXPECT_EQ(plain.directions, StudyDirections::kAlternate);
  EXPECT_EQ(Parse(head + "alternate = true\n").hash, plain.hash);
  EXPECT_EQ(Parse(head + "directions = \"alternate\"\n").hash, plain.hash);
  EXPECT_EQ(Parse(head + "alternate = false\n").hash, Parse(head + "directions = \"up\"\n").hash);
  const Study both = Parse(head + "directions = \"both\"\n");
  EXPECT_EQ(both.directions, StudyDirections::kBoth);
  EXPECT_NE(both.hash, plain.hash);
  EXPECT_NE(Parse(head + "directions = \"down\"\n").hash, Parse(head + "directions = \"up\"\n").hash);
  EXPECT_NE(Refusal(head + "directions = \"sideways\"\n").find("synth.directions"), std::string::npos);
}

TEST(Study, ResultLineRoundTripsExactly) {
  TaskResult r;
  r.index = 7;
  r.ok = false;
  r.error = "bad\tthing\nhappened \\ here";
  r.numbers = {{"a", 0.1}, {"b", std::nan("")}, {"c", -1e-300}, {"d", std::nextafter(1.0, 2.0)}};
  r.strings = {{"store", "x,y.h5"}, {"empty", ""}};
  const std::string line = SerializeTaskResult(r);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  TaskResult back;
  ASSERT_TRUE(ParseTaskResult(line, &back));
  EXPECT_EQ(back.index, 7);
  EXPECT_FALSE(back.ok);
  EXPECT_EQ(back.error, r.error);
  ASSERT_EQ(back.numbers.size(), 4u);
  EXPECT_EQ(back.numbers[0].second, 0.1);
  EXPECT_TRUE(std::isnan(back.numbers[1].second));
  EXPECT_EQ(back.numbers[2].second, -1e-300);
  EXPECT_EQ(back.numbers[3].second, std::nextafter(1.0, 2.0));
  EXPECT_EQ(back.strings, r.strings);
  EXPECT_FALSE(ParseTaskResult(line.substr(0, line.size() - 3), &back));  // a torn line
}

// Far from the stop (d = 1 mm) the rotor is the linear Jeffcott rotor: pk-pk = 2 e r^2 /
// sqrt((1 - r^2)^2 + (2 zeta r)^2), r = omega / omega_n, proportional to e.
TEST(Study, SweepTaskGivesTheJeffcottResponseFarFromTheStop) {
  const Study s = Parse(R"(kind = "sweep"
set = ["d=1mm"]
[speeds]
from_rpm = 1000
to_rpm = 1200
step_rpm = 100
direction = "up"
settle_revs = 150
measure_revs = 12
samples_per_rev = 64
[[grid]]
name = "e"
values = ["20um", "40um"]
)");
  const Model m;
  const double wn = std::sqrt(m.k / m.m), zeta = m.c / (2 * std::sqrt(m.k * m.m));
  std::vector<TaskResult> r = {RunStudyTask(s, 0), RunStudyTask(s, 1)};
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(r[i].ok) << r[i].error;
    const double e = i == 0 ? 20e-6 : 40e-6;
    for (double rpm : {1000.0, 1100.0, 1200.0}) {
      const double q = RpmToRadPerSec(rpm) / wn;
      const double pp = 2 * e * q * q / std::hypot(1 - q * q, 2 * zeta * q) * 1e6;
      EXPECT_NEAR(Number(r[i], "pp_x_um_up_" + std::to_string(static_cast<int>(rpm)) + "rpm"), pp, 0.01 * pp)
          << rpm;
    }
  }
  EXPECT_NEAR(Number(r[1], "peak_pp_x_um_up") / Number(r[0], "peak_pp_x_um_up"), 2.0, 1e-6);
  EXPECT_DOUBLE_EQ(Number(r[0], "e_m"), 20e-6);
}

const char* kMap = R"(kind = "sweep"
[speeds]
from_rpm = 1500
to_rpm = 1700
step_rpm = 100
direction = "both"
settle_revs = 20
measure_revs = 12
samples_per_rev = 32
[[grid]]
name = "Kc"
values = ["500k", "2000k"]
[[grid]]
name = "mu"
values = [0.0, 20.0, 0.2]
)";

StudyOutcome RunIn(const Study& s, const std::filesystem::path& dir, int threads) {
  StudyRunOptions o;
  o.threads = threads;
  StudyOutcome out;
  std::string why;
  EXPECT_TRUE(RunStudyThreads(s, dir.string(), o, &out, &why)) << why;
  return out;
}

// mu = 20 is outside the model's range: those tasks fail with the reason, the others run.
TEST(Study, ThreadsWriteTheSameBytesAndRecordFailures) {
  const Study s = Parse(kMap);
  const auto dir = test::TempDir("rubid_study_", "threads");
  const StudyOutcome one = RunIn(s, dir / "one", 1), two = RunIn(s, dir / "two", 3);
  EXPECT_EQ(one.total, 6);
  EXPECT_EQ(one.failed, 2);
  EXPECT_EQ(two.failed, 2);
  const std::string h5 = test::Slurp(dir / "one" / "results.h5");
  EXPECT_GT(h5.size(), 1000u);
  EXPECT_EQ(test::Slurp(dir / "two" / "results.h5"), h5);
  const std::string csv = test::Slurp(dir / "one" / "results.csv");
  EXPECT_EQ(test::Slurp(dir / "two" / "results.csv"), csv);
  std::istringstream lines(csv);
  std::vector<std::string> rows;
  for (std::string l; std::getline(lines, l);) rows.push_back(l);
  ASSERT_EQ(rows.size(), 7u);
  EXPECT_EQ(rows[2].rfind("1,Kc=500k mu=20,0,\"invalid model: parameter mu = 20", 0), 0u) << rows[2];
  EXPECT_EQ(rows[1].rfind("0,Kc=500k mu=0,1,,", 0), 0u) << rows[1];
}

int Lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  int n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

// A journal cut after 3 results and a torn fourth line: the rerun runs only the other tasks
// and ends with the bytes of an uninterrupted run.
TEST(Study, CheckpointResumesWithoutRedoingFinishedTasks) {
  const Study s = Parse(kMap);
  const auto dir = test::TempDir("rubid_study_", "resume");
  RunIn(s, dir / "whole", 2);
  const std::string journal = test::Slurp(dir / "whole" / "checkpoint");
  std::filesystem::create_directories(dir / "cut");
  size_t at = 0;
  for (int i = 0; i < 4; ++i) at = journal.find('\n', at) + 1;
  {
    std::ofstream(dir / "cut" / "checkpoint", std::ios::binary) << journal.substr(0, at + 25);
  }
  const StudyOutcome out = RunIn(s, dir / "cut", 2);
  EXPECT_EQ(out.resumed, 3);
  EXPECT_EQ(Lines(dir / "cut" / "checkpoint"), 7);  // header + 6, no task twice
  EXPECT_EQ(test::Slurp(dir / "cut" / "results.h5"), test::Slurp(dir / "whole" / "results.h5"));
  EXPECT_EQ(test::Slurp(dir / "cut" / "results.csv"), test::Slurp(dir / "whole" / "results.csv"));
  // A finished study run again reruns nothing.
  EXPECT_EQ(RunIn(s, dir / "cut", 2).resumed, 6);
}

TEST(Study, CheckpointOfAnotherTaskListIsRefused) {
  const auto dir = test::TempDir("rubid_study_", "changed");
  RunIn(Parse(kMap), dir, 2);
  std::string other = kMap;
  other.replace(other.find("0.2]"), 3, "0.3");
  StudyOutcome out;
  std::string why;
  EXPECT_FALSE(RunStudyThreads(Parse(other), dir.string(), StudyRunOptions{}, &out, &why));
  EXPECT_NE(why.find("changed since"), std::string::npos) << why;
  EXPECT_NE(why.find("checkpoint"), std::string::npos) << why;
}

// A record synthesised from a known K_c (noise 0.5 um), imported and fitted: the estimate is
// near the truth and its interval holds it; the same result on a second run.
// One K_c truth of a quick study fitted through the synthetic-fit task; synth_extra adds [synth]
// settings.
void ExpectSyntheticFitRecoversTheTruth(const std::string& name, const std::string& synth_extra) {
  const auto dir = test::TempDir("rubid_study_", name);
  std::ofstream(dir / "quick.toml") << R"(laws = ["piecewise"]
free = ["Kc", "mu"]
starts = 1
screen_points = 0
noise_bias = false
[parameters.Kc]
value = "2000k"
lower = "200k"
upper = "20000k"
[parameters.mu]
value = 0.1
lower = 0.0
upper = 0.6
[simulation]
settle_revs = 20
rtol = 1e-7
[solver]
max_iterations = 10
[uncertainty]
profile = ["Kc"]
profile_max_steps = 2
profile_scan = 0
profile_restarts = 0
)";
  Study s;
  std::string why;
  ASSERT_TRUE(ParseStudy(std::string(R"(kind = "synthetic-fit"
law = "piecewise"
set = ["d=0.1mm"]
config = "quick.toml"
seeds = 1
[synth]
from_rpm = 1400
to_rpm = 1800
rate_rpm_per_s = 100
noise = "0.5um"
settle_revs = 20
)") + synth_extra + R"(
[[grid]]
name = "Kc"
values = ["1000k"]
)", "s.toml", dir.string(), &s, &why)) << why;
  ASSERT_EQ(s.tasks.size(), 1u);
  EXPECT_EQ(s.tasks[0].label, "Kc=1000k seed=1");
  const TaskResult r = RunStudyTask(s, 0);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(String(r, "records"), "up");
  const double truth = 1000 * Model{}.k;
  EXPECT_DOUBLE_EQ(Number(r, "truth.Kc_N_per_m"), truth);
  EXPECT_NEAR(Number(r, "piecewise.Kc_N_per_m"), truth, 0.05 * truth);
  EXPECT_EQ(Number(r, "piecewise.Kc_N_per_m.covered"), 1.0);
  // The interval .covered tests: K_c's holds the estimate and the truth (the profile's where
  // both its ends were found); mu is not profiled, so its interval is Wald's, 1.96 standard
  // errors either side of the estimate (mu is fitted linearly), cut at the bound mu >= 0.
  const double kc = Number(r, "piecewise.Kc_N_per_m");
  const double lo = Number(r, "piecewise.Kc_N_per_m.ci_lower"), hi = Number(r, "piecewise.Kc_N_per_m.ci_upper");
  EXPECT_LT(lo, kc);
  EXPECT_GT(hi, kc);
  EXPECT_TRUE(lo <= truth && truth <= hi) << "[" << lo << ", " << hi << "]";
  const double mu = Number(r, "piecewise.mu"), se = Number(r, "piecewise.mu.std_error");
  ASSERT_GT(se, 0);
  EXPECT_EQ(Number(r, "piecewise.mu.ci_profile"), 0.0);
  EXPECT_NEAR(Number(r, "piecewise.mu.ci_lower"), std::max(0.0, mu - 1.96 * se), 1e-12);
  EXPECT_NEAR(Number(r, "piecewise.mu.ci_upper"), mu + 1.96 * se, 1e-12);
  const double mu_truth = Number(r, "truth.mu");
  EXPECT_EQ(Number(r, "piecewise.mu.covered"),
            std::max(0.0, mu - 1.96 * se) <= mu_truth && mu_truth <= mu + 1.96 * se ? 1.0 : 0.0);
  EXPECT_EQ(SerializeTaskResult(RunStudyTask(s, 0)), SerializeTaskResult(r));
}

TEST(Study, SyntheticFitRecoversTheTruth) { ExpectSyntheticFitRecoversTheTruth("synthetic", ""); }

// The same record as a DAQ records it: probes at -45/+45 deg (the task imports with them, as a
// user would), dropped pulses and spikes. (A record that starts later in this quick 100 rpm/s
// record's transient moves K_c by 8-28 %: tests/daq_record_test.cpp and docs/uncertainty.md.)
TEST(Study, SyntheticFitOfADaqRecordRecoversTheTruth) {
  ExpectSyntheticFitRecoversTheTruth("daq", "probe_angles_deg = [-45, 45]\ndrop_pulses = 0.02\n"
                                            "spike_rate_per_s = 3\nspike = \"25um\"\n");
}

// A run-up and a run-down of the same truth (independent noise), fitted together as a lab's
// up-and-down sweeps are: both records in the fit (more residuals than the run-up alone), K_c
// near the truth (measured: +6 %; this quick 100 rpm/s record's noise bias needs the 4096 Hz
// sampling, at 2560 Hz its noise estimate is 40 % high).
TEST(Study, SyntheticFitOfARunUpAndARunDownFitsBoth) {
  const auto dir = test::TempDir("rubid_study_", "both");
  std::ofstream(dir / "quick.toml") << R"(laws = ["piecewise"]
free = ["Kc", "mu"]
starts = 1
screen_points = 0
[parameters.Kc]
value = "2000k"
lower = "200k"
upper = "20000k"
[simulation]
settle_revs = 20
[solver]
max_iterations = 10
[uncertainty]
profile = []
)";
  auto run = [&](const std::string& directions) {
    Study s;
    std::string why;
    EXPECT_TRUE(ParseStudy(R"(kind = "synthetic-fit"
law = "piecewise"
set = ["d=0.1mm", "Kc=1000k"]
config = "quick.toml"
seeds = 1
[synth]
from_rpm = 1400
to_rpm = 1800
rate_rpm_per_s = 100
sample_rate_hz = 4096
noise = "0.5um"
settle_revs = 20
directions = ")" + directions + "\"\n",
                           "s.toml", dir.string(), &s, &why))
        << why;
    return RunStudyTask(s, 0);
  };
  const TaskResult both = run("both"), up = run("up");
  ASSERT_TRUE(both.ok) << both.error;
  ASSERT_TRUE(up.ok) << up.error;
  EXPECT_EQ(String(both, "records"), "up,down");
  EXPECT_EQ(String(up, "records"), "up");
  // cost = n rms^2 / 2: the run-down's bins are in the fit beside the run-up's.
  const auto n = [](const TaskResult& r) {
    const double rms = Number(r, "piecewise.rms");
    return 2.0 * Number(r, "piecewise.cost") / (rms * rms);
  };
  EXPECT_GT(n(both), 1.5 * n(up));
  const double truth = 1000 * Model{}.k;
  EXPECT_NEAR(Number(both, "piecewise.Kc_N_per_m"), truth, 0.1 * truth);
  EXPECT_LT(Number(both, "truth.replay_rms"), 1.0);
}

// Two laws fitted to one piecewise record: the confusion columns name the law of the lower
// weighted rms as ranked first, and give the generating law's AIC lead and verdict.
TEST(Study, SyntheticFitOfSeveralLawsRanksThem) {
  const auto dir = test::TempDir("rubid_study_", "confusion");
  std::ofstream(dir / "quick.toml") << R"(laws = ["piecewise", "rebound"]
free = ["Kc", "nu"]
starts = 1
screen_points = 0
noise_bias = false
[parameters.Kc]
value = "1500k"
lower = "200k"
upper = "20000k"
[simulation]
settle_revs = 20
rtol = 1e-7
[solver]
max_iterations = 8
[uncertainty]
profile = []
)";
  Study s;
  std::string why;
  ASSERT_TRUE(ParseStudy(R"(kind = "synthetic-fit"
law = "piecewise"
laws = "piecewise,rebound"
set = ["d=0.1mm", "Kc=1000k"]
config = "quick.toml"
[synth]
from_rpm = 1400
to_rpm = 1800
rate_rpm_per_s = 100
noise = "0.5um"
settle_revs = 20
)", "s.toml", dir.string(), &s, &why)) << why;
  const TaskResult r = RunStudyTask(s, 0);
  ASSERT_TRUE(r.ok) << r.error;
  std::string first, law;
  for (const auto& [n, v] : r.strings) {
    if (n == "confusion.ranked_first") first = v;
    if (n == "law") law = v;
  }
  EXPECT_EQ(law, "piecewise");
  const double pw = Number(r, "piecewise.rms"), rb = Number(r, "rebound.rms");
  EXPECT_EQ(first, pw <= rb ? "piecewise" : "rebound");
  const double lead = Number(r, "confusion.delta_aic");
  EXPECT_TRUE(std::isfinite(lead));
  EXPECT_EQ(Number(r, "confusion.told_apart"), lead > 10 ? 1.0 : 0.0);  // no law here nests piecewise
  EXPECT_TRUE(std::isnan(Number(r, "confusion.nested_lr")));
  // The record replayed at its truth: the probe noise is all that is left (sigmas at or above it).
  const double at_truth = Number(r, "truth.replay_rms");
  EXPECT_GT(at_truth, 0.0);
  EXPECT_LT(at_truth, 1.5);
  const double above = Number(r, "confusion.fit_above_truth");
  ASSERT_TRUE(std::isfinite(above));
  // A fit told apart at a cost at or above the truth's leaves the truth told apart too.
  if (Number(r, "confusion.told_apart") == 1.0 && above >= 0) {
    EXPECT_EQ(Number(r, "confusion.truth_told_apart"), 1.0);
  }
}

// law = [...] in a synthetic-fit study: each truth with each law, laws slowest, and every law
// fitted by default; a parameter of one law only (Kh) is accepted beside the others.
TEST(Study, GeneratingLawListMakesEachTruthWithEachLaw) {
  const Study s = Parse(R"(kind = "synthetic-fit"
law = ["piecewise", "hunt-crossley"]
seeds = 2
[[grid]]
name = "Kh"
values = [2e10, 4e10]
)");
  ASSERT_EQ(s.tasks.size(), 8u);
  EXPECT_EQ(s.tasks[0].law, ContactLaw::kPiecewiseLinear);
  EXPECT_EQ(s.tasks[3].law, ContactLaw::kPiecewiseLinear);
  EXPECT_EQ(s.tasks[4].law, ContactLaw::kHuntCrossley);
  EXPECT_EQ(s.tasks[5].label, "law=hunt-crossley Kh=20000000000 seed=2");
  EXPECT_EQ(s.fit.laws, (std::vector<ContactLaw>{ContactLaw::kPiecewiseLinear, ContactLaw::kHuntCrossley}));
  // The laws are part of the task list: the same truths with one law hash differently.
  const Study one = Parse("kind = \"synthetic-fit\"\nlaw = [\"hunt-crossley\"]\nseeds = 2\n"
                          "[[grid]]\nname = \"Kh\"\nvalues = [2e10, 4e10]\n");
  EXPECT_EQ(one.tasks.size(), 4u);
  EXPECT_NE(one.hash, s.hash);
  EXPECT_NE(Refusal("kind = \"synthetic-fit\"\nlaw = [\"piecewise\", \"piecewise\"]\n").find("twice"),
            std::string::npos);
  EXPECT_NE(Refusal("kind = \"sweep\"\nlaw = [\"piecewise\"]\n").find("law"), std::string::npos);
}

// The example studies of studies/ (docs/studies.md) are valid study files.
TEST(Study, ExampleStudiesInStudiesFolderParse) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(RUBID_SOURCE_DIR) + "/studies")) {
    if (e.path().extension() != ".toml") continue;
    Study s;
    std::string why;
    EXPECT_TRUE(LoadStudy(e.path().string(), &s, &why)) << why;
    EXPECT_GT(s.tasks.size(), 1u) << e.path();
    ++n;
  }
  EXPECT_GE(n, 4);
}

}  // namespace
}  // namespace rubid
