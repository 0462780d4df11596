// result.json's one reader (rubid/fit/result_json.h): its rule for missing fields, and the same
// ranking and report from a run in memory as from its file.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "rubid/fit/output.h"
#include "rubid/fit/result_json.h"
#include "rubid/rank/result_file.h"
#include "rubid/report/fit_summary.h"
#include "rubid/report/report.h"
#include "rubid/util/atomic_write.h"

namespace rubid {
namespace {
namespace fs = std::filesystem;

std::string Fixture() {
  std::string text, error;
  EXPECT_TRUE(ReadWholeFile(std::string(RUBID_TEST_DATA) + "/report_result.json", &text, &error)) << error;
  return text;
}

// Every reader of the file (the result reader, the report's, the ranking) refuses the document
// with the same error, naming the file and the field.
void ExpectRefusedNaming(const nlohmann::json& doc, const std::string& where, const std::string& field) {
  const std::string source = "fit/result.json";
  FitResult result;
  std::string error;
  EXPECT_FALSE(ParseFitResult(doc.dump(), source, &result, &error));
  EXPECT_NE(error.find(source), std::string::npos) << error;
  EXPECT_NE(error.find(where), std::string::npos) << error;
  EXPECT_NE(error.find("\"" + field + "\" missing"), std::string::npos) << error;
  FitSummary summary;
  std::string report_error;
  EXPECT_FALSE(ParseFitSummary(doc.dump(), source, &summary, &report_error));
  EXPECT_EQ(report_error, error);
  std::string updated, rank_error;
  EXPECT_FALSE(AddRankingToResultJson(doc.dump(), source, {}, &updated, nullptr, &rank_error));
  EXPECT_EQ(rank_error, error);
}

TEST(ResultJson, MissingRequiredFieldIsAnErrorNamingTheFileAndTheField) {
  const nlohmann::json fixture = nlohmann::json::parse(Fixture());
  for (const char* field : {"n_residuals", "n_parameters", "cost"}) {
    nlohmann::json doc = fixture;
    doc["models"][1].erase(field);
    ExpectRefusedNaming(doc, "models[1] (rebound)", field);
  }
  nlohmann::json doc = fixture;
  doc["sweeps"][0].erase("clearance_m");
  ExpectRefusedNaming(doc, "sweeps[0]", "clearance_m");
  doc = fixture;
  doc["models"][0]["sweeps"][0].erase("name");
  ExpectRefusedNaming(doc, "models[0] (piecewise).sweeps[0]", "name");
}

TEST(ResultJson, MissingOptionalFieldTakesItsDefault) {
  nlohmann::json doc = nlohmann::json::parse(Fixture());
  nlohmann::json& m = doc["models"][0];
  m.erase("rms");
  m.erase("converged");
  m.erase("heldout_rms");
  doc["sweeps"][0].erase("direction");
  FitResult r;
  std::string error;
  ASSERT_TRUE(ParseFitResult(doc.dump(), "x.json", &r, &error)) << error;
  const LawSummary& law = r.laws[0];
  EXPECT_DOUBLE_EQ(law.rms, std::sqrt(2 * m["cost"].get<double>() / m["n_residuals"].get<int>()));
  EXPECT_TRUE(law.converged);
  EXPECT_FALSE(law.heldout_rms);
  EXPECT_EQ(r.sweeps[0].direction, "up");
  EXPECT_EQ(r.ranked_by, "rms");
  EXPECT_FALSE(r.within_noise_rms);
  // A law whose every start failed needs nothing but its name and the null cost.
  doc["models"].push_back({{"law", "hunt-crossley"}, {"cost", nullptr}, {"message", "no start"}});
  ASSERT_TRUE(ParseFitResult(doc.dump(), "x.json", &r, &error)) << error;
  EXPECT_FALSE(r.laws.back().fitted);
  EXPECT_EQ(r.laws.back().Exclusion(), "no successful start (cost is null): no start");
}

// Two laws fitted to one sweep of 12 bins, made by hand: the piecewise law within the noise,
// the rebound law off by 4 sigma in the first bins (a start-state pattern).
FitRun HandMadeRun() {
  FitRun run;
  run.data_files = {"rig.h5"};
  FitSweep s;
  s.file = "rig.h5";
  s.name = "d100_up";
  s.clearance_m = 100e-6;
  s.noise_m = 0.5e-6;
  const int n_bins = 12;
  for (int b = 0; b < n_bins; ++b) {
    Features f;
    f.speed_rpm = 1000 + 100 * b;
    f.n_revs = 20;
    f.pp_x = (40 + 5 * b) * 1e-6;
    f.pp_y = (50 + 6 * b) * 1e-6;
    f.phase_1x_x = 10.0 * b;
    s.measured.push_back(f);
    s.bins.push_back({b});
  }
  run.fitted = {s};
  const ContactLaw laws[] = {ContactLaw::kPiecewiseLinear, ContactLaw::kRebound};
  for (int i = 0; i < 2; ++i) {
    LawFit f;
    f.law = laws[i];
    f.ok = true;
    f.converged = true;
    f.free_names = {"e"};
    ParameterEstimate e;
    e.name = "e";
    e.unit = "m";
    e.free = true;
    e.identifiable = true;
    e.value = 36e-6 + i * 1e-6;
    e.std_error = 1e-6;
    e.ci_lower = e.value - 2e-6;
    e.ci_upper = e.value + 2e-6;
    e.lower = 5e-6;
    e.upper = 200e-6;
    f.parameters = {e};
    SweepFit sf;
    sf.name = s.name;
    sf.ok = true;
    sf.fitted = s.measured;
    double sum = 0;
    for (int b = 0; b < n_bins; ++b) {
      for (int k = 0; k < 2; ++k) {
        const double r = (b % 2 ? 0.8 : -0.9) + (i == 1 && b < 3 ? 4.0 : 0.0);
        sf.residuals.push_back(r);
        sum += r * r;
      }
      sf.fitted[b].pp_x += sf.residuals[2 * b] * 1.5e-6;
      sf.fitted[b].pp_y += sf.residuals[2 * b + 1] * 1.5e-6;
    }
    f.n_residuals = static_cast<int>(sf.residuals.size());
    f.n_parameters = 1;
    f.rms = sf.rms = std::sqrt(sum / f.n_residuals);
    f.cost = 0.5 * sum;
    sf.feature_rms = {1.0, 1.1};
    f.sweeps = {sf};
    run.laws.push_back(f);
  }
  return run;
}

class ResultInMemory : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rubid-result-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "file");
    fs::create_directories(dir_ / "memory");
    path_ = (dir_ / "file" / "result.json").string();
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string path_;
};

