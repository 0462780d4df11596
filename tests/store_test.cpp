#include "rubid/measurements/store.h"
#include "rubid/features/feature_table.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>

#include "measurement_fixtures.h"

namespace rubid {
namespace {

using testing::TempDir;

Sweep MakeSweep(const std::string& name, bool with_raw) {
  Sweep s;
  s.info.name = name;
  s.info.clearance_m = 1e-4;
  s.info.direction = SweepDirection::kDown;
  s.info.probe_angle_x_deg = -45.0;
  s.info.probe_angle_y_deg = 45.0;
  s.info.source = name + ".csv";
  s.info.rig_k_N_per_m = 36000.0;
  s.info.bin_rpm = 10.0;
  s.info.samples_per_rev = 128;
  s.info.slow_roll = "vector";
  s.info.noise_estimate_m = 0.7e-6;
  s.info.findings = {"missing keyphasor pulse at t = 1 s", "ünïcödé note"};
  std::vector<Features> bins(3);
  for (int i = 0; i < 3; ++i) {
    bins[i].speed_rpm = 2000.0 - 10.0 * i;
    bins[i].n_revs = 30 + i;
    bins[i].pp_x = (100.0 + i) * 1e-6;
    bins[i].phase_1x_x = 350.0 + 10.0 * i;  // wraps: unwrapped 350, 360, 370
    bins[i].period = i + 1;
  }
  s.reduced = MakeReducedTable(bins);
  if (with_raw) {
    s.revolution_start_s = {0.0, 0.03, 0.06, 0.09};
    s.revolution_used = {1, 0, 1};
    s.angle_start_s = {0.0001, 0.0301, 0.0599, 0.0902};
    s.angle_breaks_rev = {1.25};
    s.angle_sample_interval_s = 1e-4;
    RawRecord raw;
    for (int i = 0; i < 100000; ++i) {
      raw.time_s.push_back(i * 1e-4);
      raw.x_m.push_back(static_cast<float>(1e-4 * std::sin(i * 0.01)));
      raw.y_m.push_back(static_cast<float>(1e-4 * std::cos(i * 0.01)));
      raw.keyphasor_V.push_back(i % 300 < 10 ? -10.0f : 0.0f);
    }
    s.raw = std::move(raw);
  }
  return s;
}

TEST(Store, RoundTripsSweepsWithAndWithoutRaw) {
  TempDir dir;
  const std::string path = dir.File("m.h5");
  Sweep measured = MakeSweep("up01", true);
  Sweep simulated = MakeSweep("sim", false);
  simulated.info.synthetic = true;
  simulated.info.synthesis = {{"law", std::string("piecewise")},
                              {"Kc_N_per_m", 7e7},
                              {"seed", std::int64_t{1234567890123}}};
  std::string error;
  ASSERT_TRUE(WriteStore(path, {measured, simulated}, StoreOptions(), &error)) << error;
  EXPECT_TRUE(CheckStore(path, &error)) << error;

  std::vector<Sweep> back;
  ASSERT_TRUE(ReadStore(path, false, &back, &error)) << error;
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].info.name, "up01");  // in writing order
  EXPECT_EQ(back[1].info.name, "sim");
  const SweepInfo& a = back[0].info;
  EXPECT_FALSE(a.synthetic);
  EXPECT_DOUBLE_EQ(a.clearance_m, 1e-4);
  EXPECT_EQ(a.direction, SweepDirection::kDown);
  EXPECT_DOUBLE_EQ(a.probe_angle_x_deg, -45.0);
  EXPECT_DOUBLE_EQ(a.probe_angle_y_deg, 45.0);
  EXPECT_EQ(a.source, "up01.csv");
  EXPECT_DOUBLE_EQ(a.rig_k_N_per_m, 36000.0);
  EXPECT_EQ(a.samples_per_rev, 128);
  EXPECT_EQ(a.slow_roll, "vector");
  EXPECT_EQ(a.findings, measured.info.findings);
  EXPECT_FALSE(back[0].raw.has_value());  // raw only on demand

