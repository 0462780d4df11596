// Where the misfit sits and its likely causes (rubid/rank/misfit.h): per-sweep and per-feature
// rms, the worst bins, and each diagnosis on a residual pattern made to have it (it fires) and
// on one made not to (it does not); the same read from a result.json.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>

#include "rubid/rank/misfit.h"
#include "rubid/rank/result_file.h"
#include "rubid/util/atomic_write.h"
#include "misfit_fixture.h"

namespace rubid {
namespace {

const std::vector<std::string> kFeatures = {"pp_x_um", "pp_y_um", "phase_1x_x_deg", "phase_1x_y_deg"};
constexpr double kCriticalRpm = 1598.0;  // sqrt(k/m) of the fixture's rig, 35 kN/m and 1.25 kg

// Residual of bin `pos` (in sweep order), feature f, at speed rpm.
using Pattern = std::function<double(int pos, int f, double rpm)>;

// Noise of rms exactly 1: +-1 in a fixed pattern.
double Noise(int pos, int f) { return ((pos * 7 + f * 3) % 2) ? 1.0 : -1.0; }

// Bins at 1300 ... 2100 rpm every 50 rpm (17), up or down; the orbit reaches the stop from
// 1400 rpm on (as in tests/data/report_result.json). Measured values 200 um / 30 deg, the model
// off by the residual times sigma 1.5 um / 2 deg.
MisfitSweepInput Sweep(const std::string& name, bool down, const Pattern& r) {
  MisfitSweepInput s;
  s.name = name;
  s.clearance_m = 1e-4;
  s.features = kFeatures;
  for (int pos = 0; pos < 17; ++pos) {
    MisfitBin b;
    b.bin = pos;
    b.speed_rpm = down ? 2100 - 50 * pos : 1300 + 50 * pos;
    b.rubbing = b.speed_rpm >= 1400;
    for (int f = 0; f < 4; ++f) {
      const double res = r(pos, f, b.speed_rpm);
      const bool phase = f >= 2;
      b.residual.push_back(res);
      b.measured.push_back(phase ? 30.0 : 200.0);
      b.model.push_back(phase ? 30.0 + 2.0 * res : 200.0 + 1.5 * res);
    }
    s.bins.push_back(b);
  }
  return s;
}

// An up and a down sweep with the same pattern, or a different one on each.
MisfitInput Input(const Pattern& up, const Pattern& down) {
  MisfitInput in;
  in.law = "piecewise";
  in.critical_rpm = kCriticalRpm;
  in.sweeps = {Sweep("d100_up", false, up), Sweep("d100_down", true, down)};
  return in;
}

std::vector<std::string> Causes(const MisfitInput& in) {
  MisfitAnalysis a;
  std::string why;
  EXPECT_TRUE(AnalyseMisfit(in, {}, 2.0, &a, &why)) << why;
  EXPECT_FALSE(a.within_noise);
  std::vector<std::string> ids;
  for (const MisfitDiagnosis& d : a.causes) {
    ids.push_back(d.id);
    EXPECT_FALSE(d.basis.empty());
    EXPECT_FALSE(d.suggestion.empty());
    EXPECT_GT(d.share, 0.0);
    EXPECT_LE(d.share, 1.0 + 1e-12);
  }
  return ids;
}

using Ids = std::vector<std::string>;

TEST(Misfit, StatisticsByFeatureSweepAndWorstBin) {
  // pp_y misfits by 3 sigma everywhere, the rest is noise; one bin of the down sweep is worse.
  const Pattern p = [](int pos, int f, double) { return f == 1 ? 3.0 : Noise(pos, f); };
  MisfitInput in = Input(p, [&](int pos, int f, double rpm) {
    return pos == 5 && f == 1 ? -9.0 : p(pos, f, rpm);
  });
  in.sweeps.push_back(Sweep("held", false, [](int, int, double) { return 50.0; }));
  in.sweeps.back().heldout = true;
  MisfitAnalysis a;
  std::string why;
  ASSERT_TRUE(AnalyseMisfit(in, {}, 2.0, &a, &why)) << why;
  // Fitted residuals only: 2 sweeps x 17 bins x 4 features.
  EXPECT_EQ(a.n_residuals, 136);
  // Noise in 3 features x 34 bins, pp_y 3 in 33 bins and -9 in one.
  EXPECT_NEAR(a.rms, std::sqrt((3 * 34 + 33 * 9.0 + 81.0) / 136.0), 1e-12);
  ASSERT_EQ(a.features.size(), 4u);
  EXPECT_EQ(a.features[1].feature, "pp_y_um");
  EXPECT_NEAR(a.features[1].rms, std::sqrt((33 * 9.0 + 81.0) / 34), 1e-12);
  EXPECT_NEAR(a.features[0].rms, 1.0, 1e-12);
  ASSERT_EQ(a.sweeps.size(), 3u);
  EXPECT_NEAR(a.sweeps[0].rms, std::sqrt((17 * 3 + 17 * 9.0) / 68), 1e-12);
  EXPECT_TRUE(a.sweeps[2].heldout);
  EXPECT_NEAR(a.sweeps[2].rms, 50.0, 1e-12);  // listed, but not in the fitted statistics
  ASSERT_EQ(a.worst.size(), 5u);
  EXPECT_EQ(a.worst[0].sweep, "d100_down");
  EXPECT_EQ(a.worst[0].bin, 5);
  EXPECT_EQ(a.worst[0].speed_rpm, 1850);
  EXPECT_EQ(a.worst[0].feature, "pp_y_um");
  EXPECT_EQ(a.worst[0].residual, -9.0);
  EXPECT_EQ(a.worst[0].measured, 200.0);
  EXPECT_EQ(a.worst[0].model, 200.0 - 13.5);
  EXPECT_TRUE(a.worst[0].rubbing);
  EXPECT_TRUE(a.within_noise);  // rms 1.88 <= 2
  EXPECT_TRUE(a.causes.empty());
}

TEST(Misfit, WithinTheNoiseLooksForNoCause) {
  // The start-state pattern, but small: rms 1.6 stays within the default threshold 2.
  MisfitInput in = Input([](int pos, int f, double) { return pos < 2 ? 3.5 : Noise(pos, f); },
                         [](int pos, int f, double) { return Noise(pos, f); });
  MisfitAnalysis a;
  std::string why;
  ASSERT_TRUE(AnalyseMisfit(in, {}, 2.0, &a, &why)) << why;
  EXPECT_LE(a.rms, 2.0);
  EXPECT_TRUE(a.within_noise);
  EXPECT_TRUE(a.causes.empty());
  // With a stricter threshold the same residuals are diagnosed.
  ASSERT_TRUE(AnalyseMisfit(in, {}, 1.1, &a, &why)) << why;
  EXPECT_FALSE(a.within_noise);
}

TEST(Misfit, StartStateFiresOnTheFirstBinsOfASweep) {
  // The run-down starts wrong: its first three bins (2100-2000 rpm) misfit, the run-up fits there.
  const Pattern noise = [](int pos, int f, double) { return Noise(pos, f); };
  const Pattern start = [](int pos, int f, double) { return pos < 3 ? 80.0 / (pos + 1) : Noise(pos, f); };
  EXPECT_EQ(Causes(Input(noise, start)), Ids({"start_state"}));
  // A run-down that stays on the wrong branch until it jumps, six bins in.
  const Pattern branch = [](int pos, int f, double) { return pos < 6 ? 60.0 : Noise(pos, f); };
  MisfitAnalysis a;
  std::string why;
  ASSERT_TRUE(AnalyseMisfit(Input(noise, branch), {}, 2.0, &a, &why));
  ASSERT_EQ(a.causes.size(), 1u);
  EXPECT_EQ(a.causes[0].id, "start_state");
  EXPECT_NE(a.causes[0].basis.find("d100_down: its first 6 bins (2100–1850 rpm) weighted rms 60.0, the other 11 1.00"),
            std::string::npos) << a.causes[0].basis;
  // The same misfit in the middle of the sweep (1750-1650 rpm) is not a start state.
  const Pattern middle = [](int pos, int f, double) { return pos >= 7 && pos < 10 ? 80.0 / (pos - 6) : Noise(pos, f); };
  const Ids ids = Causes(Input(noise, middle));
  EXPECT_EQ(std::count(ids.begin(), ids.end(), "start_state"), 0);
  // Nor is a misfit at the first bins' speeds in both directions: it follows the speed.
  const Pattern slow = [](int, int f, double rpm) { return rpm <= 1400 ? 40.0 : Noise(int(rpm) / 50, f); };
  const Ids both = Causes(Input(slow, slow));
  EXPECT_EQ(std::count(both.begin(), both.end(), "start_state"), 0);
}

TEST(Misfit, PhaseReferenceFiresWhenPhasesMisfitAndPkPkFits) {
  // Every phase 25 deg off (12.5 sigma), pk-pk within the noise.
  const Pattern phase = [](int pos, int f, double) { return f >= 2 ? 12.5 : Noise(pos, f); };
  EXPECT_EQ(Causes(Input(phase, phase)), Ids({"phase_reference"}));
  MisfitAnalysis a;
  std::string why;
  ASSERT_TRUE(AnalyseMisfit(Input(phase, phase), {}, 2.0, &a, &why));
  EXPECT_NE(a.causes[0].basis.find("mean model − measured 25.0 deg"), std::string::npos) << a.causes[0].basis;
  // When pk-pk misfits as much, the phase reference is not singled out.
  const Pattern all = [](int, int, double) { return 12.5; };
  EXPECT_TRUE(Causes(Input(all, all)).empty());
  // Nor when the phases misfit only in a few bins.
  const Pattern few = [](int pos, int f, double) { return f >= 2 && pos % 4 == 0 ? 12.5 : Noise(pos, f); };
  const Ids ids = Causes(Input(few, few));
  EXPECT_EQ(std::count(ids.begin(), ids.end(), "phase_reference"), 0);
}

TEST(Misfit, ContactLawFiresWhenOnlyTheRubbingBinsMisfit) {
  const Pattern rub = [](int pos, int f, double rpm) { return rpm >= 1400 ? 6.0 * (1 + f % 2) : Noise(pos, f); };
  EXPECT_EQ(Causes(Input(rub, rub)), Ids({"contact_law"}));
  // The misfit spread over rubbing and free bins alike: not confined to the contact.
  const Pattern everywhere = [](int, int f, double) { return 6.0 * (1 + f % 2); };
  EXPECT_TRUE(Causes(Input(everywhere, everywhere)).empty());
}

TEST(Misfit, BelowCriticalFiresOnFreeBinsBelowTheCriticalSpeed) {
  // Only the bins that do not rub (1300, 1350 rpm, below 1598) misfit, in both directions.
  const Pattern low = [](int pos, int f, double rpm) { return rpm < 1400 ? 20.0 : Noise(pos, f); };
  EXPECT_EQ(Causes(Input(low, low)), Ids({"below_critical"}));
  // A misfit above the critical speed does not make it fire.
  const Pattern high = [](int pos, int f, double rpm) { return rpm > 2000 ? 20.0 : Noise(pos, f); };
  const Ids ids = Causes(Input(high, high));
  EXPECT_EQ(std::count(ids.begin(), ids.end(), "below_critical"), 0);
  // Without a critical speed it is not looked for.
  MisfitInput in = Input(low, low);
  in.critical_rpm.reset();
  const Ids none = Causes(in);
  EXPECT_EQ(std::count(none.begin(), none.end(), "below_critical"), 0);
}

TEST(Misfit, NearCriticalFiresOnAMisplacedResonance) {
  // 1550, 1600 and 1650 rpm misfit in both directions: within 5 % of 1598 rpm.
  const Pattern peak = [](int pos, int f, double rpm) { return std::abs(rpm - 1600) <= 50 ? 30.0 : Noise(pos, f); };
  EXPECT_EQ(Causes(Input(peak, peak)), Ids({"near_critical"}));
  // The same misfit well above the critical speed is not a resonance.
  const Pattern high = [](int pos, int f, double rpm) { return std::abs(rpm - 1900) <= 50 ? 30.0 : Noise(pos, f); };
  const Ids ids = Causes(Input(high, high));
  EXPECT_EQ(std::count(ids.begin(), ids.end(), "near_critical"), 0);
}

TEST(Misfit, IsolatedBinsFireOnAFewSpikes) {
  // One spike at 1700 rpm on the run-up, one at 1900 rpm on the run-down.
  const Pattern up = [](int pos, int f, double) { return pos == 8 && f == 1 ? 60.0 : Noise(pos, f); };
  const Pattern down = [](int pos, int f, double) { return pos == 4 && f == 0 ? 45.0 : Noise(pos, f); };
  EXPECT_EQ(Causes(Input(up, down)), Ids({"isolated_bins"}));
  MisfitAnalysis a;
  std::string why;
  ASSERT_TRUE(AnalyseMisfit(Input(up, down), {}, 2.0, &a, &why));
  // Without the two spikes the rest is the noise.
  EXPECT_NE(a.causes[0].basis.find("without them the weighted rms is 1.00"), std::string::npos) << a.causes[0].basis;
  // Six neighbouring bins: a region, not isolated bins.
  const Pattern region = [](int pos, int f, double) { return pos >= 6 && pos < 12 ? 30.0 : Noise(pos, f); };
  const Ids ids = Causes(Input(region, region));
  EXPECT_EQ(std::count(ids.begin(), ids.end(), "isolated_bins"), 0);
}

TEST(Misfit, RubbingBinReachesTheStop) {
  EXPECT_TRUE(RubbingBin(0.0, 200.0, 100.0, 2.0));      // -100 .. +100 um, the stop at 100
  EXPECT_TRUE(RubbingBin(10.0, 176.0, 100.0, 2.0));     // top at 98: within the tolerance
  EXPECT_FALSE(RubbingBin(0.0, 180.0, 100.0, 2.0));     // top at 90
  EXPECT_FALSE(RubbingBin(0.0, std::nan(""), 100.0, 2.0));
  EXPECT_TRUE(RubbingBin(std::nan(""), 200.0, 100.0, 2.0));  // no mean: from pk-pk alone
  EXPECT_TRUE(RubbingBin(-40.0, 230.0, 100.0, 2.0));         // pushed off the stop: pk-pk says it
  EXPECT_FALSE(RubbingBin(-40.0, 150.0, 100.0, 2.0));
}

TEST(Misfit, RejectsBadOptionsAndMismatchedResiduals) {
  MisfitOptions o;
  o.start_max_share = 0;
  MisfitAnalysis a;
  std::string why;
  EXPECT_FALSE(AnalyseMisfit(MisfitInput{}, o, 2.0, &a, &why));
  EXPECT_NE(why.find("start_max_share"), std::string::npos) << why;
  MisfitInput in = Input([](int, int, double) { return 1.0; }, [](int, int, double) { return 1.0; });
  in.sweeps[1].bins[3].residual.pop_back();
  EXPECT_FALSE(AnalyseMisfit(in, {}, 2.0, &a, &why));
  EXPECT_NE(why.find("d100_down"), std::string::npos) << why;
}

nlohmann::json Fixture() {
  std::string text, error;
  EXPECT_TRUE(ReadWholeFile(std::string(RUBID_TEST_DATA) + "/report_result.json", &text, &error)) << error;
  return nlohmann::json::parse(text);
}

// The record: every law far off (57.5 against 58.4), the misfit in the run-down's start.
TEST(MisfitFile, NoLawWithinTheNoiseGetsTheHonestVerdictAndTheCause) {
  nlohmann::json doc = Fixture();
  test::MakeStartStateRecord(&doc);
  std::string updated, error;
  Ranking r;
  ASSERT_TRUE(AddRankingToResultJson(doc.dump(), "x.json", {}, &updated, &r, &error)) << error;
  const auto out = nlohmann::json::parse(updated);
  const std::string verdict = out["verdict"];
  EXPECT_EQ(verdict.rfind("no law explains the data to within the noise", 0), 0u) << verdict;
  EXPECT_NE(verdict.find("57.5 × the noise"), std::string::npos) << verdict;
  EXPECT_NE(verdict.find("relative only"), std::string::npos) << verdict;
  EXPECT_EQ(verdict.find("decisive"), std::string::npos) << verdict;
  EXPECT_EQ(verdict.find("explains the data best"), std::string::npos) << verdict;
  EXPECT_EQ(out["best"], "piecewise");
  EXPECT_EQ(out["fit_quality"]["relative_only"], true);
  EXPECT_EQ(out["fit_quality"]["level"], "far from the noise");
  EXPECT_EQ(out["fit_quality"]["best_rms"], 57.5);
  // Where the misfit sits, in rank order; its rms is the residuals' own.
  ASSERT_EQ(out["misfit"].size(), 2u);
  const auto& m = out["misfit"][0];
  EXPECT_EQ(m["law"], "piecewise");
  EXPECT_NEAR(m["rms"].get<double>(), 57.5, 1e-9);
  EXPECT_EQ(m["within_noise"], false);
  EXPECT_NEAR(m["sweeps"][0]["rms"].get<double>(), 1.0, 1e-12);  // d100_up: the noise
  EXPECT_GT(m["sweeps"][1]["rms"].get<double>(), 50.0);
  const auto& w = m["worst_bins"][0];
  EXPECT_EQ(w["sweep"], "d100_down");
  EXPECT_LT(w["bin"].get<int>(), 3);
  const int b = w["bin"];
  const std::string f = w["feature"];
  EXPECT_EQ(w["speed_rpm"], doc["sweeps"][1]["measured"]["speed_rpm"][b]);
  EXPECT_EQ(w["measured"], doc["sweeps"][1]["measured"][f][b]);
  EXPECT_EQ(w["model"], doc["models"][0]["curves"][1][f][b]);
  ASSERT_EQ(m["causes"].size(), 1u) << m["causes"].dump(1);
  EXPECT_EQ(m["causes"][0]["id"], "start_state");
  EXPECT_NE(m["causes"][0]["suggestion"].get<std::string>().find("start_state = \"measured\""), std::string::npos);
  ASSERT_EQ(r.misfit.size(), 2u);
  EXPECT_EQ(r.misfit[0].causes[0].id, "start_state");
  EXPECT_NE(MisfitSummary(r.misfit[0], "").find("likely cause: start state"), std::string::npos);
}

// A file without the residuals field (written before it): the residuals from the measured and
// fitted curves and the settings' sigma reproduce the fit's own per-sweep rms.
TEST(MisfitFile, WithoutResidualsTheCurvesAndSigmasGiveThem) {
  const nlohmann::json doc = Fixture();
  ASSERT_FALSE(doc["models"][0]["sweeps"][0].contains("residuals"));
  std::vector<MisfitAnalysis> a;
  std::string error;
  ASSERT_TRUE(MisfitFromResultJson(doc.dump(), "x.json", {}, 2.0, &a, &error)) << error;
  ASSERT_EQ(a.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(a[i].sweeps.size(), 2u);
    for (int j = 0; j < 2; ++j) {
      const double fit = doc["models"][i]["sweeps"][j]["rms"];
      EXPECT_NEAR(a[i].sweeps[j].rms, fit, 1e-3 * fit) << a[i].law << " " << a[i].sweeps[j].sweep;
    }
    EXPECT_NEAR(a[i].rms, doc["models"][i]["rms"].get<double>(), 1e-3 * doc["models"][i]["rms"].get<double>());
  }
  EXPECT_TRUE(a[0].within_noise);  // piecewise, rms 1.29
  EXPECT_TRUE(a[0].causes.empty());
  EXPECT_FALSE(a[1].within_noise);  // rebound, rms 13.5
  // The fixture's rubbing bins are those whose pk-pk y reaches twice the 100 um clearance.
  EXPECT_EQ(a[0].worst.size(), 5u);
}

TEST(MisfitFile, BadResidualsNameTheField) {
  nlohmann::json doc = Fixture();
  doc["models"][0]["sweeps"][0]["residuals"] = "none";
  std::string updated, error;
  EXPECT_FALSE(AddRankingToResultJson(doc.dump(), "fit/result.json", {}, &updated, nullptr, &error));
  EXPECT_NE(error.find("fit/result.json"), std::string::npos) << error;
  EXPECT_NE(error.find("models[0] (piecewise).sweeps[0].residuals"), std::string::npos) << error;
  doc["models"][0]["sweeps"][0]["residuals"] = {{"pp_x_um", {1.0, "x"}}};
  EXPECT_FALSE(AddRankingToResultJson(doc.dump(), "fit/result.json", {}, &updated, nullptr, &error));
  EXPECT_NE(error.find("residuals.pp_x_um[1]: not a number"), std::string::npos) << error;
}

}  // namespace
}  // namespace rubid
