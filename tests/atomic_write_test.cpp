// Every writer goes through a temporary file in the target's folder, renamed on success: a real
// `rubid` killed (SIGKILL) half-way through writing leaves the previous file intact, at most one
// temporary of its own, and the next successful run replaces the target and removes it.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "measurement_fixtures.h"
#include "rubid/measurements/store.h"

extern char** environ;

namespace rubid {
namespace {

namespace fs = std::filesystem;
using testing::MakeSynthetic;
using testing::SyntheticSpec;
using testing::TempDir;
using testing::WriteCsv;
using testing::WriteText;

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

int RunRubid(const std::string& args) {
  const int status = std::system((std::string(RUBID_CLI) + " " + args + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Files of the folder whose names start with the prefix.
std::vector<fs::path> Matching(const fs::path& dir, const std::string& prefix) {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind(prefix, 0) == 0) v.push_back(e.path());
  return v;
}

struct Killed {
  bool killed_while_writing = false;  // the temporary existed with bytes in it at the kill
  bool exited_first = false;          // the run finished before it could be killed
  pid_t pid = 0;
};

// Starts `rubid args`, waits until a temporary of its own (a name starting with temp_prefix, in
// which PID stands for the child's process id) holds at least min_bytes (min_bytes < 0: until
// the deadline only), then kills it with SIGKILL.
Killed StartAndKill(const std::vector<std::string>& args, const fs::path& dir,
                    const std::string& temp_prefix, long min_bytes, double kill_after_s = 60) {
  std::vector<std::string> argv_s = {RUBID_CLI};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  Killed k;
  EXPECT_EQ(posix_spawn(&k.pid, argv[0], &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  const std::string own = temp_prefix.substr(0, temp_prefix.find("PID")) +
                          (temp_prefix.find("PID") == std::string::npos ? "" : std::to_string(k.pid) +
                                                   temp_prefix.substr(temp_prefix.find("PID") + 3));
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  for (;;) {
    if (waitpid(k.pid, &status, WNOHANG) == k.pid) {
      k.exited_first = true;
      return k;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    bool writing = false;
    if (min_bytes >= 0) {
      for (const fs::path& p : Matching(dir, own)) {
        std::error_code ec;
        const auto size = fs::file_size(p, ec);
        if (!ec && static_cast<long>(size) >= min_bytes) writing = true;
      }
    }
    if (writing || s > kill_after_s) {
      kill(k.pid, SIGKILL);
      waitpid(k.pid, &status, 0);
      EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
      k.killed_while_writing = writing;
      return k;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(300));
  }
}

// The CLI's CSV writer (AtomicWrite): rubid simulate with a few hundred thousand rows.
TEST(AtomicWrite, KilledSimulateLeavesPreviousCsvIntact) {
  TempDir dir;
  const std::string out = dir.File("run.csv");
  const std::string previous = "time_s,theta_rad,x_um,y_um,vx_m_s,vy_m_s\n0,0,1,2,3,4\n";
  WriteText(out, previous);
  Killed k;
  for (int revs : {1500, 6000}) {  // more rows if the machine wrote the first faster than we looked
    k = StartAndKill({"simulate", "--rpm", "1600", "--revs", std::to_string(revs),
                      "--samples-per-rev", "256", "-o", out},
                     dir.path(), ".~run.csv.PID", 4096);
    if (!k.exited_first) break;
    WriteText(out, previous);
  }
  ASSERT_TRUE(k.killed_while_writing) << "the writer finished before it could be killed";
  EXPECT_EQ(Slurp(out), previous);
  const auto temps = Matching(dir.path(), ".~run.csv.");
  ASSERT_EQ(temps.size(), 1u);
  EXPECT_EQ(temps[0].filename().string().rfind(".~run.csv." + std::to_string(k.pid) + ".", 0), 0u)
      << temps[0];

  ASSERT_EQ(RunRubid("simulate --rpm 1600 --revs 2 --samples-per-rev 16 -o " + out), 0);
  const std::string now = Slurp(out);
  EXPECT_NE(now, previous);
  EXPECT_EQ(std::count(now.begin(), now.end(), '\n'), 1 + 2 * 16 + 1);
  EXPECT_TRUE(Matching(dir.path(), ".~run.csv.").empty()) << "the killed run's temporary stays";
}

// Killed before it writes anything (mid-simulation): the target untouched, no temporary at all.
TEST(AtomicWrite, KilledSweepBeforeWritingLeavesNothing) {
  TempDir dir;
  const std::string out = dir.File("sweep.csv");
  WriteText(out, "previous\n");
  // Up and down by 1 rpm with 1000 settling revolutions: about 4 s (the closed form did the
  // up-sweep with 100 in 0.47 s, too close to the kill).
  const Killed k = StartAndKill({"sweep", "--from", "1000", "--to", "2200", "--step", "1",
                                 "--direction", "both", "--settle-revs", "1000", "-o", out},
                                dir.path(), ".~sweep.csv.PID", -1, 0.5);
  ASSERT_FALSE(k.exited_first);
  EXPECT_EQ(Slurp(out), "previous\n");
  EXPECT_EQ(dir.List(), std::vector<std::string>{"sweep.csv"});
}

// The fit (minutes on the bundled data) killed half-way: the previous result folder untouched.
TEST(AtomicWrite, KilledFitLeavesPreviousResultIntact) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  fs::create_directories(out);
  const std::vector<std::pair<std::string, std::string>> previous = {
      {"result.json", "{\"previous\": true}\n"}, {"fit.h5", "previous fit"}, {"report.html", "<p>old</p>"}};
  for (const auto& [name, text] : previous) WriteText((out / name).string(), text);
  const Killed k = StartAndKill({"fit", std::string(RUBID_SOURCE_DIR) + "/fits/rk4.toml", "--quiet",
                                 "-o", out.string()},
                                out, ".~", -1, 3.0);
  ASSERT_FALSE(k.exited_first) << "the fit ended within 3 s";
  for (const auto& [name, text] : previous) EXPECT_EQ(Slurp((out / name).string()), text) << name;
  EXPECT_EQ(Matching(out, "").size(), previous.size()) << "no partial or temporary files";
}

SyntheticSpec LongRecord(double seconds) {
  SyntheticSpec s;
  s.rpm0 = 1200.0;
  s.rate_rpm_per_s = 400.0 / seconds;
  s.duration_s = seconds;
  s.sample_rate_hz = 2560.0;
  s.noise_m = 0.5e-6;
  return s;
}

// The measurement store's writer: rubid import (new store and --append) killed while its
// temporary HDF5 file is being written.
TEST(AtomicWrite, KilledImportLeavesPreviousStoreIntact) {
  TempDir dir;
  const std::string small = dir.File("small.csv"), big = dir.File("big.csv");
  WriteCsv(MakeSynthetic(LongRecord(4)), small);
  const std::string store = dir.File("m.h5");
  const std::string opts = " --clearance 0.1mm --direction up";
  ASSERT_EQ(RunRubid("import " + small + opts + " -o " + store), 0);
  const std::string previous = Slurp(store);

  for (const bool append : {false, true}) {
    SCOPED_TRACE(append ? "--append" : "new store");
    Killed k;
    for (double seconds : {150.0, 600.0}) {
      WriteCsv(MakeSynthetic(LongRecord(seconds)), big);
      std::vector<std::string> args = {"import", big, "--clearance", "0.1mm", "--direction", "up",
                                       "-o", store};
      if (append) args.push_back("--append");
      k = StartAndKill(args, dir.path(), ".~m.h5.PID.", 1);
      if (!k.exited_first) break;
      ASSERT_EQ(RunRubid("import " + small + opts + " -o " + store), 0);  // back to before
    }
    ASSERT_TRUE(k.killed_while_writing) << "the import finished before it could be killed";
    EXPECT_EQ(Slurp(store), previous);
    std::vector<Sweep> sweeps;
    std::string error;
    ASSERT_TRUE(ReadStore(store, false, &sweeps, &error)) << error;
    ASSERT_EQ(sweeps.size(), 1u);
    EXPECT_EQ(sweeps[0].info.name, "small");
    // One temporary per killed run (this one's and, for --append, the first run's).
    EXPECT_EQ(Matching(dir.path(), ".~m.h5." + std::to_string(k.pid) + ".").size(), 1u);
    EXPECT_EQ(Matching(dir.path(), ".~m.h5.").size(), append ? 2u : 1u);
  }

  // A later successful run replaces the target (and clears the killed runs' temporaries).
  ASSERT_EQ(RunRubid("import " + small + opts + " --name again --append -o " + store), 0);
  std::vector<Sweep> sweeps;
  std::string error;
  ASSERT_TRUE(ReadStore(store, false, &sweeps, &error)) << error;
  EXPECT_EQ(sweeps.size(), 2u);
  EXPECT_TRUE(Matching(dir.path(), ".~m.h5.").empty());
}

}  // namespace
}  // namespace rubid