  // The reduced table: same columns in the same order, values, units, integer columns.
  const ReducedTable& t = back[0].reduced;
  ASSERT_EQ(t.columns.size(), measured.reduced.columns.size());
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    EXPECT_EQ(t.columns[c].name, measured.reduced.columns[c].name);
    EXPECT_EQ(t.columns[c].unit, measured.reduced.columns[c].unit);
    EXPECT_EQ(t.columns[c].integer, measured.reduced.columns[c].integer);
    EXPECT_EQ(t.columns[c].values, measured.reduced.columns[c].values) << t.columns[c].name;
  }
  EXPECT_DOUBLE_EQ(t.Find("phase_1x_x_deg")->values[2], 370.0);
  EXPECT_EQ(back[0].revolution_start_s, measured.revolution_start_s);
  EXPECT_EQ(back[0].revolution_used, measured.revolution_used);
  EXPECT_EQ(back[0].angle_start_s, measured.angle_start_s);
  EXPECT_EQ(back[0].angle_breaks_rev, measured.angle_breaks_rev);
  EXPECT_DOUBLE_EQ(back[0].angle_sample_interval_s, 1e-4);

  const SweepInfo& b = back[1].info;
  EXPECT_TRUE(b.synthetic);
  EXPECT_TRUE(back[1].revolution_start_s.empty());
  EXPECT_TRUE(back[1].angle_start_s.empty());
  ASSERT_EQ(b.synthesis.size(), 3u);
  for (const NamedValue& nv : b.synthesis) {
    if (nv.name == "law") EXPECT_EQ(std::get<std::string>(nv.value), "piecewise");
    else if (nv.name == "Kc_N_per_m") EXPECT_DOUBLE_EQ(std::get<double>(nv.value), 7e7);
    else if (nv.name == "seed") EXPECT_EQ(std::get<std::int64_t>(nv.value), 1234567890123);
    else ADD_FAILURE() << nv.name;
  }

  RawRecord raw;
  ASSERT_TRUE(ReadRaw(path, "up01", &raw, &error)) << error;
  EXPECT_EQ(raw.time_s, measured.raw->time_s);
  EXPECT_EQ(raw.x_m, measured.raw->x_m);
  EXPECT_EQ(raw.keyphasor_V, measured.raw->keyphasor_V);
  EXPECT_FALSE(ReadRaw(path, "sim", &raw, &error));
  EXPECT_NE(error.find("no raw channels"), std::string::npos) << error;
  std::vector<Sweep> with_raw;
  ASSERT_TRUE(ReadStore(path, true, &with_raw, &error)) << error;
  ASSERT_TRUE(with_raw[0].raw.has_value());
  EXPECT_EQ(with_raw[0].raw->y_m, measured.raw->y_m);

  // Raw channels are compressed: the file is smaller than the raw bytes (8 + 3 x 4 per sample).
  EXPECT_LT(std::filesystem::file_size(path), 100000u * 20u / 2u);
  EXPECT_EQ(dir.List().size(), 1u);  // no temporary left behind
}

TEST(Store, AppendAddsASweepAtomicallyAndRefusesDuplicates) {
  TempDir dir;
  const std::string path = dir.File("m.h5");
  std::string error;
  ASSERT_TRUE(AppendSweep(path, MakeSweep("a", false), StoreOptions(), &error)) << error;  // creates
  Sweep syn = MakeSweep("b", true);
  syn.info.synthetic = true;
  ASSERT_TRUE(AppendSweep(path, syn, StoreOptions(), &error)) << error;
  std::vector<Sweep> back;
  ASSERT_TRUE(ReadStore(path, true, &back, &error)) << error;
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].info.name, "a");
  EXPECT_EQ(back[1].info.name, "b");
  EXPECT_EQ(back[1].raw->time_s.size(), 100000u);

  // The root flag says a synthetic sweep is inside.
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t a = H5Aopen(f, "synthetic", H5P_DEFAULT);
  int synthetic = 0;
  H5Aread(a, H5T_NATIVE_INT, &synthetic);
  H5Aclose(a);
  H5Fclose(f);
  EXPECT_EQ(synthetic, 1);

  const auto before = std::filesystem::file_size(path);
  EXPECT_FALSE(AppendSweep(path, MakeSweep("a", false), StoreOptions(), &error));
  EXPECT_NE(error.find("a sweep named 'a' exists"), std::string::npos) << error;
  EXPECT_EQ(std::filesystem::file_size(path), before);
  EXPECT_EQ(dir.List().size(), 1u);
}

TEST(Store, FailedWriteLeavesNothingBehind) {
  TempDir dir;
  const std::string path = dir.File("m.h5");
  std::string error;
  EXPECT_FALSE(WriteStore(path, {MakeSweep("x", false), MakeSweep("x", false)}, StoreOptions(), &error));
  EXPECT_NE(error.find(path), std::string::npos);
  EXPECT_NE(error.find("exists"), std::string::npos) << error;
  EXPECT_FALSE(WriteStore(path, {MakeSweep("a/b", false)}, StoreOptions(), &error));
  EXPECT_NE(error.find("not usable"), std::string::npos) << error;
  EXPECT_TRUE(dir.List().empty());
}

