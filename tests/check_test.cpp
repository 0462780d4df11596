// The CI fit-quality gate, through the real rubid program: pass (exit 0), failed thresholds
// each printed with the measured value and the limit (exit 1), unusable thresholds or result
// (exit 2, naming the file and the key).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "rubid/rank/rank.h"
#include "rubid/report/quality.h"
#include "rubid/util/atomic_write.h"

namespace rubid {
namespace {
namespace fs = std::filesystem;

std::string Slurp(const fs::path& path) {
  std::string s, err;
  ReadWholeFile(path.string(), &s, &err);
  return s;
}

class Check : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rubid-check-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    result_ = (dir_ / "result.json").string();
    fs::copy_file(std::string(RUBID_TEST_DATA) + "/report_result.json", result_);
    doc_ = nlohmann::json::parse(Slurp(result_));
    for (const auto& m : doc_["models"]) {
      if (m["law"] == "piecewise") {
        rms_ = m["rms"];
        kc_over_k_ = m["parameters"]["Kc"]["value"].get<double>() / m["parameters"]["k"]["value"].get<double>();
      }
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `rubid check` with the thresholds text; returns the exit code, fills out and err.
  int Run(const std::string& toml, std::string extra = "") {
    const std::string t = (dir_ / "quality.toml").string();
    std::string error;
    EXPECT_TRUE(WriteFileAtomic(t, toml, &error)) << error;
    const std::string cmd = std::string(RUBID_CLI) + " check '" + result_ + "' --thresholds '" + t +
                            "' " + extra + " > '" + (dir_ / "out").string() + "' 2> '" +
                            (dir_ / "err").string() + "'";
    const int status = std::system(cmd.c_str());
    out_ = Slurp(dir_ / "out");
    err_ = Slurp(dir_ / "err");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
  std::string result_, out_, err_;
  nlohmann::json doc_;
  double rms_ = 0, kc_over_k_ = 0;
};

TEST_F(Check, PassingThresholdsExitZero) {
  const int rc = Run(
      "best_law = \"piecewise\"\n"
      "max_rms = " + std::to_string(rms_ * 1.5) + "\n"
      "[parameters]\n"
      "Kc = ['1000k', '4000k']\n"
      "e = ['30um', '42um']\n"
      "mu = [0.05, 0.2]\n"
      "beta = ['-20deg', '20deg']\n");
  EXPECT_EQ(rc, 0) << out_ << err_;
  EXPECT_NE(out_.find("6 passed, 0 failed"), std::string::npos) << out_;
  EXPECT_NE(out_.find("pass  best_law"), std::string::npos) << out_;
  EXPECT_EQ(out_.find("FAIL"), std::string::npos) << out_;
}

TEST_F(Check, EveryFailureIsPrintedWithValueAndLimit) {
  const double limit = rms_ * 0.5;
  const int rc = Run(
      "best_law = \"rebound\"\n"
      "law = \"piecewise\"\n"
      "max_rms = " + std::to_string(limit) + "\n"
      "[parameters]\n"
      "Kc = ['1000k', '1500k']\n"
      "e = ['30um', '42um']\n");
  EXPECT_EQ(rc, 1) << out_ << err_;
  // best law: measured piecewise, expected rebound.
  EXPECT_NE(out_.find("FAIL  best_law: best law piecewise, expected rebound"), std::string::npos) << out_;
  // rms: the measured value and the limit, as numbers.
  EXPECT_NE(out_.find("FAIL  max_rms: rms of piecewise = " + FormatSignificant(rms_) + " > limit " +
                      FormatSignificant(limit)),
            std::string::npos)
      << out_;
  // Kc: value as a multiple of k, against the range.
  EXPECT_NE(out_.find("FAIL  parameters.Kc: Kc of piecewise = " + FormatSignificant(kc_over_k_) +
                      "k outside [1000k, 1500k]"),
            std::string::npos)
      << out_;
  // e passes, and is still reported.
  EXPECT_NE(out_.find("pass  parameters.e"), std::string::npos) << out_;
  EXPECT_NE(out_.find("1 passed, 3 failed"), std::string::npos) << out_;
}

TEST_F(Check, NonIdentifiableParameterFailsItsRange) {
  const int rc = Run("law = \"rebound\"\n[parameters]\nnu = [0.0, 1.0]\n");
  EXPECT_EQ(rc, 1) << out_ << err_;
  EXPECT_NE(out_.find("FAIL  parameters.nu: nu of rebound"), std::string::npos) << out_;
  EXPECT_NE(out_.find("NOT identifiable"), std::string::npos) << out_;
  // ... while expecting it to be flagged passes.
  EXPECT_EQ(Run("law = \"rebound\"\nexpect_unidentifiable = [\"nu\"]\n"), 0) << out_ << err_;
  EXPECT_EQ(Run("law = \"rebound\"\nexpect_unidentifiable = [\"mu\"]\n"), 1) << out_ << err_;
  EXPECT_NE(out_.find("expected the fit to flag it"), std::string::npos) << out_;
}

TEST_F(Check, HeldOutRmsIsChecked) {
  for (auto& m : doc_["models"]) m["heldout_rms"] = m["law"] == "piecewise" ? 2.5 : 9.0;
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, doc_.dump(), &error));
  EXPECT_EQ(Run("max_heldout_rms = 3.0\n"), 0) << out_ << err_;
  EXPECT_EQ(Run("max_heldout_rms = 2.0\n"), 1) << out_ << err_;
  EXPECT_NE(out_.find("held-out rms of piecewise = 2.50 > limit 2.00"), std::string::npos) << out_;
}

TEST_F(Check, BadThresholdFilesExitTwoNamingFileAndKey) {
  const std::string file = (dir_ / "quality.toml").string();
  EXPECT_EQ(Run("best_law = \"piecewise\"\nmax_rsm = 2.0\n"), 2);
  EXPECT_NE(err_.find(file), std::string::npos) << err_;
  EXPECT_NE(err_.find("unknown key 'max_rsm'"), std::string::npos) << err_;

  EXPECT_EQ(Run("[parameters]\nKc = ['1000rpm', '4000k']\n"), 2);
  EXPECT_NE(err_.find("parameters.Kc"), std::string::npos) << err_;
  EXPECT_NE(err_.find("rpm"), std::string::npos) << err_;

  EXPECT_EQ(Run("[parameters]\ne = ['42um', '30um']\n"), 2);
  EXPECT_NE(err_.find("lower bound above upper bound"), std::string::npos) << err_;

  EXPECT_EQ(Run("[parameters]\nKcc = ['1k', '2k']\n"), 2);
  EXPECT_NE(err_.find("parameters.Kcc"), std::string::npos) << err_;

  EXPECT_EQ(Run("best_law = \"elastic\"\n"), 2);
  EXPECT_NE(err_.find("unknown law 'elastic'"), std::string::npos) << err_;

  EXPECT_EQ(Run("max_rms = \"small\"\n"), 2);
  EXPECT_NE(err_.find("'max_rms' must be a number"), std::string::npos) << err_;

  EXPECT_EQ(Run("max_rms = [1.0\n"), 2);  // TOML syntax error
  EXPECT_NE(err_.find("quality.toml"), std::string::npos) << err_;

  EXPECT_EQ(Run("# nothing\n"), 2);
  EXPECT_NE(err_.find("no thresholds set"), std::string::npos) << err_;
}

TEST_F(Check, MissingResultFieldsExitTwo) {
  // No held-out sweeps in the fixture: a held-out threshold cannot be checked.
  EXPECT_EQ(Run("max_heldout_rms = 2.0\n"), 2);
  EXPECT_NE(err_.find(result_), std::string::npos) << err_;
  EXPECT_NE(err_.find("heldout_rms"), std::string::npos) << err_;
  // A parameter the law does not have.
  EXPECT_EQ(Run("law = \"piecewise\"\n[parameters]\nnu = [0.0, 1.0]\n"), 2);
  EXPECT_NE(err_.find("no parameter \"nu\""), std::string::npos) << err_;
  // A law that was not fitted.
  EXPECT_EQ(Run("law = \"hunt-crossley\"\nmax_rms = 2.0\n"), 2);
  EXPECT_NE(err_.find("hunt-crossley"), std::string::npos) << err_;
  // A result without the fields the ranking needs.
  doc_["models"][0].erase("cost");
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, doc_.dump(), &error));
  EXPECT_EQ(Run("best_law = \"piecewise\"\n"), 2);
  EXPECT_NE(err_.find("cost"), std::string::npos) << err_;
  // No result file at all.
  fs::remove(result_);
  EXPECT_EQ(Run("best_law = \"piecewise\"\n"), 2);
  EXPECT_NE(err_.find("result.json"), std::string::npos) << err_;
}

