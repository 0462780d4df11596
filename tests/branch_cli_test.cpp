// rubid branch end to end: the CSV a user reads, the HDF5 file with the multipliers, and refusals
// of bad input with no output left behind.
#include <hdf5.h>
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli_test_support.h"
#include "measurements/hdf5_io.h"
#include "rubid/bifurcation/branch_output.h"

namespace rubid {
namespace {

using test::RunIn;
using test::TempDir;

std::vector<std::vector<std::string>> ReadCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    rows.push_back(cells);
  }
  return rows;
}

std::vector<double> ReadDataset(hid_t file, const std::string& name) {
  const hid_t d = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  const hid_t space = H5Dget_space(d);
  std::vector<double> v(H5Sget_simple_extent_npoints(space));
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(space);
  H5Dclose(d);
  return v;
}

// δ_b = 40 µm, d = 0.1 mm holds a period-4 isola with two Neimark–Sacker points: in the CSV a
// user reads, no branch lists a fold, period doubling or Neimark–Sacker point twice (same kind
// within 0.1 rpm at the same pk-pk), and the isola's Neimark–Sacker points are there.
TEST(BranchCli, BifurcationColumnListsEachPointOfABranchOnce) {
  const auto dir = TempDir("rubid_branch_", "isola");
  const auto r = RunIn(dir, std::string(RUBID_CLI) + " branch --set db=40um --set d=0.1mm -o b.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = ReadCsv(test::Slurp(dir / "b.csv"));
  ASSERT_GT(rows.size(), 50u);
  struct Mark {
    std::string branch, kind;
    double rpm, pp_x, pp_y;
  };
  std::vector<Mark> marks;
  int ns_period4 = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    const auto& c = rows[i];
    ASSERT_EQ(c.size(), 13u) << i;
    if (c[12].empty() || c[12] == "grazing") continue;
    const Mark m{c[0], c[12], std::stod(c[1]), std::stod(c[2]), std::stod(c[3])};
    for (const Mark& o : marks)
      EXPECT_FALSE(o.branch == m.branch && o.kind == m.kind && std::abs(o.rpm - m.rpm) < 0.1 &&
                   std::abs(o.pp_x - m.pp_x) < 0.5 && std::abs(o.pp_y - m.pp_y) < 0.5)
          << "branch " << m.branch << ": " << m.kind << " at " << m.rpm << " rpm twice";
    marks.push_back(m);
    ns_period4 += m.kind == "neimark-sacker" && c[8] == "4";
  }
  EXPECT_GE(ns_period4, 1);
}

TEST(BranchCli, PaperCaseCsvShowsTheBranchesAndTheirBifurcations) {
  const auto dir = TempDir("rubid_branch_", "csv");
  const auto r = RunIn(dir, std::string(RUBID_CLI) + " branch --set d=0.5mm --from 1200 --to 2000 -o b.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = ReadCsv(test::Slurp(dir / "b.csv"));
  ASSERT_GT(rows.size(), 50u);
  std::string header;
  for (size_t i = 0; i < rows[0].size(); ++i) header += (i ? "," : "") + rows[0][i];
  EXPECT_EQ(header, kBranchCsvHeader);
  int folds = 0, unstable = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 13u) << i;
    const double speed = std::stod(rows[i][1]), ppx = std::stod(rows[i][2]), ppy = std::stod(rows[i][3]);
    EXPECT_GE(speed, 1200 - 1e-6);
    EXPECT_LE(speed, 2000 + 1e-6);
    // Without contact the isotropic rotor's orbit is a circle.
    if (rows[i][9] == "0") EXPECT_NEAR(ppx, ppy, 1e-6 * ppx) << speed << " rpm";
    const bool stable = rows[i][10] == "1";
    EXPECT_EQ(stable, std::stod(rows[i][11]) <= 1 + 1e-6) << speed << " rpm";
    unstable += !stable;
    if (rows[i][12] == "fold") {
      ++folds;
      EXPECT_NEAR(speed, 1648.3, 1.0);  // where the linear branch grazes the 0.5 mm stop
    }
  }
  EXPECT_EQ(folds, 1);
  EXPECT_GT(unstable, 10);
  EXPECT_NE(r.err.find("branch 2"), std::string::npos) << r.err;
}

