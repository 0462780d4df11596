// Out-of-range and contradictory settings of the real `rubid` program are refused before any
// work starts, each with its own message: non-zero exit, no output file, and quickly (the sweeps
// here would simulate for a long time if they started).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "measurement_fixtures.h"

namespace rubid {
namespace {

using testing::MakeSynthetic;
using testing::SyntheticSpec;
using testing::TempDir;
using testing::WriteCsv;

struct Refusal {
  std::string args;    // after the subcommand; OUT stands for the output path
  std::string expect;  // in stderr
};

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  for (auto p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
    s.replace(p, from.size(), to);
  return s;
}

void ExpectRefused(const std::string& command, const std::vector<Refusal>& cases,
                   const std::string& input = "") {
  for (const Refusal& c : cases) {
    TempDir dir;
    std::vector<std::string> before;
    if (!input.empty()) std::filesystem::copy_file(input, dir.File("rec.csv"));
    before = dir.List();
    std::string args = Replace(c.args, "OUT", dir.File("out.csv"));
    args = Replace(args, "DIR", dir.path().string());
    args = Replace(args, "CSV", dir.File("rec.csv"));
    const std::string err = dir.path().string() + ".err";
    const auto t0 = std::chrono::steady_clock::now();
    const int status = std::system(
        (std::string(RUBID_CLI) + " " + command + " " + args + " >/dev/null 2>" + err).c_str());
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string msg = Slurp(err);
    std::filesystem::remove(err);
    SCOPED_TRACE(command + " " + c.args);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "stderr: " << msg;
    EXPECT_EQ(dir.List(), before) << "output or temporary left behind";
    EXPECT_LT(s, 10.0) << "refused only after work";
  }
}

// Defaults of `rubid sweep` (1000-2200 rpm in 10 rpm steps, 100 settling revolutions) take many
// seconds: a refusal that came after the simulation would show in the time.
TEST(CliRefusal, Sweep) {
  ExpectRefused("sweep", {
      {"--step 0 -o OUT", "--step 0: must be > 0 rpm"},
      {"--step -10 -o OUT", "--step -10: must be > 0 rpm"},
      {"--measure-revs 0 -o OUT", "--measure-revs 0: must be >= 1"},
      {"--settle-revs -1 -o OUT", "--settle-revs -1: must be >= 0"},
      {"--from 0 -o OUT", "--from 0: must be a finite speed > 0 rpm"},
      {"--to -100 -o OUT", "--to -100: must be a finite speed > 0 rpm"},
      {"--from nan -o OUT", "--from nan: must be a finite speed"},
      {"--samples-per-rev 4 -o OUT", "--samples-per-rev 4: must be in [8, 4096]"},
      {"--threads 0 -o OUT", "--threads 0: must be >= 1"},
      {"--rtol 0.5 -o OUT", "--rtol 0.5: rtol must lie in"},
      {"--ramp -10 -o OUT", "--ramp -10: must be a rate > 0 rpm/s"},
      {"--ramp 10 --step 5 -o OUT", "--ramp and --step: a sweep is either continuous or stepped"},
      {"--ramp 10 --from 1500 --to 1500 -o OUT", "--ramp: --from and --to must differ"},
      {"--ramp 10 --bin-rpm 0 -o OUT", "--bin-rpm 0: must be > 0 rpm"},
      {"--ramp 1e-6 -o OUT", "revolutions (more than 1e7"},
      {"--step 1e-6 -o OUT", "speeds, more than 100000"},
      {"--orbits 5000 -o OUT", "--orbits 5000: outside the sweep, 1000-2200 rpm"},
      {"--set d=-0.1mm -o OUT", "parameter d = -0.0001 is outside the allowed range"},
      {"--set d=0.1mm d=0.2mm -o OUT", "d is already set by 'd=0.1mm'"},
      {"--set nu=0.3 -o OUT", "the piecewise law has no parameter nu (its contact parameters: Kc, mu"},
      {"--law rebound --set Kc=1000k -o OUT", "the rebound law has no parameter Kc"},
      {"--set rebound_friction=1 -o OUT", "rebound_friction belongs to the rebound law"},
      {"--law glue -o OUT", "--law 'glue': unknown"},
      {"--vary Kc= -o OUT", "--vary 'Kc=': no values"},
      {"--vary nu=0.1,0.2 -o OUT", "--vary 'nu=0.1': the piecewise law has no parameter nu"},
      {"--vary Kc=500k,abc -o OUT", "--vary 'Kc=abc': Kc = \"abc\": not a number"},
      {"--set Kc=1000k --vary Kc=500k,2000k -o OUT", "Kc is also fixed by --set 'Kc=1000k'"},
      {"--vary zeta=1,2 -o OUT", "unknown parameter 'zeta'"},
      {"--direction sideways -o OUT", "--direction"},
      {"-o DIR", "is a folder; give a file name"},
      {"-o /dev/null/x.csv", "/dev/null is not a folder"},
      {"-o DIR/missing/x.csv", "/missing does not exist (create it first)"},
  });
}

TEST(CliRefusal, Simulate) {
  ExpectRefused("simulate", {
      {"--rpm 0 -o OUT", "--rpm 0: must be a finite speed > 0 rpm"},
      {"--rpm -1600 -o OUT", "--rpm -1600: must be a finite speed > 0 rpm"},
      {"--rpm inf -o OUT", "--rpm inf: must be a finite speed"},
      {"--revs 0 -o OUT", "--revs 0: must be >= 1"},
      {"--samples-per-rev 2 -o OUT", "--samples-per-rev 2: must be >= 4"},
      {"--revs 1000000 --samples-per-rev 1000 -o OUT", "output rows"},
      {"--rtol 1 -o OUT", "--rtol 1: rtol must lie in"},
      {"--start hot -o OUT", "--start must be rest or linear, not 'hot'"},
      {"--set e=1600rpm -o OUT", "\"1600rpm\": \"rpm\" is a unit of speed, expected a length"},
      {"--set k=0 -o OUT", "parameter k = 0 is outside the allowed range"},
      {"--law hc --set nu=0.5 -o OUT", "the hunt-crossley law has no parameter nu"},
      {"-o DIR", "is a folder"},
  });
}

TEST(CliRefusal, Import) {
  TempDir src;
  SyntheticSpec spec;
  spec.duration_s = 1.0;
  WriteCsv(MakeSynthetic(spec), src.File("rec.csv"));
  const std::string ok = "CSV --clearance 0.1mm --direction up ";
  ExpectRefused("import", {
      {ok + "--slow-roll-rpm 300 -o OUT", "--slow-roll-rpm 300 without --slow-roll vector or waveform"},
      {ok + "--slow-roll vector --slow-roll-rpm -5 -o OUT", "slow-roll speed must be >= 0 rpm"},
      {ok + "--bin-rpm 0 -o OUT", "speed bin width must be in (0, 10000] rpm"},
      {ok + "--samples-per-rev 2 -o OUT", "samples per revolution must be in [8, 4096]"},
      {ok + "--set q=1 -o OUT", "import takes the rig parameters m, c, k"},
      {ok + "--set k=-35N/mm -o OUT", "rig parameters must be m > 0, c >= 0, k > 0"},
      {ok + "--name a/b -o OUT", "sweep name 'a/b' is not usable"},
      {"CSV --clearance -0.1mm --direction up -o OUT", "a rub clearance is in (0, 10] mm"},
      {ok + "-o CSV", "is the input record itself"},
      {ok + "--append -o CSV", "is the input record itself"},
      {ok + "-o DIR", "is a folder"},
      {ok + "-o DIR/missing/m.h5", "/missing does not exist (create it first)"},
  }, src.File("rec.csv"));
}

TEST(CliRefusal, SweepProfile) {
  TempDir src;
  testing::WriteText(src.File("p.csv"), "time_s,speed_rpm\n0,1500\n1e9,1600\n");
  ExpectRefused("sweep", {
      {"--profile CSV --ramp 5 -o OUT", "--profile and --ramp: the profile gives the speed"},
      {"--profile CSV --step 5 -o OUT", "--profile and --step: a profile sweep is continuous"},
      {"--profile CSV -o OUT", "revolutions (more than 1e7"},
  }, src.File("p.csv"));
}

TEST(CliRefusal, Synth) {
  ExpectRefused("synth", {
      {"--clearance 0.1mm --rate 0.0001 -o OUT", "samples, more than 50000000"},
      {"--clearance 0.1mm --csv OUT -o OUT", "--csv and -o name the same file"},
      {"--clearance 0.1mm -o DIR/missing/s.h5", "/missing does not exist (create it first)"},
      {"--clearance 0.1mm --csv DIR/missing/s.csv -o OUT", "/missing/s.csv: the folder"},
  });
}

// The fit's own contradictions are refused by its config (FitConfig.*, FitCli.*); here the
// output folder, checked before the fit starts (a long fit must not fail at its end).
TEST(CliRefusal, Fit) {
  const std::string config = std::string(RUBID_SOURCE_DIR) + "/fits/rk4.toml";
  ExpectRefused("fit", {
      {config + " -o /dev/null/out", "/dev/null/out: cannot be the output folder (/dev/null is not a folder)"},
      {config + " --set e=1mm -o OUT", "parameters.e: start value 0.001 m lies outside its bounds"},
      {config + " --free e,Kh -o OUT", "free parameter 'Kh': none of the laws (piecewise, rebound) has it"},
  });
}

// A relative output folder that does not exist yet is made (the README's `-o out/sweep.csv`).
TEST(CliRefusal, RelativeOutputFolderIsMade) {
  TempDir dir;
  const std::string cmd = "cd " + dir.path().string() + " && " + RUBID_CLI +
                          " sweep --from 1500 --to 1600 --step 100 --settle-revs 5 "
                          "--measure-revs 6 -o out/deeper/sweep.csv >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string text = Slurp(dir.File("out/deeper/sweep.csv"));
  EXPECT_EQ(text.rfind("direction,speed_rpm,", 0), 0u) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3);
}

}  // namespace
}  // namespace rubid