// A law in the result that was not fitted is a failed gate with the fit's reason (exit 1), not
// an unusable result.
TEST_F(Check, LawThatWasNotFittedFailsWithTheReason) {
  for (auto& m : doc_["models"]) {
    if (m["law"] != "piecewise") continue;
    m["fitted"] = false;
    m["cost"] = nullptr;
    m["rms"] = nullptr;
    m["message"] = "every start failed; the first: the replay at its result failed: sweep 'x'";
  }
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, doc_.dump(), &error));
  EXPECT_EQ(Run("law = \"piecewise\"\nmax_rms = 2.0\n"), 1) << out_ << err_;
  EXPECT_NE(out_.find("FAIL  law: piecewise was not fitted: every start failed; the first: the "
                      "replay at its result failed"),
            std::string::npos)
      << out_;
}

// With a profile-likelihood interval the profile decides identifiability: bounded passes (and
// is printed), an open end fails whatever the Wald interval says.
TEST_F(Check, ProfileIntervalDecidesIdentifiability) {
  auto set_profile = [&](const nlohmann::json& ci) {
    for (auto& m : doc_["models"]) {
      if (m["law"] != "piecewise") continue;
      const double kc = m["parameters"]["Kc"]["value"];
      m["parameters"]["Kc"]["profile"] = {{"ok", true}, {"ci95", ci}, {"threshold", 3.84},
                                          {"message", ci[1].is_null() ? "upper end reached its upper bound" : ""},
                                          {"points", nlohmann::json::array({{{"value", kc}}})}};
    }
    std::string error;
    ASSERT_TRUE(WriteFileAtomic(result_, doc_.dump(), &error));
  };
  const double k = 35000.0;
  set_profile(nlohmann::json::array({0.9 * kc_over_k_ * k, 1.1 * kc_over_k_ * k}));
  EXPECT_EQ(Run("law = \"piecewise\"\n[parameters]\nKc = ['100k', '40000k']\n"), 0) << out_ << err_;
  EXPECT_NE(out_.find("; profile 95 % ["), std::string::npos) << out_;
  set_profile(nlohmann::json::array({0.9 * kc_over_k_ * k, nullptr}));
  EXPECT_EQ(Run("law = \"piecewise\"\n[parameters]\nKc = ['100k', '40000k']\n"), 1) << out_ << err_;
  EXPECT_NE(out_.find("NOT identifiable (profile-likelihood interval ["), std::string::npos) << out_;
  EXPECT_NE(out_.find("open]"), std::string::npos) << out_;
  EXPECT_NE(out_.find("upper end reached its upper bound"), std::string::npos) << out_;
}

