#include "rubid/measurements/csv_reader.h"

#include <gtest/gtest.h>

#include <sstream>

#include "measurement_fixtures.h"

namespace rubid {
namespace {

using testing::TempDir;
using testing::WriteText;

TEST(CsvReader, ReadsColumnsInAnyOrderAndConvertsUnits) {
  TempDir dir;
  const std::string path = dir.File("rec.csv");
  WriteText(path,
            "keyphasor_V,y_mil,comment,time_s,x_mm\n"
            "-0.1,1.0,a,0.000,0.010\n"
            "-10,2.0,b,0.001,-0.020\n"
            "0.05,-0.5,c,0.002,0.030\n");
  RawRecord r;
  std::vector<std::string> warnings;
  std::string error;
  ASSERT_TRUE(ReadRawCsv(path, CsvReadOptions(), &r, &warnings, &error)) << error;
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.reference, SpeedReference::kKeyphasor);
  EXPECT_DOUBLE_EQ(r.time_s[2], 0.002);
  EXPECT_NEAR(r.x_m[1], -20e-6, 1e-12);
  EXPECT_NEAR(r.y_m[0], 25.4e-6, 1e-12);
  EXPECT_NEAR(r.y_m[2], -12.7e-6, 1e-12);
  EXPECT_FLOAT_EQ(r.keyphasor_V[1], -10.0f);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("comment"), std::string::npos);
  EXPECT_NE(warnings[0].find("column 3"), std::string::npos);
}

TEST(CsvReader, StreamsInSmallBlocksAcrossChunkBoundaries) {
  TempDir dir;
  const std::string path = dir.File("big.csv");
  std::ostringstream s;
  s << "time_s,x_um,y_um,speed_rpm\n";
  const int rows = 5000;
  for (int i = 0; i < rows; ++i) s << i * 1e-3 << "," << 0.5 * i << "," << -0.25 * i << ",1500\n";
  WriteText(path, s.str());
  CsvReadOptions small;
  small.chunk_bytes = 4096;  // lines straddle chunk ends many times
  small.block_rows = 37;
  CsvRecordReader reader;
  std::string error;
  ASSERT_TRUE(reader.Open(path, small, &error)) << error;
  EXPECT_EQ(reader.layout().reference_kind, SpeedReference::kSpeedRpm);
  RawBlock block;
  bool done = false;
  int seen = 0, blocks = 0;
  while (!done) {
    ASSERT_TRUE(reader.Next(&block, &done, &error)) << error;
    EXPECT_LE(block.size(), small.block_rows);
    for (std::size_t k = 0; k < block.size(); ++k, ++seen) {
      ASSERT_NEAR(block.time_s[k], seen * 1e-3, 1e-12);
      ASSERT_NEAR(block.x_m[k], 0.5e-6 * seen, 1e-9);
      ASSERT_NEAR(block.y_m[k], -0.25e-6 * seen, 1e-9);
    }
    ++blocks;
  }
  EXPECT_EQ(seen, rows);
  EXPECT_GE(blocks, rows / 37);
  EXPECT_EQ(reader.bytes_consumed(), reader.file_bytes());
}

TEST(CsvReader, AcceptsCrlfSemicolonsCommentsBomAndNoFinalNewline) {
  TempDir dir;
  const std::string path = dir.File("win.csv");
  WriteText(path,
            "\xEF\xBB\xBF# exported by DAQ\r\n"
            "\"time_s\";\"x_um\";\"y_um\";\"speed_rpm\"\r\n"
            "0.0;1.5;2.5;100\r\n"
            "\r\n"
            "# pause\r\n"
            "0.5; +2.5 ;3.5;200");
  RawRecord r;
  std::string error;
  ASSERT_TRUE(ReadRawCsv(path, CsvReadOptions(), &r, nullptr, &error)) << error;
  ASSERT_EQ(r.size(), 2u);
  EXPECT_NEAR(r.x_m[1], 2.5e-6, 1e-12);
  EXPECT_FLOAT_EQ(r.speed_rpm[1], 200.0f);
}

struct BadCase {
  const char* what;
  std::string text;
  std::vector<std::string> expect;  // substrings of the error, besides the file name
};