TEST_F(ResultInMemory, RankInMemoryEqualsRankThroughTheFile) {
  const FitRun run = HandMadeRun();
  std::string error;
  Ranking memory, file;
  ASSERT_TRUE(RankFitRun(run, RankOptions{}, &memory, &error)) << error;
  ASSERT_TRUE(WriteResultJson(path_, run, &error)) << error;
  ASSERT_TRUE(RankResultFile(path_, RankOptions{}, &file, &error)) << error;
  ASSERT_EQ(memory.entries.size(), 2u);
  ASSERT_EQ(file.entries.size(), memory.entries.size());
  EXPECT_EQ(memory.best, "piecewise");
  EXPECT_EQ(memory.best, file.best);
  EXPECT_EQ(memory.verdict, file.verdict);
  EXPECT_EQ(memory.quality, file.quality);
  for (std::size_t i = 0; i < memory.entries.size(); ++i) {
    const RankEntry &a = memory.entries[i], &b = file.entries[i];
    EXPECT_EQ(a.law, b.law);
    EXPECT_EQ(a.rank, b.rank);
    EXPECT_EQ(a.rms, b.rms);
    EXPECT_EQ(a.aic, b.aic);
    EXPECT_EQ(a.bic, b.bic);
    EXPECT_EQ(a.akaike_weight, b.akaike_weight);
    EXPECT_EQ(a.n_residuals, b.n_residuals);
    EXPECT_EQ(a.n_parameters, b.n_parameters);
  }
  ASSERT_EQ(memory.misfit.size(), 2u);
  ASSERT_EQ(file.misfit.size(), memory.misfit.size());
  for (std::size_t i = 0; i < memory.misfit.size(); ++i) {
    EXPECT_EQ(MisfitSummary(memory.misfit[i], ""), MisfitSummary(file.misfit[i], ""));
    EXPECT_EQ(memory.misfit[i].rms, file.misfit[i].rms);
    EXPECT_EQ(memory.misfit[i].causes.size(), file.misfit[i].causes.size());
  }
}

TEST_F(ResultInMemory, ReportInMemoryEqualsReportThroughTheFile) {
  const FitRun run = HandMadeRun();
  std::string error;
  ASSERT_TRUE(WriteResultJson(path_, run, &error)) << error;
  ASSERT_TRUE(RankResultFile(path_, RankOptions{}, nullptr, &error)) << error;
  ReportFiles from_file, from_memory;
  ASSERT_TRUE(WriteReportForResultFile(path_, ReportOptions{}, &from_file, &error)) << error;
  ASSERT_TRUE(WriteReportForRun(run, (dir_ / "memory").string(), ReportOptions{}, &from_memory, &error)) << error;
  std::string a, b;
  ASSERT_TRUE(ReadWholeFile(from_file.markdown, &a, &error)) << error;
  ASSERT_TRUE(ReadWholeFile(from_memory.markdown, &b, &error)) << error;
  EXPECT_NE(a.find("piecewise"), std::string::npos);
  EXPECT_EQ(a, b);
  ASSERT_TRUE(ReadWholeFile(from_file.html, &a, &error)) << error;
  ASSERT_TRUE(ReadWholeFile(from_memory.html, &b, &error)) << error;
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace rubid