TEST_F(Check, MissingThresholdFileExitsTwo) {
  const std::string cmd = std::string(RUBID_CLI) + " check '" + result_ + "' --thresholds '" +
                          (dir_ / "absent.toml").string() + "' 2> '" + (dir_ / "err").string() + "'";
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(Slurp(dir_ / "err").find("absent.toml"), std::string::npos) << Slurp(dir_ / "err");
}

TEST(QualityFile, ProjectThresholdsParse) {
  QualityThresholds t;
  std::string error;
  ASSERT_TRUE(ReadQualityThresholds(std::string(RUBID_SOURCE_DIR) + "/fits/quality.toml", &t, &error))
      << error;
  ASSERT_TRUE(t.best_law.has_value());
  EXPECT_EQ(*t.best_law, "piecewise");  // the paper's finding
  EXPECT_TRUE(t.max_rms.has_value());
  EXPECT_FALSE(t.parameters.empty());
}

}  // namespace
}  // namespace rubid

namespace rubid {
namespace {

// The pipeline end to end on a bundled store, kept small (one law, one free parameter, one
// start, ~6 s): rubid fit ranks into result.json, writes the report and prints its path;
// rubid check then passes and fails the real result. (tests/default_fit_test.cpp runs the
// default fit against fits/quality.toml.)
TEST(Pipeline, FitRanksReportsAndIsGated) {
  const fs::path dir = fs::temp_directory_path() / ("rubid-pipeline-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string src = RUBID_SOURCE_DIR;
  const std::string fit = "cd '" + src + "' && " + RUBID_CLI + " fit fits/rk4.toml --data " +
                          "measurements/rk4_synthetic_d0.1mm.h5 --laws piecewise --free e " +
                          "--set db=20um beta=30deg " +
                          "--starts 1 --threads 1 -q -o '" + dir.string() + "' > '" + dir.string() +
                          ".out' 2> '" + dir.string() + ".err'";
  const int status = std::system(fit.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << Slurp(dir.string() + ".err");
  // The output names the report (the main job prints it).
  const std::string out = Slurp(dir.string() + ".out");
  EXPECT_NE(out.find("report: " + (dir / "report.html").string() + "\n"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir / "report.md"));
  EXPECT_TRUE(fs::exists(dir / "plots" / "pkpk-1.svg"));
  const auto doc = nlohmann::json::parse(Slurp(dir / "result.json"));
  EXPECT_EQ(doc["best"], "piecewise");
  ASSERT_EQ(doc["ranking"].size(), 1u);
  const double rms = doc["models"][0]["rms"];
  EXPECT_DOUBLE_EQ(doc["ranking"][0]["rms"].get<double>(), rms);

  std::string error;
  const std::string toml = (dir / "q.toml").string();
  ASSERT_TRUE(WriteFileAtomic(toml, "best_law = \"piecewise\"\nmax_rms = " + std::to_string(rms * 1.01) +
                                        "\n[parameters]\ne = ['30um', '42um']\n", &error));
  const std::string check = std::string(RUBID_CLI) + " check '" + (dir / "result.json").string() +
                            "' --thresholds '" + toml + "' > /dev/null 2>&1";
  const int st = std::system(check.c_str());
  EXPECT_EQ(WEXITSTATUS(st), 0);
  ASSERT_TRUE(WriteFileAtomic(toml, "max_rms = " + std::to_string(rms * 0.99) + "\n", &error));
  EXPECT_EQ(WEXITSTATUS(std::system(check.c_str())), 1);
  fs::remove_all(dir);
  fs::remove(dir.string() + ".out");
  fs::remove(dir.string() + ".err");
}

}  // namespace
}  // namespace rubid
