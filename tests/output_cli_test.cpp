// The rubid program's outputs as a Unix tool's: -o - writes standard output (the
// messages go to stderr), links are followed, a store can go down a pipe, a file-size limit
// (ulimit -f) fails the write with a message and keeps the previous file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_support.h"

namespace {

namespace fs = std::filesystem;

using rubid::test::ShellRun;
using rubid::test::Slurp;

// sh -c "cd DIR && SCRIPT", with $RUBID the program; stdout and stderr kept apart.
ShellRun Shell(const fs::path& dir, const std::string& script) {
  return rubid::test::RunIn(dir, std::string("RUBID='") + RUBID_CLI + "' sh -c '" + script + "'");
}

fs::path TempDir(const std::string& name) { return rubid::test::TempDir("rubid_output_cli_", name); }

constexpr const char* kSim = "$RUBID simulate --revs 3 --samples-per-rev 16";
constexpr const char* kSynth =
    "$RUBID synth --clearance 0.1mm --from 1500 --to 1600 --rate 100 --samples-per-rev 32 "
    "--settle-revs 10 --rtol 1e-6";

TEST(OutputCli, SimulateDashPrintsCsvOnStandardOutput) {
  const fs::path d = TempDir("dash");
  const ShellRun r = Shell(d, std::string(kSim) + " -o -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("time_s,theta_rad,x_um,y_um,vx_m_s,vy_m_s\n", 0), 0u) << r.out.substr(0, 200);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 3 * 16 + 2);  // header, 0 .. 3 revs
  EXPECT_NE(r.err.find("-> -"), std::string::npos) << "the message belongs on stderr: " << r.err;
  EXPECT_FALSE(fs::exists(d / "-"));
}

TEST(OutputCli, SynthStoreDownAPipeIsAReadableStore) {
  // HDF5 needs a seekable file: written to a temporary, its bytes copied to standard output.
  const fs::path d = TempDir("pipe");
  const ShellRun r = Shell(d, std::string(kSynth) + " --name up -o - | cat > piped.h5 && $RUBID info piped.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("sweep 'up'"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("wrote -"), std::string::npos) << "the summary belongs on stderr: " << r.err;
  EXPECT_FALSE(fs::exists(d / "-"));
}

TEST(OutputCli, StoreThroughALinkReplacesItsTarget) {
  const fs::path d = TempDir("link");
  fs::create_directories(d / "data");
  std::ofstream(d / "data" / "s.h5") << "old";
  fs::create_symlink("data/s.h5", d / "s.h5");
  const ShellRun r = Shell(d, std::string(kSynth) + " -o s.h5 && $RUBID info data/s.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(d / "s.h5")));
  EXPECT_NE(r.out.find("rubid-measurements"), std::string::npos) << r.out;
}

TEST(OutputCli, RefusesWhatCannotBeWrittenThere) {
  const fs::path d = TempDir("refuse");
  fs::create_directories(d / "folder");
  ShellRun r = Shell(d, std::string(kSim) + " -o folder");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("folder is a folder"), std::string::npos) << r.err;
  r = Shell(d, std::string(kSynth) + " --append -o -");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("appending needs a store file"), std::string::npos) << r.err;
  r = Shell(d, "$RUBID sweep --set d=0.5mm --from 1500 --to 1600 --step 50 --settle-revs 5 "
               "--measure-revs 2 --orbits 1550 -o -");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--orbits"), std::string::npos) << r.err;
  // A fit's output is a folder: `-o -` is refused before the fit, and no folder `-` appears.
  r = Shell(d, "$RUBID fit --data " + std::string(RUBID_SOURCE_DIR) +
                   "/measurements/rk4_synthetic_d0.1mm.h5 -o -");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("-o -: a fit writes a folder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "-"));
  EXPECT_TRUE(fs::is_directory(d / "folder"));
}

TEST(OutputCli, FileSizeLimitFailsClearlyAndKeepsThePreviousFile) {
  // ulimit -f 16: 16 blocks of 1 KiB (POSIX sh counts 512-byte blocks in some shells: either is
  // far below the 2 MB the simulation writes); SIGXFSZ ignored so that write() fails with EFBIG.
  const fs::path d = TempDir("ulimit");
  std::ofstream(d / "old.csv") << "previous run\n";
  const ShellRun r = Shell(d, "ulimit -f 16 && trap \"\" XFSZ && $RUBID simulate --revs 200 "
                         "--samples-per-rev 256 -o old.csv");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("old.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unchanged"), std::string::npos) << r.err;
  EXPECT_EQ(Slurp(d / "old.csv"), "previous run\n");
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_NE(e.path().filename().string().rfind(".~", 0), 0u) << "temporary left: " << e.path();
}

}  // namespace
