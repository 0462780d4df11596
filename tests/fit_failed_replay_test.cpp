// Issue 6: `rubid fit --free e` on the bundled 0.1 mm store with db held at its 50 um start wrote
// rms 0 while the replays of both sweeps failed. A start whose result cannot be replayed is a
// failed start; a law without a replayable start is not fitted (cost and rms null), not ranked,
// and the quality gate fails on it with the reason.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace {
namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream is(p);
  std::stringstream s;
  s << is.rdbuf();
  return s.str();
}

int Shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The trigger (the plain replay failing in the dead band where the Jet evaluation
// succeeded) is fixed, so this one makes every simulation fail instead: an event budget of 2 a
// revolution, which any rubbing revolution exceeds (a dead-band and a contact crossing each
// way). Every start then fails at its first evaluation; what is checked is what the issue
// asked: no rms 0, not ranked, and the gate failing with the reason (one start: under 1 s).
TEST(FitFailedReplay, IsAFailedLawNotRmsZero) {
  const fs::path dir = fs::temp_directory_path() / ("rubid-failed-replay-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string src = RUBID_SOURCE_DIR;
  std::string config = Slurp(src + "/fits/rk4.toml");
  const std::string key = "[simulation]\n";
  ASSERT_NE(config.find(key), std::string::npos);
  config.replace(config.find(key), key.size(), key + "max_events_per_rev = 2\n");
  { std::ofstream(dir / "fit.toml") << config; }
  const std::string fit = "cd '" + src + "' && " + RUBID_CLI + " fit '" + (dir / "fit.toml").string() +
                          "' --data measurements/rk4_synthetic_d0.1mm.h5 --laws piecewise --free e " +
                          "--set db=50um --starts 1 --threads 1 -q -o '" + (dir / "out").string() +
                          "' > '" + (dir / "fit.out").string() + "' 2>&1";
  const int rc = Shell(fit);
  const auto doc = nlohmann::json::parse(Slurp(dir / "out" / "result.json"));
  const auto& m = doc["models"][0];
  EXPECT_NE(m["starts"][0]["message"].get<std::string>().find("event budget exceeded"),
            std::string::npos)
      << m["starts"][0]["message"];
  EXPECT_EQ(rc, 2) << "written, but the law could not be fitted: " << Slurp(dir / "fit.out");
  EXPECT_EQ(m["fitted"], false);
  EXPECT_TRUE(m["cost"].is_null());
  EXPECT_TRUE(m["rms"].is_null()) << "never rms 0 for residuals that were never computed";
  EXPECT_EQ(m["starts"][0]["status"], "failed");
  EXPECT_NE(m["message"].get<std::string>().find("every start failed"), std::string::npos)
      << m["message"];
  // Not ranked, and listed with the reason.
  EXPECT_TRUE(doc["ranking"].empty());
  EXPECT_TRUE(doc["best"].is_null());
  ASSERT_EQ(doc["ranking_excluded"].size(), 1u);
  EXPECT_NE(doc["ranking_excluded"][0]["reason"].get<std::string>().find("event budget exceeded"),
            std::string::npos)
      << doc["ranking_excluded"][0]["reason"];
  // The gate fails (exit 1, not 2: the result is usable, the fit failed), saying why.
  { std::ofstream(dir / "q.toml") << "law = \"piecewise\"\nmax_rms = 2.0\n"; }
  const std::string check = std::string(RUBID_CLI) + " check '" + (dir / "out" / "result.json").string() +
                            "' --thresholds '" + (dir / "q.toml").string() + "' > '" +
                            (dir / "check.out").string() + "' 2>&1";
  EXPECT_EQ(Shell(check), 1) << Slurp(dir / "check.out");
  EXPECT_NE(Slurp(dir / "check.out").find("FAIL  law: piecewise was not fitted: every start failed"),
            std::string::npos)
      << Slurp(dir / "check.out");
  fs::remove_all(dir);
}

}  // namespace
