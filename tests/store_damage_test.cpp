// Damaged stores that make the HDF5 library itself crash (SIGSEGV) or loop forever, found by
// the store fuzzer (tests/fuzz/fuzz_store.cpp): each read is probed in a child process, so the
// program reports the damage instead of crashing or hanging, and an append leaves the file alone.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "measurement_fixtures.h"
#include "rubid/measurements/store.h"

namespace rubid {
namespace {

using testing::TempDir;

const std::string kSegv = std::string(RUBID_TEST_DATA) + "/damaged_store_hdf5_segv.h5";
const std::string kLoop = std::string(RUBID_TEST_DATA) + "/damaged_store_hdf5_loop.h5";

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(StoreDamage, HdfCrashIsAnErrorNotACrash) {
  std::vector<Sweep> sweeps;
  std::string error;
  EXPECT_FALSE(ReadStore(kSegv, false, &sweeps, &error));
  EXPECT_EQ(error.rfind(kSegv + ": the HDF5 library crashed reading it (signal 11", 0), 0u) << error;
  EXPECT_NE(error.find("the file is damaged"), std::string::npos) << error;
  EXPECT_TRUE(sweeps.empty());
  // The file opens (the damage is deeper): only the full read meets it.
  EXPECT_TRUE(CheckStore(kSegv, &error)) << error;
  RawRecord raw;
  EXPECT_FALSE(ReadRaw(kSegv, "sim_up", &raw, &error));  // a simulated sweep: no raw channels
  EXPECT_EQ(error.rfind(kSegv + ": ", 0), 0u) << error;
}

TEST(StoreDamage, HdfLoopIsAnErrorNotAHang) {
  StoreReadOptions o;
  o.timeout_s = 1.0;
  std::string error;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(CheckStore(kLoop, &error, o));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(error.find("did not finish within 1 s"), std::string::npos) << error;
  EXPECT_LT(s, 10.0);
  std::vector<Sweep> sweeps;
  EXPECT_FALSE(ReadStore(kLoop, true, &sweeps, &error, o));
  EXPECT_NE(error.find("did not finish"), std::string::npos) << error;
  o.timeout_s = -1;
  EXPECT_FALSE(ReadStore(kLoop, true, &sweeps, &error, o));
  EXPECT_NE(error.find("timeout must be >= 0"), std::string::npos) << error;
}

// Found by fuzz_store in rubid's own code: a damaged dataspace claimed 2^36 doubles (or 2^40
// strings), allocated before reading (bad_alloc in a release build, an ASan abort under it).
// Now the claimed size is checked against what the file stores first.
TEST(StoreDamage, ImpossibleDatasetLengthIsRefusedBeforeAllocating) {
  const std::string dir = std::string(RUBID_SOURCE_DIR) + "/tests/fuzz/corpus/store/";
  for (const char* name : {"regression_huge_dataset_length.h5", "regression_huge_string_count.h5"}) {
    std::vector<Sweep> sweeps;
    std::string error;
    EXPECT_FALSE(ReadStore(dir + name, true, &sweeps, &error)) << name;
    EXPECT_NE(error.find("values ("), std::string::npos) << error;
    EXPECT_NE(error.find("bytes of it: damaged"), std::string::npos) << error;
  }
}

// A good store reads the same with and without the probe.
TEST(StoreDamage, IsolationChangesNothingForAGoodStore) {
  const std::string good = std::string(RUBID_SOURCE_DIR) + "/tests/fuzz/corpus/store/valid_measured_raw.h5";
  std::vector<Sweep> a, b;
  std::string error;
  ASSERT_TRUE(ReadStore(good, true, &a, &error)) << error;
  StoreReadOptions direct;
  direct.isolate = false;
  ASSERT_TRUE(ReadStore(good, true, &b, &error, direct)) << error;
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  ASSERT_TRUE(a[0].raw && b[0].raw);
  EXPECT_EQ(a[0].raw->x_m, b[0].raw->x_m);
  EXPECT_EQ(a[0].reduced.rows(), b[0].reduced.rows());
  // A clean error (not a crash) is the same either way.
  const std::string text = std::string(RUBID_SOURCE_DIR) + "/tests/fuzz/corpus/store/broken_other_format.h5";
  std::string e1, e2;
  EXPECT_FALSE(ReadStore(text, false, &a, &e1));
  EXPECT_FALSE(ReadStore(text, false, &b, &e2, direct));
  EXPECT_EQ(e1, e2);
}

int Rubid(const std::string& args, std::string* err) {
  const std::string file = ::testing::TempDir() + "rubid_store_damage.err";
  const int status = std::system((std::string(RUBID_CLI) + " " + args + " >/dev/null 2>" + file).c_str());
  *err = Slurp(file);
  std::remove(file.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(StoreDamage, InfoAndAppendReportTheDamage) {
  std::string err;
  EXPECT_EQ(Rubid("info " + kSegv, &err), 1);
  EXPECT_NE(err.find("rubid info: error: " + kSegv + ": the HDF5 library crashed"), std::string::npos) << err;

  TempDir dir;
  const std::string copy = dir.File("m.h5"), csv = dir.File("r.csv");
  std::filesystem::copy_file(kSegv, copy);
  testing::SyntheticSpec spec;
  spec.duration_s = 1.0;
  testing::WriteCsv(testing::MakeSynthetic(spec), csv);
  const std::string before = Slurp(copy);
  EXPECT_EQ(Rubid("import " + csv + " --clearance 0.1mm --direction up --append -o " + copy, &err), 1);
  EXPECT_NE(err.find("--append: " + copy + ": the HDF5 library crashed"), std::string::npos) << err;
  EXPECT_EQ(Slurp(copy), before);
  EXPECT_EQ(dir.List().size(), 2u);  // no temporary
}

}  // namespace
}  // namespace rubid