// An HDF5 file with the given root attributes (format string, version integer), or none.
// The full spectrum goes in and comes back per reduced row; a sweep written without one (as
// every store before it) reads back without one, no error.
TEST(Store, FullSpectrumRoundTripsAndIsOptional) {
  TempDir dir;
  const std::string path = dir.File("fs.h5");
  Sweep with = MakeSweep("with", false), without = MakeSweep("without", false);
  std::vector<FullSpectrum> lines(3);
  for (int i = 0; i < 3; ++i) {
    lines[i].order = FullSpectrumOrders({});
    lines[i].n_revs = 30 + i;
    for (std::size_t k = 0; k < lines[i].order.size(); ++k)
      lines[i].amp_pp.push_back(k == 3 && i == 1 ? std::nan("") : (i + 1) * 1e-6 * lines[i].order[k]);
  }
  with.full_spectrum = MakeFullSpectrumTable(lines);
  std::string error;
  ASSERT_TRUE(WriteStore(path, {with, without}, StoreOptions(), &error)) << error;
  std::vector<Sweep> back;
  ASSERT_TRUE(ReadStore(path, false, &back, &error)) << error;
  ASSERT_TRUE(back[0].full_spectrum.has_value());
  const FullSpectrumTable& t = *back[0].full_spectrum;
  EXPECT_EQ(t.order, lines[0].order);
  EXPECT_EQ(t.n_revs, (std::vector<int>{30, 31, 32}));
  EXPECT_EQ(t.window, "rectangular");
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_NEAR(t.At(2, 0), 3.0 * -4.0, 1e-12);  // um: 3e-6 m x order -4
  EXPECT_TRUE(std::isnan(t.At(1, 3)));
  EXPECT_FALSE(back[1].full_spectrum.has_value());

  // A spectrum of another length than the table is refused at writing, naming it.
  with.full_spectrum->n_revs.pop_back();
  EXPECT_FALSE(WriteStore(dir.File("bad.h5"), {with}, StoreOptions(), &error));
  EXPECT_NE(error.find("full spectrum"), std::string::npos) << error;
}

void WriteForeignHdf5(const std::string& path, const char* format, int version) {
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t space = H5Screate(H5S_SCALAR);
  if (format) {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    hid_t a = H5Acreate2(f, "format", t, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, &format);
    H5Aclose(a);
    H5Tclose(t);
  }
  if (version) {
    hid_t a = H5Acreate2(f, "format_version", H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT, &version);
    H5Aclose(a);
  }
  H5Sclose(space);
  H5Fclose(f);
}

TEST(Store, UnreadableFilesGiveClearErrors) {
  TempDir dir;
  struct Case {
    std::string name, expect;
  };
  std::vector<Case> cases;
  WriteForeignHdf5(dir.File("other.h5"), "some-other-format", 1);
  cases.push_back({"other.h5", "format is 'some-other-format', not 'rubid-measurements'"});
  WriteForeignHdf5(dir.File("v2.h5"), kStoreFormat, 2);
  cases.push_back({"v2.h5", "format_version 2: this rubid reads version 1"});
  WriteForeignHdf5(dir.File("plain.h5"), nullptr, 0);
  cases.push_back({"plain.h5", "not a rubid measurement store"});
  testing::WriteText(dir.File("empty.h5"), "");
  cases.push_back({"empty.h5", "empty file"});
  testing::WriteText(dir.File("text.h5"), "time_s,x_um\n0,1\n");
  cases.push_back({"text.h5", "not an HDF5 file"});
  cases.push_back({"missing.h5", "no such file"});
  std::string error;
  ASSERT_TRUE(WriteStore(dir.File("good.h5"), {MakeSweep("a", true)}, StoreOptions(), &error));
  const auto size = std::filesystem::file_size(dir.File("good.h5"));
  std::filesystem::copy_file(dir.File("good.h5"), dir.File("truncated.h5"));
  std::filesystem::resize_file(dir.File("truncated.h5"), size / 2);
  cases.push_back({"truncated.h5", "truncated"});

  for (const Case& c : cases) {
    const std::string path = dir.File(c.name);
    std::vector<Sweep> sweeps;
    EXPECT_FALSE(CheckStore(path, &error)) << c.name;
    EXPECT_NE(error.find(path + ": "), std::string::npos) << error;
    EXPECT_NE(error.find(c.expect), std::string::npos) << c.name << ": " << error;
    EXPECT_FALSE(ReadStore(path, false, &sweeps, &error)) << c.name;
    EXPECT_NE(error.find(c.expect), std::string::npos) << c.name << ": " << error;
    // Appending to an unreadable file fails and leaves it as it was.
    if (std::filesystem::exists(path)) {
      const auto before = std::filesystem::file_size(path);
      EXPECT_FALSE(AppendSweep(path, MakeSweep("b", false), StoreOptions(), &error)) << c.name;
      EXPECT_EQ(std::filesystem::file_size(path), before);
    }
  }
  EXPECT_EQ(dir.List().size(), cases.size());  // no temporaries
}

TEST(Store, MissingAttributeIsNamedWithItsSweep) {
  TempDir dir;
  const std::string path = dir.File("m.h5");
  std::string error;
  ASSERT_TRUE(WriteStore(path, {MakeSweep("s1", false)}, StoreOptions(), &error)) << error;
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  H5Adelete_by_name(f, "/sweeps/s1", "clearance_m", H5P_DEFAULT);
  H5Fclose(f);
  std::vector<Sweep> back;
  EXPECT_FALSE(ReadStore(path, false, &back, &error));
  EXPECT_NE(error.find("/sweeps/s1: missing attribute 'clearance_m'"), std::string::npos) << error;
}

}  // namespace
}  // namespace rubid
