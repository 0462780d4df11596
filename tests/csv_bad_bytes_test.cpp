// What the CSV reader says about files that are not CSV text at all, or are huge: found while
// fuzzing (tests/fuzz/fuzz_csv.cpp) and by feeding rubid import a store and a 5 kB header. The
// message names the file and the problem, and stays short and printable whatever the bytes.
#include <gtest/gtest.h>
#include <iterator>

#include "measurement_fixtures.h"
#include "rubid/measurements/csv_reader.h"

namespace rubid {
namespace {

using testing::TempDir;
using testing::WriteText;

std::string ErrorFor(const std::string& text, std::size_t chunk = 1 << 20) {
  TempDir dir;
  const std::string path = dir.File("r.csv");
  WriteText(path, text);
  CsvReadOptions o;
  o.chunk_bytes = chunk;
  RawRecord r;
  std::string error;
  EXPECT_FALSE(ReadRawCsv(path, o, &r, nullptr, &error));
  EXPECT_EQ(error.rfind(path + ":", 0), 0u) << error;
  return error.substr(path.size());
}

TEST(CsvBadBytes, AStoreGivenAsACsvIsNamedAsSuch) {
  const std::string store = std::string(RUBID_SOURCE_DIR) + "/tests/fuzz/corpus/store/valid_simulated.h5";
  std::ifstream in(store, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(ErrorFor(bytes), ":1: an HDF5 file (a measurement store? see rubid info), not a CSV record");
}

TEST(CsvBadBytes, BinaryHeaderIsRefused) {
  EXPECT_EQ(ErrorFor(std::string("time_s,x_um\0\0\0,y_um\n", 20)),
            ":1: binary data (a NUL byte in the header row), not a CSV record");
}

TEST(CsvBadBytes, LongHeaderIsShownShort) {
  const std::string e = ErrorFor(std::string(5000, 'a') + "\n0\n");
  EXPECT_NE(e.find("no time_s column (header is '" + std::string(60, 'a') + "... (5000 bytes)')"),
            std::string::npos) << e;
  EXPECT_LT(e.size(), 200u);
}

TEST(CsvBadBytes, ControlAndInvalidBytesAreEscapedUtf8IsKept) {
  std::string e = ErrorFor("time_s,x_\xff\x01m,y_um,keyphasor_V\n0,1,2,3\n");
  EXPECT_NE(e.find("column 2 'x_\\xff\\x01m': unknown unit"), std::string::npos) << e;
  e = ErrorFor("time_s,x_\xC2\xB5mm,y_um,keyphasor_V\n0,1,2,3\n");
  EXPECT_NE(e.find("column 2 'x_\xC2\xB5mm': unknown unit"), std::string::npos) << e;
  e = ErrorFor("time_s,x_um,y_um,keyphasor_V\n0,1,\x1b[31m,3\n");
  EXPECT_NE(e.find(":2: column 3 (y_um): not a number: '\\x1b[31m'"), std::string::npos) << e;
}

TEST(CsvBadBytes, LineLongerThanTheChunkIsRefused) {
  const std::string e = ErrorFor("time_s,x_um,y_um,keyphasor_V\n0,1,2," + std::string(5000, '3') + "\n", 4096);
  EXPECT_EQ(e, ":2: line longer than 4096 bytes (is this a CSV file?)");
}

}  // namespace
}  // namespace rubid
