// The fuzz targets' checks on every file of their seed corpus (tests/fuzz/corpus/<name>/), in the
// normal suite and without libFuzzer: valid and broken examples, and every input a fuzzer once
// crashed on (regression_*), must end in a success or a clean error.
#define RUBID_FUZZ_NO_ENTRY
#include "fuzz/fuzz_csv.cpp"
#include "fuzz/fuzz_fit_config.cpp"
#include "fuzz/fuzz_store.cpp"
#include "fuzz/fuzz_units.cpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>

namespace rubid::fuzz {
namespace {

void ReplayCorpus(const std::string& name, int (*target)(const std::uint8_t*, std::size_t)) {
  const std::filesystem::path dir = std::filesystem::path(RUBID_SOURCE_DIR) / "tests/fuzz/corpus" / name;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 5u) << dir;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    try {
      target(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    } catch (const std::exception& e) {
      ADD_FAILURE() << f << ": " << e.what();
    }
  }
}

TEST(FuzzCorpus, CsvReaderAndImport) { ReplayCorpus("csv", FuzzCsv); }
TEST(FuzzCorpus, StoreReader) { ReplayCorpus("store", FuzzStore); }
TEST(FuzzCorpus, UnitValues) { ReplayCorpus("units", FuzzUnits); }
TEST(FuzzCorpus, FitConfig) { ReplayCorpus("fit_config", FuzzFitConfig); }

}  // namespace
}  // namespace rubid::fuzz
