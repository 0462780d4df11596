// The real `rubid import` and `rubid info` programs on files in a temporary folder.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <fstream>
#include <sstream>

#include "measurement_fixtures.h"
#include "rubid/measurements/store.h"

namespace rubid {
namespace {

using testing::MakeSynthetic;
using testing::SyntheticSpec;
using testing::TempDir;
using testing::WriteCsv;
using testing::WriteText;

struct CliRun {
  int exit_code = -1;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Runs `rubid ARGS` with stdout and stderr captured in files of the folder (removed after).
CliRun Rubid(const TempDir& dir, const std::string& args) {
  const std::string out = (dir.path().parent_path() / (dir.path().filename().string() + ".out")).string();
  const std::string err = out + ".err";
  const std::string cmd = std::string(RUBID_CLI) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

SyntheticSpec RunUp() {
  SyntheticSpec s;
  s.rpm0 = 1200.0;
  s.rate_rpm_per_s = 60.0;
  s.duration_s = 4.0;
  s.sample_rate_hz = 2560.0;
  s.edge_frac = 0.01;
  s.noise_m = 0.5e-6;
  return s;
}

TEST(ImportCli, ImportsAppendsAndDescribes) {
  TempDir dir;
  const std::string up = dir.File("run_up.csv"), down = dir.File("run_down.csv");
  WriteCsv(MakeSynthetic(RunUp()), up);
  SyntheticSpec d = RunUp();
  d.rpm0 = 1440.0;
  d.rate_rpm_per_s = -60.0;
  WriteCsv(MakeSynthetic(d), down);
  const std::string h5 = dir.File("m.h5");

  CliRun r = Rubid(dir, "import " + up + " --clearance 0.1mm --direction up -o " + h5);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("sweep 'run_up'"), std::string::npos) << r.out;
  r = Rubid(dir, "import " + down + " --clearance 100um --direction down --name rd --bin-rpm 20 "
                 "--probe-angles 0,90 --samples-per-rev 64 --set k=36N/mm --append -o " + h5);
  ASSERT_EQ(r.exit_code, 0) << r.err;

  std::vector<Sweep> sweeps;
  std::string error;
  ASSERT_TRUE(ReadStore(h5, false, &sweeps, &error)) << error;
  ASSERT_EQ(sweeps.size(), 2u);
  EXPECT_EQ(sweeps[0].info.name, "run_up");
  EXPECT_EQ(sweeps[1].info.name, "rd");
  EXPECT_EQ(sweeps[1].info.direction, SweepDirection::kDown);
  EXPECT_EQ(sweeps[1].info.samples_per_rev, 64);
  EXPECT_DOUBLE_EQ(sweeps[1].info.bin_rpm, 20.0);
  EXPECT_DOUBLE_EQ(sweeps[1].info.rig_k_N_per_m, 36000.0);
  EXPECT_DOUBLE_EQ(sweeps[1].info.clearance_m, 1e-4);
  EXPECT_EQ(sweeps[0].raw_samples, static_cast<std::size_t>(4.0 * 2560));
  // The estimated marks beside the detected ones, near them (the detected marks jitter by well
  // under a sample on this notch), at the record's sample interval.
  for (const Sweep& s : sweeps) {
    ASSERT_EQ(s.angle_start_s.size(), s.revolution_start_s.size());
    for (std::size_t j = 0; j < s.angle_start_s.size(); ++j)
      EXPECT_NEAR(s.angle_start_s[j], s.revolution_start_s[j], 0.5 / 2560) << j;
    EXPECT_NEAR(s.angle_sample_interval_s, 1.0 / 2560, 1e-9);
  }
  // The known 1X (50 um, phase lag 0.7 rad) comes through the whole program.
  for (const Sweep& s : sweeps) {
    const ReducedColumn* amp = s.reduced.Find("amp_1x_x_um");
    ASSERT_NE(amp, nullptr);
    ASSERT_GE(amp->values.size(), 10u);
    for (double v : amp->values) EXPECT_NEAR(v, 100.0, 1.0);
  }

  r = Rubid(dir, "info " + h5);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 sweeps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sweep 'run_up': measured, clearance 0.100 mm, direction up"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sweep 'rd': measured, clearance 0.100 mm, direction down"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("shaft angle: detected marks scatter"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("us rms at 2560 Hz)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max pp_x"), std::string::npos);
  EXPECT_EQ(r.out.find("SYNTHETIC"), std::string::npos);

  // The same name again: refused, the file unchanged.
  const auto size = std::filesystem::file_size(h5);
  r = Rubid(dir, "import " + up + " --clearance 0.1mm --direction up --append -o " + h5);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("a sweep named 'run_up' exists"), std::string::npos) << r.err;
  EXPECT_EQ(std::filesystem::file_size(h5), size);
  EXPECT_EQ(dir.List().size(), 3u);  // two CSV files and the store: no temporaries
}

// A record arriving on a pipe (a FIFO, standard input, `<(gunzip -c ...)`) is read as a stream:
// the same store as from the file; only the format cannot be sniffed from a pipe.
TEST(ImportCli, ReadsARecordFromAPipeOrStandardInput) {
  TempDir dir;
  const std::string csv = dir.File("run_up.csv"), fifo = dir.File("pipe.csv");
  WriteCsv(MakeSynthetic(RunUp()), csv);
  const std::string args = " --clearance 0.1mm --direction up --name run_up -o ";
  CliRun r = Rubid(dir, "import " + csv + args + dir.File("file.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ASSERT_EQ(std::system(("cat " + csv + " > " + fifo + " &").c_str()), 0);  // blocks until read
  r = Rubid(dir, "import --format rubid " + fifo + args + dir.File("fifo.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("read and reduced in"), std::string::npos) << r.out;
  r = Rubid(dir, "import --format rubid -" + args + dir.File("stdin.h5") + " < " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<Sweep> file, fifo_store, stdin_store;
  std::string error;
  ASSERT_TRUE(ReadStore(dir.File("file.h5"), false, &file, &error)) << error;
  ASSERT_TRUE(ReadStore(dir.File("fifo.h5"), false, &fifo_store, &error)) << error;
  ASSERT_TRUE(ReadStore(dir.File("stdin.h5"), false, &stdin_store, &error)) << error;
  for (const auto* other : {&fifo_store, &stdin_store}) {
    ASSERT_EQ(other->size(), 1u);
    const ReducedColumn* a = file[0].reduced.Find("pp_x_um");
    const ReducedColumn* b = (*other)[0].reduced.Find("pp_x_um");
    ASSERT_NE(a, nullptr);
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(a->values, b->values);
    EXPECT_EQ(file[0].revolution_start_s, (*other)[0].revolution_start_s);
  }
  // Without --format the pipe is refused before it is opened (no writer: opening would block).
  r = Rubid(dir, "import " + fifo + args + dir.File("auto.h5"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("give --format rubid or --format system1"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.File("auto.h5")));
  // A folder is not a record.
  r = Rubid(dir, "import --format rubid " + dir.path().string() + args + dir.File("dir.h5"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("is a folder"), std::string::npos) << r.err;
}

TEST(ImportCli, MissingPulseIsAFindingInTheStore) {
  TempDir dir;
  RawRecord raw = MakeSynthetic(RunUp());
  // Blank the notch around t = 2 s: the probe missed the mark once.
  for (std::size_t i = 0; i < raw.size(); ++i)
    if (raw.time_s[i] > 1.99 && raw.time_s[i] < 2.03) raw.keyphasor_V[i] = 0.0f;
  const std::string csv = dir.File("gap.csv"), h5 = dir.File("gap.h5");
  WriteCsv(raw, csv);
  CliRun r = Rubid(dir, "import " + csv + " --clearance 0.1mm --direction up -o " + h5);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Rubid(dir, "info " + h5);
  EXPECT_NE(r.out.find("missing keyphasor pulse"), std::string::npos) << r.out;
}

struct BadImport {
  std::string what, csv_text, args;
  std::vector<std::string> expect;  // substrings of stderr
};

TEST(ImportCli, BadInputFailsWithMessageAndLeavesNoOutput) {
  const std::string h = "time_s,x_um,y_um,keyphasor_V\n";
  SyntheticSpec few = RunUp();
  few.rpm0 = 120.0;  // 2 rev/s for 1.2 s: two keyphasor pulses
  few.rate_rpm_per_s = 0.0;
  few.duration_s = 1.2;
  std::ostringstream few_csv;
  {
    TempDir tmp;
    WriteCsv(MakeSynthetic(few), tmp.File("f.csv"));
    few_csv << Slurp(tmp.File("f.csv"));
  }
  const std::string ok = " --clearance 0.1mm --direction up";
  const std::vector<BadImport> cases = {
      {"missing column", "time_s,x_um,keyphasor_V\n0,1,0\n", ok, {":1:", "no y_<unit> column"}},
      {"unknown unit", "time_s,x_inch,y_um,keyphasor_V\n0,1,2,0\n", ok, {":1:", "unknown unit 'inch'"}},
      {"no unit", "time_s,x,y_um,keyphasor_V\n0,1,2,0\n", ok, {":1:", "has no unit"}},
      {"non-numeric", h + "0,1,2,0\n0.001,1,x2,0\n", ok, {":3:", "column 3 (y_um)", "not a number"}},
      {"NaN", h + "0,1,2,0\n0.001,NaN,2,0\n", ok, {":3:", "NaN"}},
      {"Inf", h + "0,1,2,0\n0.001,1,2,inf\n", ok, {":3:", "Inf"}},
      {"time not increasing", h + "0,1,2,0\n0.002,1,2,0\n0.001,1,2,0\n", ok, {":4:", "does not increase"}},
      {"ragged", h + "0,1,2,0\n0.001,1,2\n", ok, {":3:", "ragged"}},
      {"empty", "", ok, {"empty file"}},
      {"too few pulses", few_csv.str(), ok, {"keyphasor_V", "only 2 keyphasor pulses"}},
      {"speed out of range", "time_s,x_um,y_um,speed_rpm\n0,1,2,1000\n0.001,1,2,2e5\n", ok,
       {":3:", "out of range"}},
      {"no pulses", h + "0,1,2,0\n0.001,1,2,0\n0.002,1,2,0\n0.003,1,2,0\n", ok, {"no pulses"}},
      {"bad clearance", h + "0,1,2,0\n", " --clearance 0.1 --direction up", {"--clearance", "100.000 mm"}},
      {"bad direction", h + "0,1,2,0\n", " --clearance 0.1mm --direction sideways", {"--direction 'sideways'"}},
      {"bad angles", h + "0,1,2,0\n", ok + " --probe-angles 45", {"--probe-angles"}},
      {"parallel angles", h + "0,1,2,0\n", ok + " --probe-angles 45,45", {"parallel"}},
  };
  for (const BadImport& c : cases) {
    TempDir dir;
    const std::string csv = dir.File("rec.csv"), h5 = dir.File("out.h5");
    WriteText(csv, c.csv_text);
    const CliRun r = Rubid(dir, "import " + csv + c.args + " -o " + h5);
    EXPECT_NE(r.exit_code, 0) << c.what;
    EXPECT_NE(r.err.find("rubid import: error: "), std::string::npos) << c.what << ": " << r.err;
    for (const std::string& e : c.expect)
      EXPECT_NE(r.err.find(e), std::string::npos) << c.what << ": '" << r.err << "' lacks '" << e << "'";
    if (c.what.rfind("bad", 0) != 0 && c.what != "parallel angles")
      EXPECT_NE(r.err.find(csv), std::string::npos) << c.what << ": " << r.err;
    EXPECT_EQ(dir.List(), std::vector<std::string>{"rec.csv"}) << c.what;  // no output, no temporary
  }
  TempDir dir;
  const CliRun r = Rubid(dir, "import " + dir.File("absent.csv") + ok + " -o " + dir.File("o.h5"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("absent.csv: no such file"), std::string::npos) << r.err;
  EXPECT_TRUE(dir.List().empty());
}

TEST(ImportCli, InfoAndAppendRefuseFilesThatAreNotStores) {
  TempDir dir;
  const std::string csv = dir.File("run.csv"), good = dir.File("good.h5");
  WriteCsv(MakeSynthetic(RunUp()), csv);
  ASSERT_EQ(Rubid(dir, "import " + csv + " --clearance 0.1mm --direction up -o " + good).exit_code, 0);
  std::filesystem::copy_file(good, dir.File("truncated.h5"));
  std::filesystem::resize_file(dir.File("truncated.h5"), std::filesystem::file_size(good) / 3);
  WriteText(dir.File("empty.h5"), "");
  WriteText(dir.File("text.h5"), "not hdf5 at all\n");
  // Another format and another version: a store with its root attributes rewritten.
  for (const auto& [name, attr, value] :
       std::vector<std::tuple<std::string, std::string, int>>{{"other.h5", "format", 0},
                                                              {"v9.h5", "format_version", 9}}) {
    std::filesystem::copy_file(good, dir.File(name));
    hid_t f = H5Fopen(dir.File(name).c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Adelete(f, attr.c_str());
    hid_t space = H5Screate(H5S_SCALAR);
    if (attr == "format") {
      hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, H5T_VARIABLE);
      const char* other = "netcdf-ish";
      hid_t a = H5Acreate2(f, "format", t, space, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(a, t, &other);
      H5Aclose(a);
      H5Tclose(t);
    } else {
      hid_t a = H5Acreate2(f, "format_version", H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(a, H5T_NATIVE_INT, &value);
      H5Aclose(a);
    }
    H5Sclose(space);
    H5Fclose(f);
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"truncated.h5", "truncated"},
      {"empty.h5", "empty file"},
      {"text.h5", "not an HDF5 file"},
      {"other.h5", "format is 'netcdf-ish'"},
      {"v9.h5", "format_version 9"},
      {"absent.h5", "no such file"},
  };
  for (const auto& [name, expect] : cases) {
    const std::string path = dir.File(name);
    CliRun r = Rubid(dir, "info " + path);
    EXPECT_NE(r.exit_code, 0) << name;
    EXPECT_NE(r.err.find(path + ": "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << name << ": " << r.err;
    EXPECT_EQ(r.err.find("HDF5-DIAG"), std::string::npos) << r.err;  // HDF5's own printing is off
    if (name == "absent.h5") continue;
    const auto before = std::filesystem::file_size(path);
    r = Rubid(dir, "import " + csv + " --clearance 0.1mm --direction up --name x --append -o " + path);
    EXPECT_NE(r.exit_code, 0) << name;
    EXPECT_NE(r.err.find(expect), std::string::npos) << name << ": " << r.err;
    EXPECT_EQ(std::filesystem::file_size(path), before) << name;
  }
  EXPECT_EQ(dir.List().size(), 7u);  // the inputs only
}

}  // namespace
}  // namespace rubid
