// `rubid study` as a user runs it: killed with SIGKILL and started again it resumes and ends
// with the bytes of an uninterrupted run; failed tasks give exit code 3 and their errors; a
// bad study file is refused before any output.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "cli_test_support.h"

extern char** environ;

namespace rubid {
namespace {

namespace fs = std::filesystem;

// Hunt-Crossley contact is integrated numerically: ~0.1 s a task, slow enough to be killed
// in the middle of a study of 16.
const char* kStudy = R"(kind = "sweep"
law = "hunt-crossley"
[speeds]
from_rpm = 1300
to_rpm = 2000
step_rpm = 25
direction = "both"
settle_revs = 20
measure_revs = 12
samples_per_rev = 32
[[grid]]
name = "Kh"
values = ["7e10", "3e10"]
[[grid]]
name = "mu"
values = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35]
)";

int JournalLines(const fs::path& p) {
  std::ifstream in(p);
  int n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

TEST(StudyCli, KilledStudyResumesToTheSameFiles) {
  const fs::path dir = test::TempDir("rubid_study_cli_", "kill");
  std::ofstream(dir / "s.toml") << kStudy;
  const auto whole = test::RunIn(dir, std::string(RUBID_CLI) + " study s.toml -o whole --threads 1");
  ASSERT_EQ(whole.code, 0) << whole.err;

  const std::string out = (dir / "cut").string(), toml = (dir / "s.toml").string();
  const char* argv[] = {RUBID_CLI, "study", toml.c_str(), "-o", out.c_str(), "--threads", "1", "-q", nullptr};
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, RUBID_CLI, nullptr, nullptr, const_cast<char**>(argv), environ), 0);
  const auto t0 = std::chrono::steady_clock::now();
  while (JournalLines(dir / "cut" / "checkpoint") < 4 &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the study ended before it was killed";
  const int journaled = JournalLines(dir / "cut" / "checkpoint") - 1;
  ASSERT_GE(journaled, 3);
  ASSERT_LT(journaled, 16);
  EXPECT_FALSE(fs::exists(dir / "cut" / "results.h5"));

  const auto again = test::RunIn(dir, std::string(RUBID_CLI) + " study s.toml -o cut --threads 2");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.err.find("resumed from the checkpoint: " + std::to_string(journaled) + " of 16"),
            std::string::npos) << again.err;
  EXPECT_EQ(JournalLines(dir / "cut" / "checkpoint"), 17);  // no task journaled twice
  EXPECT_EQ(test::Slurp(dir / "cut" / "results.h5"), test::Slurp(dir / "whole" / "results.h5"));
  EXPECT_EQ(test::Slurp(dir / "cut" / "results.csv"), test::Slurp(dir / "whole" / "results.csv"));
  EXPECT_NE(whole.err.find("16/16 done, 0 failed"), std::string::npos) << whole.err;
}

// Two stores made by rubid synth and one that is not a store: the fits of the two are in the
// results, the third is recorded with the reader's error, and the exit code says some failed.
TEST(StudyCli, FitStudyRecordsABadStoreAndExitsWithThree) {
  const fs::path dir = test::TempDir("rubid_study_cli_", "fit");
  fs::create_directories(dir / "stores");
  for (const char* kc : {"1000k", "3000k"}) {
    const auto r = test::RunIn(dir, std::string(RUBID_CLI) + " synth --clearance 0.1mm --set Kc=" + kc +
                                        " --from 1400 --to 1800 --rate 100 --settle-revs 20 --bin-rpm 25"
                                        " -o stores/Kc" + kc + ".h5");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  std::ofstream(dir / "stores" / "broken.h5") << "not an HDF5 file\n";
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
max_iterations = 5
[uncertainty]
profile = []
)";
  std::ofstream(dir / "fits.toml") << "kind = \"fit\"\nconfig = \"quick.toml\"\ndata = \"stores\"\n";
  const auto r = test::RunIn(dir, std::string(RUBID_CLI) + " study fits.toml -o out --threads 2");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("1 of 3 tasks failed"), std::string::npos) << r.err;
  const std::string csv = test::Slurp(dir / "out" / "results.csv");
  std::istringstream lines(csv);
  std::vector<std::string> rows;
  for (std::string l; std::getline(lines, l);) rows.push_back(l);
  ASSERT_EQ(rows.size(), 4u) << csv;
  EXPECT_NE(rows[0].find("piecewise.Kc_N_per_m"), std::string::npos) << rows[0];
  EXPECT_NE(rows[0].find("piecewise.rms"), std::string::npos) << rows[0];
  // Sorted: Kc1000k, Kc3000k, broken; the broken one failed naming the file.
  EXPECT_NE(rows[1].find("Kc1000k.h5,1,"), std::string::npos) << rows[1];
  EXPECT_NE(rows[2].find("Kc3000k.h5,1,"), std::string::npos) << rows[2];
  EXPECT_NE(rows[3].find("broken.h5,0,"), std::string::npos) << rows[3];
}

TEST(StudyCli, BadStudyFileIsRefusedBeforeAnyOutput) {
  const fs::path dir = test::TempDir("rubid_study_cli_", "bad");
  std::ofstream(dir / "s.toml") << "kind = \"sweep\"\n[speeds]\nstep_rpm = 0\n";
  const auto r = test::RunIn(dir, std::string(RUBID_CLI) + " study s.toml -o out");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("s.toml:2: speeds: step_rpm"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace rubid
