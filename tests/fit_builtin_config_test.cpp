// `rubid fit` from any folder: the default configuration is built into the program,
// `--print-config` prints it, outside the rubid folder `--data` is fitted with it, and a config's
// blocks for laws not fitted are noted, not refused. The real binary, run from a temporary folder.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli_test_support.h"
#include "rubid/fit/config.h"

namespace rubid {
namespace {

namespace fs = std::filesystem;

using CliRun = test::ShellRun;
using test::Slurp;

class FitBuiltinConfig : public ::testing::Test {
 protected:
  // A folder outside the repository with a small synthetic store (one run-up, 8 bins: 0.1 s).
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("rubid_fit_builtin_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const CliRun r = Rubid("synth --clearance 0.1mm --from 1500 --to 1700 --rate 50 --bin-rpm 25 "
                           "--samples-per-rev 32 --settle-revs 10 --rtol 1e-6 --name up -o small.h5");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static CliRun Rubid(const std::string& args) {
    return test::RunIn(dir_, std::string("'") + RUBID_CLI + "' " + args);
  }
  static fs::path dir_;
};
fs::path FitBuiltinConfig::dir_;

TEST_F(FitBuiltinConfig, TheTestFolderIsOutsideTheRepository) {
  // Else the tests below would find fits/rk4.toml and prove nothing.
  EXPECT_FALSE(fs::exists(dir_ / "fits" / "rk4.toml"));
  const std::string rel = fs::relative(dir_, RUBID_SOURCE_DIR).string();
  EXPECT_EQ(rel.rfind("..", 0), 0u) << rel;
}

TEST_F(FitBuiltinConfig, PrintConfigParsesBackToTheDefault) {
  const CliRun r = Rubid("fit --print-config");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out == std::string(BuiltinFitConfigText()));
  std::ofstream(dir_ / "printed.toml") << r.out;
  FitConfig printed, builtin;
  std::string why;
  ASSERT_TRUE(LoadFitConfig((dir_ / "printed.toml").string(), &printed, &why)) << why;
  ASSERT_TRUE(LoadBuiltinFitConfig(&builtin, &why)) << why;
  EXPECT_EQ(printed.laws, builtin.laws);
  EXPECT_EQ(printed.free, builtin.free);
  EXPECT_EQ(printed.starts, builtin.starts);
  EXPECT_EQ(printed.loss, builtin.loss);
  EXPECT_EQ(printed.loss_scale, builtin.loss_scale);
  EXPECT_EQ(printed.forward.settle_revs, builtin.forward.settle_revs);
  EXPECT_EQ(printed.uncertainty.profile, builtin.uncertainty.profile);
  ASSERT_EQ(printed.features.size(), builtin.features.size());
  for (size_t i = 0; i < printed.features.size(); ++i) {
    EXPECT_EQ(printed.features[i].name, builtin.features[i].name);
    EXPECT_EQ(printed.features[i].floor, builtin.features[i].floor);
  }
  for (const auto& [name, p] : builtin.parameters) {
    const ParameterSetting& q = printed.parameters.at(name);
    EXPECT_EQ(q.value, p.value) << name;
    EXPECT_EQ(q.lower, p.lower) << name;
    EXPECT_EQ(q.upper, p.upper) << name;
  }
  EXPECT_GT(builtin.parameters.at("Kc").value.value_or(0), 0);  // "2000k" was read
}

TEST_F(FitBuiltinConfig, DataOutsideTheRepositoryIsFittedWithTheBuiltinDefault) {
  const CliRun r = Rubid("fit --data small.h5 --laws rebound --starts 1 --quiet -o out");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  ASSERT_TRUE(fs::exists(dir_ / "out" / "result.json"));
  const std::string json = Slurp(dir_ / "out" / "result.json");
  EXPECT_NE(json.find("built-in fits/rk4.toml"), std::string::npos) << "the config is named";
  EXPECT_NE(json.find("small.h5"), std::string::npos);
  EXPECT_NE(r.err.find("note: [parameters.Kc] ignored"), std::string::npos) << r.err;
}

TEST_F(FitBuiltinConfig, PrintedConfigWithDataRunsAndNotesUnusedBlocks) {
  // The path: print, then fit the printed file with --data and another law.
  const std::string print = "cd '" + dir_.string() + "' && '" + RUBID_CLI +
                            "' fit --print-config > my.toml";
  ASSERT_EQ(std::system(print.c_str()), 0);
  ASSERT_TRUE(Slurp(dir_ / "my.toml") == std::string(BuiltinFitConfigText()));
  const CliRun r = Rubid("fit my.toml --data small.h5 --laws piecewise --starts 1 --quiet "
                         "--no-report -o out_pw");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "out_pw" / "result.json"));
  EXPECT_NE(r.err.find("note: [parameters.nu] ignored: the fitted law (piecewise) does not have nu"),
            std::string::npos) << r.err;
}

TEST_F(FitBuiltinConfig, NoDataAndNoConfigIsAClearError) {
  const CliRun r = Rubid("fit");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--data"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("CONFIG"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace rubid
