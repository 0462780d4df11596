// System 1 / ADRE waveform exports: parsing (units, encodings, line ends), format detection,
// refusals naming file, line and reason, the round trip of a simulated stepped sweep through
// the CSV layout into a store, a fit of that import recovering the generating e and Kc, and the
// real `rubid import` on such files.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>

#include "measurement_fixtures.h"
#include "rubid/fit/bin_selection.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/load.h"
#include "rubid/measurements/store.h"
#include "rubid/features/system1.h"
#include "rubid/simulate/sweep.h"
#include "rubid/util/units.h"
#include "rubid/features/feature_table.h"
#include "fit_test_support.h"

namespace rubid {
namespace {

using testing::TempDir;

// A simulated stepped sweep: linear steady state at the first speed, then at each speed
// `settle` revolutions and 16 measured revolutions of 128 samples (Disp Wf(128X/16revs)).
std::vector<SweepPoint> SteppedTruth(const Model& truth, const std::vector<double>& speeds,
                                     int settle = 100) {
  SweepOptions so;
  so.settle_revs = settle;
  so.measure_revs = 16;
  so.samples_per_rev = 128;
  so.keep_records = true;
  so.exact_peaks = false;  // the files hold these samples: their pk-pk is the samples'
  Phase phase;
  SimulationStatus st = Settle(truth, speeds.front(), StartState::kLinear, 0, so.integrator, &phase);
  std::vector<SweepPoint> pts;
  if (st.ok) st = SteppedSweep(truth, speeds, so, &phase, &pts);
  if (!st.ok) throw std::runtime_error(st.message);
  return pts;
}

struct Layout {
  double probe_angle_deg = -45.0;   // this probe's axis, from horizontal toward +y
  std::string unit = "\xC2\xB5m";   // Y-Axis Unit as written (UTF-8 µm)
  double unit_m = 1e-6;             // metres per unit
  int decimals = 3;                 // Y values' decimals
  bool bom = false, crlf = false;
  // Edits a record's lines before they are written (k: record index), for the refusals.
  std::function<void(int k, std::vector<std::string>*)> edit;
};

// Writes one probe's System 1 export: a record per hold, as System 1 lays it out.
void WriteSystem1(const std::vector<SweepPoint>& pts, const Layout& l, const std::string& path) {
  std::ofstream f(path, std::ios::binary);
  if (l.bom) f << "\xEF\xBB\xBF";
  const double a = l.probe_angle_deg * kPi / 180.0;
  for (size_t k = 0; k < pts.size(); ++k) {
    const SynchronousRecord& r = pts[k].record;
    const double rpm = pts[k].features.speed_rpm, dt_ms = 60e3 / rpm / r.samples_per_rev;
    char buf[96];
    std::snprintf(buf, sizeof buf, "Sample Speed, %.0f rpm", rpm);
    std::vector<std::string> lines = {
        "Machine Name, RK4 Rotor Kit", "Point Name, Probe " + std::to_string(int(l.probe_angle_deg)),
        buf, "Variable, Disp Wf(128X/16revs).KPH 1  Direct", "X-Axis Unit, ms",
        "Y-Axis Unit, " + l.unit, "Timestamp, 2026/12/17 10:" + std::to_string(10 + k) + ":00",
        "X-Axis Value,Y-Axis Value"};
    for (size_t i = 0; i < r.x.size(); ++i) {
      const double p = (r.x[i] * std::cos(a) + r.y[i] * std::sin(a)) / l.unit_m;
      std::snprintf(buf, sizeof buf, "%.5f,%.*f", i * dt_ms, l.decimals, p);
      lines.push_back(buf);
    }
    if (l.edit) l.edit(static_cast<int>(k), &lines);
    for (const std::string& s : lines) f << s << (l.crlf ? "\r\n" : "\n");
  }
}

std::vector<double> Speeds(double from, double to, double step) {
  std::vector<double> v;
  for (double s = from; s <= to + 1e-9; s += step) v.push_back(s);
  return v;
}

ImportOptions RigImport() {
  ImportOptions o;
  o.clearance_m = 1e-4;
  o.reduce.probe_angle_x_deg = -45.0;
  o.reduce.probe_angle_y_deg = 45.0;
  return o;
}

struct Files {
  std::string x, y;
};
Files WritePair(const TempDir& dir, const std::vector<SweepPoint>& pts, Layout lx = {}) {
  Layout ly = lx;
  lx.probe_angle_deg = -45.0;
  ly.probe_angle_deg = 45.0;
  Files f{dir.File("X.csv"), dir.File("Y.csv")};
  WriteSystem1(pts, lx, f.x);
  WriteSystem1(pts, ly, f.y);
  return f;
}

const std::vector<SweepPoint>& SmallTruth() {  // below contact: 3 holds
  static const std::vector<SweepPoint> pts = SteppedTruth(Model{}, {1000, 1100, 1200}, 20);
  return pts;
}

TEST(System1Import, ParsesHeaderSpeedAndUnits) {
  TempDir dir;
  const Files f = WritePair(dir, SmallTruth());
  std::vector<System1Record> recs;
  std::string error;
  ASSERT_TRUE(ReadSystem1Csv(f.x, &recs, &error)) << error;
  ASSERT_EQ(recs.size(), 3u);
  EXPECT_EQ(recs[1].machine, "RK4 Rotor Kit");
  EXPECT_EQ(recs[1].first_line, 1 + 2056);  // 8 header lines + 2048 samples per record
  EXPECT_EQ(recs[1].samples_per_rev, 128);
  EXPECT_EQ(recs[1].revs, 16);
  EXPECT_NEAR(recs[1].sample_speed_rpm, 1100.0, 1e-9);
  EXPECT_NEAR(recs[1].rpm, 1100.0, 1e-4);  // from the X axis (ms to 5 decimals)
  ASSERT_EQ(recs[1].value_m.size(), 2048u);
  const SynchronousRecord& r = SmallTruth()[1].record;
  const double a = -45.0 * kPi / 180.0;
  for (int i : {0, 77, 2047})
    EXPECT_NEAR(recs[1].value_m[i], r.x[i] * std::cos(a) + r.y[i] * std::sin(a), 0.51e-9);
}

// Latin-1 µ with a BOM and CRLF line ends; mil and mm: the same record to the rounding.
TEST(System1Import, AcceptsEncodingsAndLengthUnits) {
  TempDir dir;
  std::vector<System1Record> ref, got;
  std::string error;
  WriteSystem1(SmallTruth(), Layout{}, dir.File("ref.csv"));
  ASSERT_TRUE(ReadSystem1Csv(dir.File("ref.csv"), &ref, &error)) << error;
  struct Case {
    std::string unit;
    double unit_m;
    int decimals;
    bool bom_crlf;
  };
  for (const Case& c : {Case{"\xB5m", 1e-6, 3, true}, Case{"um", 1e-6, 3, false},
                        Case{"mil", 25.4e-6, 5, true}, Case{"mils", 25.4e-6, 5, false},
                        Case{"mm", 1e-3, 6, false}}) {
    Layout l;
    l.unit = c.unit, l.unit_m = c.unit_m, l.decimals = c.decimals, l.bom = l.crlf = c.bom_crlf;
    const std::string path = dir.File("v.csv");
    WriteSystem1(SmallTruth(), l, path);
    std::string why;
    EXPECT_TRUE(IsSystem1Csv(path, &why)) << c.unit << ": " << why;
    ASSERT_TRUE(ReadSystem1Csv(path, &got, &error)) << c.unit << ": " << error;
    ASSERT_EQ(got.size(), ref.size());
    for (size_t k = 0; k < got.size(); ++k) {
      EXPECT_NEAR(got[k].rpm, ref[k].rpm, 1e-6);
      for (size_t i = 0; i < got[k].value_m.size(); i += 97)
        EXPECT_NEAR(got[k].value_m[i], ref[k].value_m[i], 0.5e-9 + 0.51 * c.unit_m * std::pow(10, -c.decimals))
            << c.unit;
    }
  }
}

TEST(System1Import, DetectsTheFormat) {
  TempDir dir;
  const Files f = WritePair(dir, SmallTruth());
  std::string why;
  EXPECT_TRUE(IsSystem1Csv(f.x, &why));
  const std::string plain = dir.File("plain.csv");
  std::ofstream(plain) << "time_s,x_um,y_um,keyphasor_V\n0,1,2,0\n";
  EXPECT_FALSE(IsSystem1Csv(plain, &why));
  EXPECT_NE(why.find("plain.csv:1: not a System 1 / ADRE export"), std::string::npos) << why;
  EXPECT_NE(why.find("rubid CSV record"), std::string::npos) << why;
  std::vector<System1Record> recs;
  EXPECT_FALSE(ReadSystem1Csv(plain, &recs, &why));
  EXPECT_NE(why.find("plain.csv:1: not a System 1"), std::string::npos) << why;
}

// Each damaged export is refused with its file, the line of the problem and the reason.
TEST(System1Import, RefusesNamingFileLineAndReason) {
  TempDir dir;
  struct Case {
    std::string what;
    std::function<void(int, std::vector<std::string>*)> edit;
    std::string expect;  // "X.csv:LINE: reason..."
  };
  const int r2 = 2057;  // the second record's Machine Name line
  const std::vector<Case> cases = {
      {"no (SX/Nrevs)", [](int k, auto* l) { if (k == 1) (*l)[3] = "Variable, Disp Wf.KPH"; },
       "X.csv:" + std::to_string(r2 + 3) + ": Variable 'Disp Wf.KPH' has no '(<S>X/<N>revs)'"},
      {"a sample missing", [](int k, auto* l) { if (k == 1) l->pop_back(); },
       "X.csv:" + std::to_string(r2 + 8) + ": 2047 samples, but Variable says 128X/16revs = 2048"},
      {"a volt unit", [](int k, auto* l) { if (k == 0) (*l)[5] = "Y-Axis Unit, V"; },
       "X.csv:6: Y-Axis Unit 'V': a displacement waveform in um"},
      {"degrees on X", [](int k, auto* l) { if (k == 0) (*l)[4] = "X-Axis Unit, deg"; },
       "X.csv:5: X-Axis Unit 'deg': a waveform's X axis is time"},
      {"a text cell", [](int k, auto* l) { if (k == 0) (*l)[100] = "0.5,n/a"; },
       "X.csv:101: '0.5,n/a' is not an 'X-Axis Value,Y-Axis Value' pair"},
      {"a wrong speed", [](int k, auto* l) { if (k == 2) (*l)[2] = "Sample Speed, 1300 rpm"; },
       "X.csv:" + std::to_string(2 * 2056 + 3) + ": Sample Speed 1300 rpm, but the X axis"},
      {"a skipped sample", [](int k, auto* l) { if (k == 0) l->erase(l->begin() + 50); },
       "X.csv:"},  // the count check or the step check: either names the line
      {"no data row", [](int k, auto* l) { if (k == 0) l->resize(7); },
       "X.csv:1: the record has no 'X-Axis Value,Y-Axis Value' row"},
  };
  for (const Case& c : cases) {
    Layout l;
    l.edit = c.edit;
    const Files f = WritePair(dir, SmallTruth(), l);
    std::vector<System1Record> recs;
    std::string error;
    EXPECT_FALSE(ReadSystem1Csv(f.x, &recs, &error)) << c.what;
    EXPECT_NE(error.find(dir.File(c.expect)), std::string::npos) << c.what << ": " << error;
    Sweep sw;
    EXPECT_FALSE(ImportSystem1(f.x, f.y, RigImport(), &sw, &error)) << c.what;
  }
}

TEST(System1Import, RefusesRecordsThatDoNotPair) {
  TempDir dir;
  const std::vector<SweepPoint>& pts = SmallTruth();
  std::string error;
  Sweep sw;
  // Counts: 3 x records, 2 y records.
  WriteSystem1(pts, Layout{}, dir.File("X.csv"));
  WriteSystem1({pts[0], pts[1]}, Layout{}, dir.File("Y.csv"));
  EXPECT_FALSE(ImportSystem1(dir.File("X.csv"), dir.File("Y.csv"), RigImport(), &sw, &error));
  EXPECT_NE(error.find("X.csv has 3 records but " + dir.File("Y.csv") + " has 2"), std::string::npos) << error;
  // Speeds: the y file's second record at another speed.
  std::vector<SweepPoint> other = pts;
  other[1] = SteppedTruth(Model{}, {1150}, 20)[0];
  WriteSystem1(other, Layout{}, dir.File("Y.csv"));
  EXPECT_FALSE(ImportSystem1(dir.File("X.csv"), dir.File("Y.csv"), RigImport(), &sw, &error));
  EXPECT_NE(error.find("record 2 (" + dir.File("X.csv") + ":2057 and " + dir.File("Y.csv") + ":2057)"),
            std::string::npos) << error;
  EXPECT_NE(error.find("the x record is at 1100 rpm, the y record at 1150 rpm"), std::string::npos) << error;
  // Direction: holds rising, sweep said down.
  WriteSystem1(pts, Layout{}, dir.File("Y.csv"));
  ImportOptions down = RigImport();
  down.direction = SweepDirection::kDown;
  EXPECT_FALSE(ImportSystem1(dir.File("X.csv"), dir.File("Y.csv"), down, &sw, &error));
  EXPECT_NE(error.find("1100 rpm after 1000 rpm, but the sweep direction is 'down'"), std::string::npos) << error;
}

// The import of the CSVs, written to a store and read back: one bin per hold whose pk-pk, 1X
// and speed match the generating waveform's to the CSV's rounding (0.0005 um per reading).
TEST(System1Import, RoundTripsASteppedSweepThroughAStore) {
  TempDir dir;
  Model truth;
  const std::vector<SweepPoint> pts = SteppedTruth(truth, Speeds(1300, 1900, 100));
  const Files f = WritePair(dir, pts);
  Sweep sw;
  std::string error;
  ASSERT_TRUE(ImportSystem1(f.x, f.y, RigImport(), &sw, &error)) << error;
  ASSERT_TRUE(WriteStore(dir.File("s.h5"), {sw}, StoreOptions{}, &error)) << error;
  std::vector<Sweep> back;
  ASSERT_TRUE(ReadStore(dir.File("s.h5"), false, &back, &error)) << error;
  ASSERT_EQ(back.size(), 1u);
  const Sweep& s = back[0];
  EXPECT_EQ(s.info.name, "X");
  EXPECT_EQ(s.info.hold_settle_revs, 100);
  EXPECT_EQ(s.info.samples_per_rev, 128);
  EXPECT_NEAR(s.info.bin_rpm, 100.0, 1e-3);
  EXPECT_EQ(s.revolution_start_s.size(), pts.size() * 116 + 1);
  std::vector<Features> got;
  ASSERT_TRUE(FeaturesFromTable(s.reduced, &got, &error)) << error;
  ASSERT_EQ(got.size(), pts.size());
  const ReducedColumn* first = s.reduced.Find("first_rev");
  ASSERT_NE(first, nullptr);
  for (size_t k = 0; k < pts.size(); ++k) {
    const Features& t = pts[k].features;
    SCOPED_TRACE(t.speed_rpm);
    EXPECT_NEAR(got[k].speed_rpm, t.speed_rpm, 1e-4);
    EXPECT_EQ(got[k].n_revs, 12);  // 16 revolutions: the DFT over the largest multiple of 6
    EXPECT_EQ(first->values[k], k * 116 + 100);
    EXPECT_NEAR(got[k].pp_x, t.pp_x, 3e-9);
    EXPECT_NEAR(got[k].pp_y, t.pp_y, 3e-9);
    EXPECT_NEAR(got[k].amp_1x_x, t.amp_1x_x, 1e-9);
    EXPECT_NEAR(got[k].amp_1x_y, t.amp_1x_y, 1e-9);
    EXPECT_NEAR(std::remainder(got[k].phase_1x_x - t.phase_1x_x, 360.0), 0.0, 0.01);
    EXPECT_NEAR(std::remainder(got[k].phase_1x_y - t.phase_1x_y, 360.0), 0.0, 0.01);
  }
  // Rubbing holds (pk-pk y above the clearance's reach) are in the data: the test is not trivial.
  EXPECT_GT(got[3].pp_y, 150e-6);
  // The fit's loader reads it as the stepped replay: the constructed marks, a bin per hold.
  FitConfig config = test::TestConfig({"e"});
  config.data = {dir.File("s.h5")};
  std::vector<FitSweep> fitted, heldout;
  ASSERT_TRUE(LoadFitData(config, &fitted, &heldout, &error)) << error;
  ASSERT_EQ(fitted.size(), 1u);
  EXPECT_EQ(fitted[0].rev_start_s, s.revolution_start_s);
  ASSERT_EQ(fitted[0].bins.size(), pts.size());
  for (size_t k = 0; k < pts.size(); ++k) {
    EXPECT_EQ(fitted[0].bins[k].front(), static_cast<int>(k * 116 + 100));
    EXPECT_EQ(fitted[0].bins[k].size(), 16u);
  }
}

// A fit of the import replays the holds (each settling from the previous one, as the stepped
// sweep did) and recovers the generating e and Kc from starts 20 % and a factor 1.6 off.
TEST(System1Import, FitOfTheImportRecoversEAndKc) {
  TempDir dir;
  Model truth;
  truth.Kc = 5e7;
  const std::vector<SweepPoint> pts = SteppedTruth(truth, Speeds(1300, 1900, 50));
  const Files f = WritePair(dir, pts);
  Sweep sw;
  std::string error;
  ASSERT_TRUE(ImportSystem1(f.x, f.y, RigImport(), &sw, &error)) << error;
  FitConfig config = test::TestConfig({"e", "Kc"});
  config.parameters["e"].value = 0.8 * truth.e;
  config.parameters["Kc"].value = 1.6 * truth.Kc;
  config.starts = 1;
  for (FeatureSetting& fe : config.features) fe.sigma_auto = false, fe.sigma = 0.5e-6;  // no noise
  FitSweep fs;
  ASSERT_TRUE(FitSweepFromStore(sw, "", config, &fs, &error)) << error;
  ASSERT_TRUE(SelectBins(config.bins, &fs, &error)) << error;
  ASSERT_EQ(fs.bins.size(), pts.size());
  LawFit fit;
  ASSERT_TRUE(FitLaw(config, ContactLaw::kPiecewiseLinear, {fs}, {}, nullptr, &fit, &error)) << error;
  ASSERT_TRUE(fit.ok) << fit.message;
  // Measured: e to 1e-6 relative, Kc to 0.06 % (noise-free but for the CSV's rounding).
  EXPECT_NEAR(test::Find(fit, "e").value / truth.e, 1.0, 0.02);
  EXPECT_NEAR(test::Find(fit, "Kc").value / truth.Kc, 1.0, 0.05);
}

// The real program: --format auto recognises the exports, --format system1 refuses a rubid CSV.
TEST(System1Cli, ImportsTwoExportsAndRefusesOthers) {
  TempDir dir;
  const Files f = WritePair(dir, SmallTruth());
  auto run = [&](const std::string& args, std::string* err) {
    const std::string e = dir.File("err.txt");
    const int st = std::system((std::string(RUBID_CLI) + " import " + args + " > " + dir.File("out.txt") +
                                " 2> " + e).c_str());
    std::ifstream in(e);
    std::stringstream ss;
    ss << in.rdbuf();
    *err = ss.str();
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  std::string err;
  const std::string h5 = dir.File("s1.h5");
  ASSERT_EQ(run(f.x + " " + f.y + " --clearance 0.1mm --direction up --probe-angles -45,45 --name rk4 -o " + h5,
                &err), 0) << err;
  std::vector<Sweep> sweeps;
  std::string error;
  ASSERT_TRUE(ReadStore(h5, false, &sweeps, &error)) << error;
  ASSERT_EQ(sweeps.size(), 1u);
  EXPECT_EQ(sweeps[0].info.name, "rk4");
  EXPECT_EQ(sweeps[0].reduced.rows(), 3u);
  EXPECT_EQ(sweeps[0].info.probe_angle_x_deg, -45.0);
  EXPECT_EQ(sweeps[0].info.hold_settle_revs, 100);

  const std::string plain = dir.File("plain.csv"), h5b = dir.File("none.h5");
  std::ofstream(plain) << "time_s,x_um,y_um,keyphasor_V\n0,1,2,0\n";
  EXPECT_EQ(run("--format system1 " + plain + " " + f.y + " --clearance 0.1mm --direction up -o " + h5b, &err), 1);
  EXPECT_NE(err.find("--format system1: " + plain + ":1: not a System 1 / ADRE export"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(h5b));
  EXPECT_EQ(run(f.x + " --clearance 0.1mm --direction up -o " + h5b, &err), 1);
  EXPECT_NE(err.find("give two files, the x probe's then the y probe's (got 1)"), std::string::npos) << err;
  EXPECT_EQ(run(f.x + " " + f.y + " --format csv --clearance 0.1mm --direction up -o " + h5b, &err), 1);
  EXPECT_NE(err.find("--format 'csv': use auto, rubid or system1"), std::string::npos) << err;
  EXPECT_EQ(run(plain + " --settle-revs 50 --clearance 0.1mm --direction up -o " + h5b, &err), 1);
  EXPECT_NE(err.find("--settle-revs: only for System 1 waveforms"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(h5b));
}

}  // namespace
}  // namespace rubid
