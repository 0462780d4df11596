// `rubid plot`: the diagnostic plots (Bode, polar, cascade, centreline) of a store made by
// `rubid synth`, of a simulated sweep (`rubid sweep -o FILE.h5`) and of a store from before the
// full spectrum; one kind to a file, PNG; bad input refused with no output left.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_test_support.h"
#include "rubid/measurements/store.h"

namespace {

namespace fs = std::filesystem;

using rubid::test::ShellRun;
using rubid::test::Slurp;

ShellRun Rubid(const fs::path& dir, const std::string& args) {
  return rubid::test::RunIn(dir, std::string("'") + RUBID_CLI + "' " + args);
}

fs::path TempDir(const std::string& name) { return rubid::test::TempDir("rubid_plot_cli_", name); }

constexpr const char* kSynth =
    "synth --clearance 0.1mm --set db=20um --from 1450 --to 1750 --rate 60 --samples-per-rev 64 "
    "--settle-revs 20 --rtol 1e-6 --name s_up -o s.h5";

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(PlotCli, SynthStoreCarriesTheFullSpectrumAndGivesFourPlots) {
  const fs::path d = TempDir("synth");
  ShellRun r = Rubid(d, kSynth);
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<rubid::Sweep> sweeps;
  std::string error;
  ASSERT_TRUE(rubid::ReadStore((d / "s.h5").string(), false, &sweeps, &error)) << error;
  ASSERT_TRUE(sweeps[0].full_spectrum.has_value());
  EXPECT_EQ(sweeps[0].full_spectrum->rows(), sweeps[0].reduced.rows());

  r = Rubid(d, "plot s.h5 -o plots");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string bode = Slurp(d / "plots/bode-1.svg"), polar = Slurp(d / "plots/polar-1.svg");
  const std::string cascade = Slurp(d / "plots/cascade-1.svg"), centre = Slurp(d / "plots/centreline-1.svg");
  for (const std::string* svg : {&bode, &polar, &cascade, &centre}) EXPECT_TRUE(Contains(*svg, "<svg")) << *svg;
  EXPECT_TRUE(Contains(bode, "1X (µm pk-pk)"));
  EXPECT_TRUE(Contains(bode, "phase lag (deg)"));
  EXPECT_TRUE(Contains(bode, "speed (rpm)"));
  EXPECT_TRUE(Contains(polar, "1X µm pk-pk"));
  EXPECT_TRUE(Contains(cascade, "order (X)"));
  EXPECT_FALSE(Contains(cascade, "no full spectrum"));
  EXPECT_TRUE(Contains(centre, "mean y (µm)"));
  EXPECT_FALSE(Contains(bode + polar + centre, "no 1X values"));
}

TEST(PlotCli, OneKindToAFileOrStandardOutputAndPng) {
  const fs::path d = TempDir("one");
  ASSERT_EQ(Rubid(d, kSynth).code, 0);
  ShellRun r = Rubid(d, "plot s.h5 --kind cascade -o c.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(Slurp(d / "c.svg"), "Full-spectrum cascade"));
  r = Rubid(d, "plot s.h5 --kind bode -o -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(r.out, "<svg"));
  r = Rubid(d, "plot s.h5 --kind polar -o p.png");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Slurp(d / "p.png").substr(0, 4), "\x89PNG");
  r = Rubid(d, "plot s.h5 --format png -o pngs");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Slurp(d / "pngs/centreline-1.png").substr(0, 4), "\x89PNG");
}

TEST(PlotCli, SimulatedSweepIsDrawnWithItsSpectrum) {
  const fs::path d = TempDir("sweep");
  ShellRun r = Rubid(d, "sweep --set d=0.1mm --from 1450 --to 1750 --step 50 --settle-revs 30 "
                        "--measure-revs 12 --samples-per-rev 64 -o sim.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Rubid(d, "plot sim.h5 --kind cascade -o c.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string svg = Slurp(d / "c.svg");
  EXPECT_TRUE(Contains(svg, "simulated"));
  EXPECT_FALSE(Contains(svg, "no full spectrum"));
}

// A sweep's CSV (here a family, both directions): Bode, polar and centreline per member; the
// cascade says there is no spectrum. A CSV that is not a sweep's is refused naming the column.
TEST(PlotCli, SweepCsvFamilyIsDrawnWithoutACascade) {
  const fs::path d = TempDir("csv");
  ShellRun r = Rubid(d, "sweep --set d=0.1mm --vary Kc=500k,2000k --direction both --from 1450 --to 1700 "
                        "--step 50 --settle-revs 30 --measure-revs 12 --samples-per-rev 64 -o fam.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Rubid(d, "plot fam.csv -o plots");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string bode = Slurp(d / "plots/bode-1.svg");
  for (const char* label : {"Kc=500k simulated (up)", "Kc=500k simulated (down)", "Kc=2000k simulated (up)"})
    EXPECT_TRUE(Contains(bode, label)) << label;
  EXPECT_TRUE(Contains(Slurp(d / "plots/cascade-1.svg"), "no full spectrum"));
  std::ofstream(d / "other.csv") << "direction,speed_rpm\nup,1000\n";
  r = Rubid(d, "plot other.csv -o other");
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(Contains(r.err, "other.csv:1: no column amp_1x_x_um")) << r.err;
  EXPECT_FALSE(fs::exists(d / "other"));
}

// The bundled stores predate the full spectrum: it is computed from their raw channels.
TEST(PlotCli, StoreFromBeforeTheSpectrumHasItComputedFromRaw) {
  const fs::path d = TempDir("old");
  const std::string store = std::string(RUBID_SOURCE_DIR) + "/measurements/rk4_synthetic_d0.5mm.h5";
  ShellRun r = Rubid(d, "plot '" + store + "' --kind cascade -o c.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "computed from its raw channels")) << r.err;
  EXPECT_FALSE(Contains(Slurp(d / "c.svg"), "no full spectrum"));
}

TEST(PlotCli, BadInputIsRefusedNamingItAndLeavesNoOutput) {
  const fs::path d = TempDir("bad");
  ASSERT_EQ(Rubid(d, kSynth).code, 0);
  std::ofstream(d / "not.h5") << "direction,speed_rpm\nup,1000\n";
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"plot missing.h5 -o out", "missing.h5"},
      {"plot not.h5 -o out", "not.h5"},
      {"plot s.h5 --kind spectrum -o out.svg", "--kind 'spectrum'"},
      {"plot s.h5 --kind bode --format jpg -o out.svg", "--format 'jpg'"},
      {"plot s.h5 --kind bode --format png -o out.svg", "another format"},
      {"plot s.h5 --sweep nope -o out", "--sweep nope"},
      {"plot s.h5 -o -", "folder"},
  };
  for (const Case& c : cases) {
    const ShellRun r = Rubid(d, c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_TRUE(Contains(r.err, c.message)) << c.args << ": " << r.err;
    EXPECT_FALSE(fs::exists(d / "out")) << c.args;
    EXPECT_FALSE(fs::exists(d / "out.svg")) << c.args;
  }
  // A gnuplot without pngcairo (here a program that fails on every script): PNG refused, saying so.
  std::ofstream(d / "nocairo") << "#!/bin/sh\necho 'unknown or ambiguous terminal type' >&2\nexit 1\n";
  fs::permissions(d / "nocairo", fs::perms::owner_all);
  const ShellRun png = Rubid(d, "plot s.h5 --format png --gnuplot ./nocairo -o out");
  EXPECT_NE(png.code, 0);
  EXPECT_TRUE(Contains(png.err, "no pngcairo terminal")) << png.err;
  EXPECT_FALSE(fs::exists(d / "out"));
  std::ofstream(d / "file") << "x";
  const ShellRun r = Rubid(d, "plot s.h5 -o file");  // without --kind: a folder, and this is a file
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(Contains(r.err, "folder")) << r.err;
  EXPECT_EQ(Slurp(d / "file"), "x");
}

}  // namespace
