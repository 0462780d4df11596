// `rubid map`: the CSV's rows are the stepped sweeps `rubid sweep --direction both` gives (the
// same pk-pk digits), the same bytes with one or two threads, the HDF5 and SVG outputs, and bad
// options refused before any work with no output left.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_support.h"

namespace {

namespace fs = std::filesystem;

using rubid::test::ShellRun;
using rubid::test::Slurp;

ShellRun Rubid(const fs::path& dir, const std::string& args) {
  return rubid::test::RunIn(dir, std::string("'") + RUBID_CLI + "' " + args);
}

fs::path TempDir(const std::string& name) { return rubid::test::TempDir("rubid_map_cli_", name); }

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::vector<std::vector<std::string>> Rows(const std::string& csv) {
  std::vector<std::vector<std::string>> rows;
  std::stringstream ss(csv);
  for (std::string line; std::getline(ss, line);) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

constexpr const char* kMap =
    "map --set e=60um --from 1500 --to 1700 --step 50 --param d --param-from 0.1mm "
    "--param-to 0.5mm --param-count 2 --measure-revs 24";

TEST(MapCli, RowsAreTheSteppedSweepsOfEachColumn) {
  const fs::path d = TempDir("rows");
  ShellRun r = Rubid(d, std::string(kMap) + " -o m.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = Rows(Slurp(d / "m.csv"));
  ASSERT_EQ(rows.size(), 1u + 2 * 2 * 5);
  EXPECT_EQ(Slurp(d / "m.csv").substr(0, Slurp(d / "m.csv").find('\n')),
            "speed_rpm,d_um,direction,motion,period_revs,pp_x_um,pp_y_um,lle_per_rev,message");
  for (const char* dval : {"0.1mm", "0.5mm"}) {
    r = Rubid(d, std::string("sweep --set e=60um --set d=") + dval +
                     " --from 1500 --to 1700 --step 50 --direction both --settle-revs 150 "
                     "--measure-revs 24 -o s.csv");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto sweep = Rows(Slurp(d / "s.csv"));
    ASSERT_EQ(sweep.size(), 11u);
    const std::string um = dval == std::string("0.1mm") ? "100" : "500";
    int matched = 0;
    for (size_t i = 1; i < sweep.size(); ++i) {  // direction,speed_rpm,pp_x_um,pp_y_um,...
      for (const auto& row : rows) {
        if (row.size() < 8 || row[1] != um || row[2] != sweep[i][0] || row[0] != sweep[i][1]) continue;
        EXPECT_EQ(row[5], sweep[i][2]) << um << " " << row[2] << " " << row[0];
        EXPECT_EQ(row[6], sweep[i][3]) << um << " " << row[2] << " " << row[0];
        EXPECT_EQ(row[4], sweep[i][sweep[i].size() - 2]);  // period_revs
        ++matched;
      }
    }
    EXPECT_EQ(matched, 10) << dval;
  }
}

// Two parameters: K_c stepped at a fixed speed, the CSV with both parameter columns.
TEST(MapCli, TwoParameterMapAtAFixedSpeed) {
  const fs::path d = TempDir("two");
  ShellRun r = Rubid(d, "map --sweep Kc --sweep-from 1000k --sweep-to 3000k --sweep-step 1000k "
                        "--speed 1800 --param d --param-from 0.1mm --param-to 0.2mm --param-count 2 "
                        "--measure-revs 24 -o m.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = Rows(Slurp(d / "m.csv"));
  ASSERT_EQ(rows.size(), 1u + 2 * 2 * 3);
  EXPECT_EQ(rows[0][0], "speed_rpm");
  EXPECT_EQ(rows[0][1], "Kc_xk");
  EXPECT_EQ(rows[0][2], "d_um");
  EXPECT_EQ(rows[1][0], "1800");
  EXPECT_EQ(rows[1][1], "1000");
  EXPECT_EQ(rows[1][2], "100");
  r = Rubid(d, "map --sweep Kc --sweep-from 1000k --sweep-to 3000k --sweep-step 1000k --from 1500 -o n.csv");
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(Contains(r.err, "the speed is fixed")) << r.err;
  r = Rubid(d, "map --sweep Kc --sweep-from 1000k --sweep-to 3000k -o n.csv");
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(Contains(r.err, "--sweep-step")) << r.err;
  EXPECT_FALSE(fs::exists(d / "n.csv"));
}

TEST(MapCli, SameBytesWithOneOrTwoThreads) {
  const fs::path d = TempDir("threads");
  ASSERT_EQ(Rubid(d, std::string(kMap) + " --threads 1 -o one.csv").code, 0);
  ASSERT_EQ(Rubid(d, std::string(kMap) + " --threads 2 -o two.csv").code, 0);
  EXPECT_EQ(Slurp(d / "one.csv"), Slurp(d / "two.csv"));
}

TEST(MapCli, WritesHdf5AndAColourMap) {
  const fs::path d = TempDir("formats");
  ShellRun r = Rubid(d, std::string(kMap) + " -o m.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  const hid_t f = H5Fopen((d / "m.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t set = H5Dopen2(f, "up/pp_y_um", H5P_DEFAULT);
  ASSERT_GE(set, 0);
  const hid_t space = H5Dget_space(set);
  hsize_t dims[2] = {0, 0};
  EXPECT_EQ(H5Sget_simple_extent_ndims(space), 2);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  EXPECT_EQ(dims[0], 2u);  // parameter values
  EXPECT_EQ(dims[1], 5u);  // speeds
  H5Sclose(space);
  H5Dclose(set);
  H5Fclose(f);
  r = Rubid(d, std::string(kMap) + " -o m.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string svg = Slurp(d / "m.svg");
  EXPECT_TRUE(Contains(svg, "<svg"));
  EXPECT_TRUE(Contains(svg, "up from rest"));
  EXPECT_TRUE(Contains(svg, "down from the top"));
  EXPECT_TRUE(Contains(svg, "period 2"));
}

TEST(MapCli, RefusesBadOptionsWithoutOutput) {
  const fs::path d = TempDir("refuse");
  struct Case {
    std::string args, says;
  };
  const std::vector<Case> cases = {
      {"map --param zeta -o m.csv", "--param zeta"},
      {"map --param d --param-from 0.1kg -o m.csv", "--param-from"},
      {"map --param d --set d=0.2mm -o m.csv", "also fixed by --set"},
      {"map --param nu -o m.csv", "no such parameter"},
      {"map --step 0 -o m.csv", "--step"},
      {"map --param-count 0 -o m.csv", "--param-count"},
      {"map --threads 0 -o m.csv", "--threads"},
  };
  for (const Case& c : cases) {
    const ShellRun r = Rubid(d, c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_TRUE(Contains(r.err, c.says)) << c.args << ": " << r.err;
    EXPECT_FALSE(fs::exists(d / "m.csv")) << c.args;
  }
}

}  // namespace