TEST(CsvReader, BadInputGivesErrorNamingFileLineAndProblem) {
  const std::string h = "time_s,x_um,y_um,keyphasor_V\n";
  const std::vector<BadCase> cases = {
      {"empty", "", {"empty file"}},
      {"comments only", "# nothing\n\n", {"empty file"}},
      {"header only", h, {"no data rows"}},
      {"missing y", "time_s,x_um,keyphasor_V\n0,1,0\n", {":1:", "no y_<unit> column"}},
      {"missing reference", "time_s,x_um,y_um\n0,1,2\n", {"keyphasor_V or speed_rpm"}},
      {"missing time", "t,x_um,y_um,keyphasor_V\n0,1,2,3\n", {"no time_s column"}},
      {"no unit", "time_s,x,y_um,keyphasor_V\n0,1,2,3\n", {":1:", "column 2 'x'", "has no unit"}},
      {"unknown unit", "time_s,x_in,y_um,keyphasor_V\n0,1,2,3\n", {"column 2 'x_in'", "unknown unit 'in'"}},
      {"time unit", "time_ms,x_um,y_um,keyphasor_V\n0,1,2,3\n", {"time_s"}},
      {"keyphasor unit", "time_s,x_um,y_um,keyphasor_mV\n0,1,2,3\n", {"keyphasor_V"}},
      {"speed unit", "time_s,x_um,y_um,speed_hz\n0,1,2,3\n", {"speed_rpm"}},
      {"duplicate", "time_s,x_um,x_mm,y_um,keyphasor_V\n0,1,1,2,3\n", {"repeats column 2"}},
      {"non-numeric", h + "0,1,2,0\n0.1,abc,2,0\n", {":3:", "column 2 (x_um)", "not a number: 'abc'"}},
      {"empty cell", h + "0,1,,0\n", {":2:", "column 3 (y_um)", "empty cell"}},
      {"NaN", h + "0,1,2,0\n0.1,1,nan,0\n", {":3:", "column 3", "NaN"}},
      {"Inf", h + "0,1,2,0\n0.1,1,2,-inf\n", {":3:", "column 4", "Inf"}},
      {"time equal", h + "0,1,2,0\n0.1,1,2,0\n0.1,1,2,0\n", {":4:", "does not increase"}},
      {"time backwards", h + "0,1,2,0\n0.2,1,2,0\n0.1,1,2,0\n", {":4:", "time_s", "does not increase"}},
      {"ragged short", h + "0,1,2,0\n0.1,1,2\n", {":3:", "3 cells, the header has 4"}},
      {"ragged long", h + "0,1,2,0,9\n", {":2:", "5 cells"}},
      {"speed negative", "time_s,x_um,y_um,speed_rpm\n0,1,2,-5\n", {":2:", "out of range"}},
      {"speed huge", "time_s,x_um,y_um,speed_rpm\n0,1,2,1e6\n", {":2:", "out of range"}},
      {"overflow", h + "0,1e400,2,0\n", {":2:", "out of range"}},
  };
  TempDir dir;
  for (const BadCase& c : cases) {
    const std::string path = dir.File("bad.csv");
    WriteText(path, c.text);
    RawRecord r;
    std::string error;
    EXPECT_FALSE(ReadRawCsv(path, CsvReadOptions(), &r, nullptr, &error)) << c.what;
    EXPECT_NE(error.find(path), std::string::npos) << c.what << ": " << error;
    for (const std::string& e : c.expect)
      EXPECT_NE(error.find(e), std::string::npos) << c.what << ": '" << error << "' lacks '" << e << "'";
  }
}

TEST(CsvReader, MissingFileIsAnError) {
  RawRecord r;
  std::string error;
  EXPECT_FALSE(ReadRawCsv("/nonexistent/rec.csv", CsvReadOptions(), &r, nullptr, &error));
  EXPECT_NE(error.find("/nonexistent/rec.csv: no such file"), std::string::npos) << error;
}

TEST(CsvReader, LengthUnits) {
  double s = 0.0;
  EXPECT_TRUE(LengthUnitToMetres("mil", &s));
  EXPECT_DOUBLE_EQ(s, 25.4e-6);
  EXPECT_TRUE(LengthUnitToMetres("\xC2\xB5m", &s));
  EXPECT_DOUBLE_EQ(s, 1e-6);
  EXPECT_FALSE(LengthUnitToMetres("inch", &s));
}

}  // namespace
}  // namespace rubid
