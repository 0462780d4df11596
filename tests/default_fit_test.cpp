// End to end, as a lab's CI would run it: the default fit (fits/rk4.toml) on the bundled
// SYNTHETIC measurements, its report, then the fit-quality gate against fits/quality.toml.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace {

namespace fs = std::filesystem;

int RunRubid(const std::string& args, std::string* out) {
  const std::string cmd = "cd " + std::string(RUBID_SOURCE_DIR) + " && " + RUBID_CLI + " " +
                          args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out->append(buf, n);
  const int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(DefaultFit, RecoversTheBundledTruthAndPassesTheGate) {
  const fs::path dir = fs::temp_directory_path() / "rubid_default_fit_test";
  fs::remove_all(dir);
  std::string out;
  ASSERT_EQ(RunRubid("fit --quiet --out " + dir.string(), &out), 0) << out;
  EXPECT_TRUE(fs::exists(dir / "result.json"));
  EXPECT_TRUE(fs::exists(dir / "fit.h5"));
  EXPECT_TRUE(fs::exists(dir / "report.html"));
  EXPECT_NE(out.find("report: "), std::string::npos) << out;
  std::string check;
  EXPECT_EQ(RunRubid("check " + (dir / "result.json").string() + " --thresholds fits/quality.toml",
                &check), 0) << check;
  // No 95 % interval reaches past a bound (the rebound fit's nu sits near its bound nu <= 1).
  std::ifstream is(dir / "result.json");
  const auto doc = nlohmann::json::parse(is);
  for (const auto& m : doc["models"]) {
    for (const auto& [name, p] : m["parameters"].items()) {
      if (!p.is_object() || !p.contains("bounds") || !p["ci95"].is_array()) continue;
      if (name == "beta") continue;  // periodic: no bounds to respect
      EXPECT_GE(p["ci95"][0].get<double>(), p["bounds"][0].get<double>()) << m["law"] << " " << name;
      EXPECT_LE(p["ci95"][1].get<double>(), p["bounds"][1].get<double>()) << m["law"] << " " << name;
    }
  }
}

}  // namespace
