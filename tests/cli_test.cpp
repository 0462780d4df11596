// The rubid program end to end: simulate and sweep write what they say, bad input fails cleanly.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string output;  // stdout and stderr
};

Result RunCli(const std::string& args) {
  const std::string cmd = std::string(RUBID_CLI) + " " + args + " 2>&1";
  Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) r.output.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rubid_cli_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<std::string> Lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> v;
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

TEST(Cli, SimulateWritesTimeSeries) {
  const fs::path d = TempDir("simulate");
  const auto r = RunCli("simulate --set d=0.1mm e=36um Kc=2000k --rpm 1600 --revs 5 "
                     "--samples-per-rev 32 -o " + (d / "s.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto lines = Lines(d / "s.csv");
  ASSERT_EQ(lines.size(), 1u + 5 * 32 + 1);
  EXPECT_EQ(lines[0].rfind("time_s,theta_rad,x_um,y_um", 0), 0u);
}

// The Kelvin-Voigt law and a static load from the command line: gravity presses the journal
// onto its dead band, so the time series sits at y = -(db + W/k) (analytic; 300 rpm, small e).
TEST(Cli, SimulateKelvinVoigtWithStaticLoad) {
  const fs::path d = TempDir("simulate_kv");
  const auto r = RunCli("simulate --law kelvin-voigt --set Cc=1500N*s/m W=12.3N W_angle=-90deg "
                        "db=50um e=5um --rpm 300 --revs 40 --samples-per-rev 32 -o " +
                        (d / "s.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto lines = Lines(d / "s.csv");
  ASSERT_EQ(lines.size(), 1u + 40 * 32 + 1);
  double mean_y = 0;
  for (size_t i = lines.size() - 32; i < lines.size(); ++i) {  // the last revolution
    std::stringstream row(lines[i]);
    std::string cell;
    for (int c = 0; c < 4; ++c) std::getline(row, cell, ',');
    mean_y += std::stod(cell) / 32;
  }
  EXPECT_NEAR(mean_y, -(50 + 12.3 / 35000 * 1e6), 0.05);  // um
  const auto bad = RunCli("simulate --set Cc=1500 -o " + (d / "bad.csv").string());
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("the piecewise law has no parameter Cc"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(d / "bad.csv"));
}

TEST(Cli, SweepWritesFeatureColumnsAndOrbits) {
  const fs::path d = TempDir("sweep");
  const auto r = RunCli("sweep --set d=0.5mm --from 1500 --to 1700 --step 100 --direction both "
                     "--settle-revs 30 --measure-revs 12 --orbits 1600 -o " +
                     (d / "w.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto lines = Lines(d / "w.csv");
  ASSERT_EQ(lines.size(), 1u + 6);
  EXPECT_EQ(lines[0].rfind("direction,speed_rpm,pp_x_um,pp_y_um,", 0), 0u);
  EXPECT_NE(lines[0].find("phase_1x_y_deg"), std::string::npos);
  EXPECT_EQ(lines[1].rfind("up,1500,", 0), 0u);
  EXPECT_EQ(lines[4].rfind("down,1700,", 0), 0u);
  EXPECT_TRUE(fs::exists(d / "w.orbits.csv"));
}

TEST(Cli, SweepFamilyTagsRows) {
  const fs::path d = TempDir("family");
  const auto r = RunCli("sweep --set d=0.1mm --vary Kc=500k,2000k --from 1600 --to 1700 --step 100 "
                     "--settle-revs 20 --measure-revs 6 -o " + (d / "f.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto lines = Lines(d / "f.csv");
  ASSERT_EQ(lines.size(), 1u + 4);
  EXPECT_EQ(lines[0].rfind("vary,direction,", 0), 0u);
  EXPECT_EQ(lines[1].rfind("Kc=500k,up,1600", 0), 0u);
  EXPECT_EQ(lines[4].rfind("Kc=2000k,up,1700", 0), 0u);
}

TEST(Cli, BadSettingsFailWithoutOutput) {
  const fs::path d = TempDir("bad");
  const std::string out = (d / "x.csv").string();
  for (const std::string& args :
       {"simulate --set d=2000k --rpm 1600 --revs 2 -o " + out,
        "simulate --set nu=1.5 --law rebound --rpm 1600 --revs 2 -o " + out,
        "simulate --set zeta=1 --rpm 1600 --revs 2 -o " + out,
        "simulate --law glue --rpm 1600 --revs 2 -o " + out,
        "sweep --set e=abc --from 1500 --to 1600 -o " + out}) {
    const auto r = RunCli(args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.output.find("error"), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  const auto r = RunCli("simulate --set nu=1.5 --law rebound --rpm 1600 --revs 2 -o " + out);
  EXPECT_NE(r.output.find("nu"), std::string::npos) << r.output;
}

}  // namespace

namespace {
TEST(Cli, SweepWritesMeasurementStore) {
  const fs::path d = TempDir("sweep_h5");
  const std::string out = (d / "s.h5").string();
  auto r = RunCli("sweep --set d=0.5mm --from 1500 --to 1600 --step 50 --direction both "
                  "--settle-revs 20 --measure-revs 6 -o " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  r = RunCli("info " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("sim_up"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sim_down"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("SYNTHETIC"), std::string::npos) << r.output;
}
}  // namespace