TEST(BranchCli, H5HoldsTheMultipliersOfEveryRow) {
  const auto dir = TempDir("rubid_branch_", "h5");
  const auto r = RunIn(dir, std::string(RUBID_CLI) +
                                " branch --set d=0.5mm --from 1500 --to 1700 -o b.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  const hid_t f = H5Fopen((dir / "b.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const auto speed = ReadDataset(f, "branch_1/speed_rpm");
  const auto re = ReadDataset(f, "branch_1/multipliers_re");
  const auto im = ReadDataset(f, "branch_1/multipliers_im");
  const auto max_mu = ReadDataset(f, "branch_1/max_abs_multiplier");
  // The string attributes, as the other rubid files write them (variable-length UTF-8).
  EXPECT_EQ(h5::ReadAttrString(f, "format"), "rubid-branch");
  EXPECT_EQ(h5::ReadAttrString(f, "law"), "piecewise");
  {
    const h5::Handle g = h5::OpenGroup(f, "branch_1");
    EXPECT_NE(h5::ReadAttrString(g.get(), "end").find(" rpm"), std::string::npos);  // why it ends, where
  }
  // The multipliers as points x 4.
  const hid_t d = H5Dopen2(f, "branch_1/multipliers_re", H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  hsize_t dims[2] = {0, 0};
  EXPECT_EQ(H5Sget_simple_extent_ndims(space), 2);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  EXPECT_EQ(dims[0], speed.size());
  EXPECT_EQ(dims[1], 4u);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
  ASSERT_GT(speed.size(), 10u);
  ASSERT_EQ(re.size(), 4 * speed.size());
  ASSERT_EQ(im.size(), 4 * speed.size());
  for (size_t i = 0; i < speed.size(); ++i) {
    double m = 0;
    for (int j = 0; j < 4; ++j) m = std::max(m, std::abs(std::complex<double>(re[4 * i + j], im[4 * i + j])));
    EXPECT_NEAR(m, max_mu[i], 1e-12) << speed[i] << " rpm";
  }
}

double ReadAttribute(hid_t file, const std::string& group, const std::string& name) {
  double v = NAN;
  const hid_t a = H5Aopen_by_name(file, group.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(a, 0) << group << "/" << name;
  H5Aread(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  return v;
}

TEST(BranchCli, H5NamesTheBranchSwitchedOntoAtAPeriodDoubling) {
  // e = 60 um, d = 0.1 mm seeded only at 1200 and 1600 rpm (both period 1): the period-2 branch
  // comes from the switch at the period-1 branch's period doubling.
  const auto dir = TempDir("rubid_branch_", "switch");
  const auto r = RunIn(dir, std::string(RUBID_CLI) +
                                " branch --set e=60um --from 1200 --to 1600 --sweep-step 1000 -o b.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  const hid_t f = H5Fopen((dir / "b.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  EXPECT_EQ(ReadAttribute(f, "branch_1", "from_branch"), 0);  // seeded
  EXPECT_EQ(ReadAttribute(f, "branch_1", "period_revs"), 1);
  EXPECT_EQ(ReadAttribute(f, "branch_2", "from_branch"), 1);
  EXPECT_EQ(ReadAttribute(f, "branch_2", "period_revs"), 2);
  const double at = ReadAttribute(f, "branch_2", "from_rpm");
  const auto speed = ReadDataset(f, "branch_1/speed_rpm");
  H5Fclose(f);
  // The doubling it was born at is a point of branch 1.
  double nearest = 1e9;
  for (double s : speed) nearest = std::min(nearest, std::abs(s - at));
  EXPECT_LT(nearest, 1e-9);
}

TEST(BranchCli, ParameterContinuationInContactStiffnessAtFixedSpeed) {
  const auto dir = TempDir("rubid_branch_", "param");
  const auto r = RunIn(dir, std::string(RUBID_CLI) +
                                " branch --set d=0.5mm --param Kc --param-from 100k --param-to 2000k"
                                " --rpm 2600 -o kc.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = ReadCsv(test::Slurp(dir / "kc.csv"));
  ASSERT_GT(rows.size(), 20u);
  EXPECT_EQ(rows[0][1], "Kc_N_m");
  ASSERT_EQ(rows[0].size(), 14u);
  int folds = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    const double kc = std::stod(rows[i][1]);
    EXPECT_GE(kc, 100 * 35000.0 * (1 - 1e-12));
    EXPECT_LE(kc, 2000 * 35000.0 * (1 + 1e-12));
    EXPECT_EQ(rows[i][2], "2600");
    // The orbit that never touches the stop does not see K_c.
    if (rows[i][10] == "0") EXPECT_NEAR(std::stod(rows[i][3]), std::stod(rows[1][3]), 1e-6) << i;
    folds += rows[i][13] == "fold";
  }
  // The rub branch folds where its fold in speed passes 2600 rpm (between 100 k and 2000 k).
  EXPECT_EQ(folds, 1);
}

TEST(BranchCli, SvgDrawsTheBifurcationDiagram) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) GTEST_SKIP() << "no gnuplot";
  const auto dir = TempDir("rubid_branch_", "svg");
  const auto r = RunIn(dir, std::string(RUBID_CLI) +
                                " branch --set d=0.5mm --from 1500 --to 1700 -o b.csv --svg b.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string svg = test::Slurp(dir / "b.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  // The legend names the periods: the rub branch and the free one (period 1), and the period-2
  // bubble between the rub branch's doublings.
  EXPECT_NE(svg.find("period 1"), std::string::npos);
  EXPECT_NE(svg.find("period 2"), std::string::npos);
  EXPECT_NE(svg.find("fold"), std::string::npos);
}

// The branch numbers and periods of a CSV's rows (columns branch, period_revs).
std::set<std::pair<int, int>> BranchesOf(const std::vector<std::vector<std::string>>& rows) {
  std::set<std::pair<int, int>> out;
  for (size_t i = 1; i < rows.size(); ++i) out.insert({std::stoi(rows[i][0]), std::stoi(rows[i][8])});
  return out;
}

TEST(BranchCli, SwitchPeriodDoublingOffTracesTheSeededBranchOnly) {
  // The case of H5NamesTheBranchSwitchedOntoAtAPeriodDoubling: with switching its period-2
  // branch comes from the period-1 branch's doubling; without, the period-1 branch alone.
  const auto dir = TempDir("rubid_branch_", "noswitch");
  const auto r = RunIn(dir, std::string(RUBID_CLI) + " branch --set e=60um --from 1200 --to 1600"
                                " --sweep-step 1000 --switch-period-doubling off -o b.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = ReadCsv(test::Slurp(dir / "b.csv"));
  EXPECT_EQ(BranchesOf(rows), (std::set<std::pair<int, int>>{{1, 1}}));
  int doublings = 0;
  for (size_t i = 1; i < rows.size(); ++i) doublings += rows[i][12] == "period-doubling";
  EXPECT_GE(doublings, 1);  // a doubling to switch at is there
}

TEST(BranchCli, MaxBranchesStopsTheSwitchingWithANote) {
  const auto dir = TempDir("rubid_branch_", "maxbranches");
  const auto r = RunIn(dir, std::string(RUBID_CLI) + " branch --set e=60um --from 1200 --to 1600"
                                " --sweep-step 1000 --max-branches 1 -o b.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("max_branches (1) reached: no switching at the period doubling"), std::string::npos)
      << r.err;
  EXPECT_EQ(BranchesOf(ReadCsv(test::Slurp(dir / "b.csv"))), (std::set<std::pair<int, int>>{{1, 1}}));
}

TEST(BranchCli, SeedFromLinearOffLeavesOutTheFreeBranchARampRides) {
  // The reference record's model (30 um dead band) over 1700-2100 rpm: sweeps from rest land on
  // the rub branch at both ends; only those started on the Jeffcott steady state find the
  // no-contact branch the down record rides.
  const auto dir = TempDir("rubid_branch_", "seedlinear");
  const std::string cmd = std::string(RUBID_CLI) + " branch --set db=30um --from 1700 --to 2100";
  const auto on = RunIn(dir, cmd + " -o on.csv");
  const auto off = RunIn(dir, cmd + " --seed-from-linear off -o off.csv");
  ASSERT_EQ(on.code, 0) << on.err;
  ASSERT_EQ(off.code, 0) << off.err;
  auto free_rows = [](const std::vector<std::vector<std::string>>& rows) {
    int n = 0;
    for (size_t i = 1; i < rows.size(); ++i) n += rows[i][9] == "0";
    return n;
  };
  const auto rows_on = ReadCsv(test::Slurp(dir / "on.csv"));
  const auto rows_off = ReadCsv(test::Slurp(dir / "off.csv"));
  EXPECT_GT(free_rows(rows_on), 5);
  EXPECT_EQ(free_rows(rows_off), 0);
  EXPECT_EQ(BranchesOf(rows_off).size() + 1, BranchesOf(rows_on).size());
}

TEST(BranchCli, RefusesBadInputAndWritesNothing) {
  const auto dir = TempDir("rubid_branch_", "bad");
  const std::string cli(RUBID_CLI);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--from 0", "--from 0: must be a finite speed > 0 rpm"},
      {"--from 1500 --to 1500", "--from 1500 --to 1500: the range must span at least 1 rpm"},
      {"--set bogus=1", "unknown parameter 'bogus'"},
      {"--sweep-step -5", "--sweep-step -5: must be > 0 rpm"},
      {"--samples-per-rev 4", "--samples-per-rev 4: must be in [8, 4096]"},
      {"--max-step 0", "--max-step 0: must be >= 0.001"},
      {"--settle-revs 2000000000", "the seeding sweeps would simulate 4.0000203e+09 revolutions"},
      {"--param Kc --param-from 1k", "--param Kc: give the fixed speed, --rpm > 0"},
      {"--param Kc --param-to 2k --rpm 1600", "--param Kc: --param-from is required"},
      {"--param bogus --param-from 1 --param-to 2 --rpm 1600", "--param bogus: not a parameter"},
      {"--rpm 1600", "belong to a parameter continuation: give --param NAME"},
      {"--param Kc --param-from 1k --param-to 2k --rpm 1600 --from 1300",
       "--param Kc: --from/--to are a speed range"},
      {"--param Kc --param-from 1k --param-to zz --rpm 1600", "--param-to 'Kc=zz'"},
      {"--param Kc --param-from 1k --param-to 1k --rpm 1600", "the range is empty"},
      {"--param nu --param-from 0.1 --param-to 0.5 --rpm 1600", "the piecewise law has no nu"},
      {"--param d --param-from 0 --param-to 1mm --rpm 1600", "--param-from 0: parameter d = 0 is outside"},
      {"--set d=0.5mm --param d --param-from 0.1mm --param-to 1mm --rpm 1600",
       "--param d: also fixed by --set 'd=0.5mm'"},
      {"--switch-period-doubling no", "--switch-period-doubling 'no': must be on or off"},
      {"--seed-from-linear 1", "--seed-from-linear '1': must be on or off"},
      {"--max-branches 0", "--max-branches 0: must be in [1, 1000]"},
      {"--max-branches 5000", "--max-branches 5000: must be in [1, 1000]"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = RunIn(dir, cli + " branch " + args + " -o b.csv");
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "b.csv")) << args;
  }
}

}  // namespace
}  // namespace rubid
