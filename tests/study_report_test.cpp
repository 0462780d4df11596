// rubid report of a study (rubid/study/report.h): a map's cells against results.h5 read here
// with HDF5 itself, the coverage table against a count of results.csv, the confusion table of a
// results file written by the study's own writer, and bad input refused before any output.
#include "rubid/study/report.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "cli_test_support.h"
#include "rubid/study/run.h"

namespace rubid {
namespace {

namespace fs = std::filesystem;

Study Parse(const std::string& text, const fs::path& dir) {
  Study s;
  std::string why;
  EXPECT_TRUE(ParseStudy(text, "s.toml", dir.string(), &s, &why)) << why;
  return s;
}

std::vector<double> H5Numbers(const fs::path& file, const std::string& name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(sp, &n, nullptr);
  std::vector<double> v(n);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

// Rows of a CSV whose cells hold no commas inside quotes (those of these tests), by header name.
std::vector<std::map<std::string, std::string>> Csv(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    if (header.empty()) {
      header = cells;
      continue;
    }
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

// The study's results written to DIR/study and its report's Markdown (empty, with a failure
// recorded, when either step fails).
std::string WrittenReportMarkdown(const Study& s, const std::vector<TaskResult>& results, const fs::path& dir) {
  StudyOutcome out;
  std::string why;
  fs::create_directories(dir / "study");
  StudyReportFiles files;
  if (!WriteStudyResults(s, results, (dir / "study").string(), &out, &why) ||
      !WriteStudyReport((dir / "study").string(), (dir / "study").string(), StudyReportOptions{}, &files, &why)) {
    ADD_FAILURE() << why;
    return {};
  }
  return test::Slurp(files.markdown);
}

// The cells of the Markdown table row whose first cells are `first` and `second`.
std::vector<std::string> MdRow(const std::string& md, const std::string& first, const std::string& second = "") {
  std::stringstream ss(md);
  for (std::string line; std::getline(ss, line);) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, '|');) {
      const auto a = c.find_first_not_of(' '), b = c.find_last_not_of(' ');
      std::string cell = a == std::string::npos ? "" : c.substr(a, b - a + 1);
      if (cell.size() > 4 && cell.rfind("**", 0) == 0) cell = cell.substr(2, cell.size() - 4);  // a flagged row
      cells.push_back(cell);
    }
    if (cells.size() > 2 && cells[1] == first && (second.empty() || cells[2] == second))
      return {cells.begin() + 1, cells.end()};
  }
  return {};
}

// A 4 x 3 map of cheap piecewise sweeps, one column of mu out of the model's range (failed
// tasks): every cell of map-1 (peak pk-pk up) is the task's value in results.h5, in the map's
// units (K_c as a multiple of k), NaN where the task failed; the failures are listed.
TEST(StudyReport, MapCellsAreTheValuesOfResultsH5) {
  const auto dir = test::TempDir("rubid_study_report_", "map");
  const Study s = Parse(R"(kind = "sweep"
law = "piecewise"
set = ["d=0.5mm", "e=36um"]
[speeds]
from_rpm = 1500
to_rpm = 1800
step_rpm = 100
direction = "both"
settle_revs = 20
measure_revs = 8
samples_per_rev = 32
[[grid]]
name = "Kc"
values = ["500k", "1000k", "2000k", "4000k"]
[[grid]]
name = "mu"
values = [0.0, 0.2, 20.0]
)", dir);
  StudyOutcome out;
  std::string why;
  ASSERT_TRUE(RunStudyThreads(s, (dir / "study").string(), StudyRunOptions{}, &out, &why)) << why;
  EXPECT_EQ(out.failed, 4);
  StudyReportFiles files;
  ASSERT_TRUE(WriteStudyReport((dir / "study").string(), (dir / "report").string(), StudyReportOptions{}, &files, &why))
      << why;
  ASSERT_GE(files.map_data.size(), 1u);
  EXPECT_EQ(fs::path(files.map_data[0]).filename(), "map-1.csv");
  const auto cells = Csv(files.map_data[0]);
  ASSERT_EQ(cells.size(), 12u);
  const fs::path h5 = dir / "study" / "results.h5";
  const auto kc = H5Numbers(h5, "Kc_N_per_m"), mu = H5Numbers(h5, "mu"), peak = H5Numbers(h5, "peak_pp_x_um_up");
  const auto ok = H5Numbers(h5, "ok");
  const double k = Model{}.k;
  int matched = 0;
  for (size_t i = 0; i < kc.size(); ++i) {
    for (const auto& c : cells) {
      const double x = std::stod(c.at("mu (-)")), y = std::stod(c.at("Kc (× k)"));
      if (std::abs(x - mu[i]) > 1e-9 * std::max(1.0, mu[i]) || std::abs(y - kc[i] / k) > 1e-6 * y) continue;
      ++matched;
      const double v = std::stod(c.at("peak pk-pk x up (µm)"));
      if (ok[i] == 1) EXPECT_NEAR(v, peak[i], 1e-8 * peak[i]) << i;
      else EXPECT_TRUE(std::isnan(v)) << i;
    }
  }
  EXPECT_EQ(matched, 12);
  const std::string md = test::Slurp(files.markdown);
  EXPECT_NE(md.find("mu=20"), std::string::npos);  // the failed tasks' labels
  EXPECT_NE(test::Slurp(files.figures[0]).find("<svg"), std::string::npos);
  EXPECT_NE(test::Slurp(files.html).find("<svg"), std::string::npos);
}

const char* kQuickFit = R"(laws = ["piecewise"]
free = ["Kc", "mu"]
starts = 1
screen_points = 0
noise_bias = false
[parameters.Kc]
value = "2000k"
lower = "200k"
upper = "20000k"
[parameters.mu]
value = 0.1
lower = 0.0
upper = 0.6
[simulation]
settle_revs = 20
rtol = 1e-7
[solver]
max_iterations = 10
[uncertainty]
profile = []
)";

// Four synthetic records fitted: the coverage table's counts are those of results.csv, counted
// here column by column.
TEST(StudyReport, CoverageCountsAreThoseOfResultsCsv) {
  const auto dir = test::TempDir("rubid_study_report_", "coverage");
  std::ofstream(dir / "quick.toml") << kQuickFit;
  const Study s = Parse(R"(kind = "synthetic-fit"
law = "piecewise"
set = ["d=0.1mm"]
config = "quick.toml"
seeds = 2
[synth]
from_rpm = 1400
to_rpm = 1800
rate_rpm_per_s = 100
noise = "0.5um"
settle_revs = 20
[[grid]]
name = "Kc"
values = ["800k", "1500k"]
)", dir);
  StudyOutcome out;
  std::string why;
  ASSERT_TRUE(RunStudyThreads(s, (dir / "study").string(), StudyRunOptions{}, &out, &why)) << why;
  StudyReportFiles files;
  ASSERT_TRUE(WriteStudyReport((dir / "study").string(), (dir / "study").string(), StudyReportOptions{}, &files, &why))
      << why;
  const auto rows = Csv(dir / "study" / "results.csv");
  ASSERT_EQ(rows.size(), 4u);
  const std::string md = test::Slurp(files.markdown);
  for (const std::string p : {"Kc", "mu"}) {
    const std::string col = p == "Kc" ? "piecewise.Kc_N_per_m" : "piecewise.mu";
    int fits = 0, identifiable = 0, covered = 0;
    for (const auto& r : rows) {
      if (r.at("ok") != "1" || r.at("piecewise.ok") != "1") continue;
      ++fits;
      if (r.at(col + ".identifiable") != "1") continue;
      ++identifiable;
      covered += r.at(col + ".covered") == "1";
    }
    const auto cells = MdRow(md, "piecewise", p);
    ASSERT_EQ(cells.size(), 5u) << p << "\n" << md;
    EXPECT_EQ(cells[2], std::to_string(fits));
    EXPECT_EQ(cells[3], std::to_string(identifiable));
    EXPECT_EQ(cells[4].substr(0, cells[4].find(" =")), std::to_string(covered) + " / " + std::to_string(identifiable));
    EXPECT_NE(files.coverage_markdown.find("| piecewise | " + p + " | " + std::to_string(fits)), std::string::npos);
  }
  EXPECT_EQ(files.figures.size(), 2u);  // estimate against truth for K_c and mu
}

// Nine records of three generating laws (hand-made results, one failed) written by the study's
// writer: per generating law, how often each law ranks first and how many are told apart.
TEST(StudyReport, ConfusionTableCountsAHandBuiltResultsFile) {
  const auto dir = test::TempDir("rubid_study_report_", "confusion");
  const Study s = Parse("kind = \"synthetic-fit\"\nlaw = [\"piecewise\", \"rebound\", \"kelvin-voigt\"]\nseeds = 3\n", dir);
  ASSERT_EQ(s.tasks.size(), 9u);
  const char* first[9] = {"piecewise", "kelvin-voigt", "piecewise", "rebound", "", "kelvin-voigt",
                          "kelvin-voigt", "kelvin-voigt", "rebound"};
  const int apart[9] = {1, 0, 1, 1, 0, 0, 1, 1, 0};
  std::vector<TaskResult> results;
  for (int i = 0; i < 9; ++i) {
    TaskResult r;
    r.index = i;
    r.ok = i != 4;
    if (!r.ok) {
      r.error = "synth: a record that cannot be simulated";
      results.push_back(r);
      continue;
    }
    r.strings.emplace_back("law", std::string(LawName(s.tasks[i].law)));
    for (const char* law : {"piecewise", "rebound", "kelvin-voigt"}) {
      r.numbers.emplace_back(std::string(law) + ".ok", 1.0);
      r.numbers.emplace_back(std::string(law) + ".rms", std::string(law) == first[i] ? 0.9 : 1.4);
    }
    r.strings.emplace_back("confusion.ranked_first", first[i]);
    r.numbers.emplace_back("confusion.told_apart", apart[i]);
    results.push_back(r);
  }
  const std::string md = WrittenReportMarkdown(s, results, dir);
  // records | first: piecewise, rebound, kelvin-voigt | generating law first | told apart
  EXPECT_EQ(MdRow(md, "piecewise"), (std::vector<std::string>{"piecewise", "3", "2", "0", "1", "2 / 3 = 67 %", "2 / 3 = 67 %"})) << md;
  EXPECT_EQ(MdRow(md, "rebound"), (std::vector<std::string>{"rebound", "2", "0", "1", "1", "1 / 2 = 50 %", "1 / 2 = 50 %"}));
  EXPECT_EQ(MdRow(md, "kelvin-voigt"), (std::vector<std::string>{"kelvin-voigt", "3", "0", "1", "2", "2 / 3 = 67 %", "2 / 3 = 67 %"}));
  EXPECT_EQ(MdRow(md, "all"), (std::vector<std::string>{"all", "8", "2", "2", "4", "5 / 8 = 62 %", "5 / 8 = 62 %"}));
  EXPECT_NE(md.find("a record that cannot be simulated"), std::string::npos);
}

// The same records with the at-the-truth columns: per generating law, how many the truth's
// replay tells apart and how many fits stopped above their truth by more than 3.84.
TEST(StudyReport, ConfusionTableCountsWhatTheTruthTellsApart) {
  const auto dir = test::TempDir("rubid_study_report_", "confusion_truth");
  const Study s = Parse("kind = \"synthetic-fit\"\nlaw = [\"piecewise\", \"rebound\", \"kelvin-voigt\"]\nseeds = 3\n", dir);
  ASSERT_EQ(s.tasks.size(), 9u);
  const int apart[9] = {1, 0, 1, 1, 0, 0, 1, 1, 0};
  const int truth_apart[9] = {1, 1, 1, 1, 0, 0, 1, 1, 1};
  const double above[9] = {0.5, 40.0, -2.0, 0.0, 0.0, 3.0, 1.0, 5.0, 120.0};
  std::vector<TaskResult> results;
  for (int i = 0; i < 9; ++i) {
    TaskResult r;
    r.index = i;
    r.ok = true;
    r.strings.emplace_back("law", std::string(LawName(s.tasks[i].law)));
    for (const char* law : {"piecewise", "rebound", "kelvin-voigt"}) {
      r.numbers.emplace_back(std::string(law) + ".ok", 1.0);
      r.numbers.emplace_back(std::string(law) + ".rms", 1.0);
    }
    r.strings.emplace_back("confusion.ranked_first", "piecewise");
    r.numbers.emplace_back("confusion.told_apart", apart[i]);
    r.numbers.emplace_back("confusion.truth_told_apart", truth_apart[i]);
    r.numbers.emplace_back("confusion.fit_above_truth", above[i]);
    results.push_back(r);
  }
  const std::string md = WrittenReportMarkdown(s, results, dir);
  // ... | generating law first | told apart | told apart at the truth | fit above its truth
  const auto pw = MdRow(md, "piecewise"), all = MdRow(md, "all");
  ASSERT_EQ(pw.size(), 9u) << md;
  EXPECT_EQ(pw[6], "2 / 3 = 67 %");
  EXPECT_EQ(pw[7], "3 / 3 = 100 %");
  EXPECT_EQ(pw[8], "1");
  ASSERT_EQ(all.size(), 9u);
  EXPECT_EQ(all[7], "7 / 9 = 78 %");
  EXPECT_EQ(all[8], "3");  // 40, 5 and 120 exceed 3.84
  EXPECT_NE(md.find("ambiguous at its noise"), std::string::npos);
}

// A fit study of three stores (hand-made results, one store unreadable): a row per store with
// each law's rms and the law of the lowest; the failed store listed with its error.
TEST(StudyReport, FitStudyTablesStoresByLaws) {
  const auto dir = test::TempDir("rubid_study_report_", "fit");
  for (const char* n : {"a.h5", "b.h5", "c.h5"}) std::ofstream(dir / n) << "";
  const Study s = Parse("kind = \"fit\"\ndata = \".\"\nlaws = \"piecewise,rebound\"\n", dir);
  ASSERT_EQ(s.tasks.size(), 3u);
  std::vector<TaskResult> results(3);
  const double rms[2][2] = {{0.8, 1.9}, {2.5, 1.1}};
  for (int i = 0; i < 3; ++i) {
    results[i].index = i;
    results[i].ok = i < 2;
    results[i].strings.emplace_back("store", s.tasks[i].store);
    if (i == 2) {
      results[i].error = "c.h5: not a measurement store";
      continue;
    }
    results[i].numbers = {{"piecewise.ok", 1}, {"piecewise.rms", rms[i][0]}, {"rebound.ok", 1}, {"rebound.rms", rms[i][1]}};
  }
  StudyOutcome out;
  std::string why;
  fs::create_directories(dir / "study");
  ASSERT_TRUE(WriteStudyResults(s, results, (dir / "study").string(), &out, &why)) << why;
  StudyReportFiles files;
  ASSERT_TRUE(WriteStudyReport((dir / "study").string(), (dir / "study").string(), StudyReportOptions{}, &files, &why))
      << why;
  const std::string md = test::Slurp(files.markdown);
  EXPECT_EQ(MdRow(md, s.tasks[0].store), (std::vector<std::string>{s.tasks[0].store, "0.800", "1.90", "piecewise"})) << md;
  EXPECT_EQ(MdRow(md, s.tasks[1].store), (std::vector<std::string>{s.tasks[1].store, "2.50", "1.10", "rebound"}));
  EXPECT_EQ(MdRow(md, "2"), (std::vector<std::string>{"2", s.tasks[2].store, "c.h5: not a measurement store"}));
}

void WriteAttr(hid_t f, const char* name, const std::string& v) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, v.size());
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, v.c_str());
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}

// A folder without results.h5, a results.h5 of an unknown kind, a file that is not HDF5: each
// refused with the file and the problem, and no report folder made.
TEST(StudyReport, BadInputIsRefusedWithoutOutput) {
  const auto dir = test::TempDir("rubid_study_report_", "bad");
  auto refused = [&](const fs::path& study, const std::string& expect) {
    StudyReportFiles files;
    std::string why;
    EXPECT_FALSE(WriteStudyReport(study.string(), (dir / "out").string(), StudyReportOptions{}, &files, &why));
    EXPECT_NE(why.find(expect), std::string::npos) << why;
    EXPECT_NE(why.find("results.h5"), std::string::npos) << why;
    EXPECT_FALSE(fs::exists(dir / "out"));
  };
  fs::create_directories(dir / "empty");
  refused(dir / "empty", "no such file");
  fs::create_directories(dir / "kind");
  const hid_t f = H5Fcreate((dir / "kind" / "results.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  WriteAttr(f, "format", "rubid study results 1");
  WriteAttr(f, "kind", "map");
  H5Fclose(f);
  refused(dir / "kind", "kind 'map': unknown");
  fs::create_directories(dir / "text");
  std::ofstream(dir / "text" / "results.h5") << "task,label\n";
  refused(dir / "text", "not an HDF5 file");
  // The program says which of the two files it looked for, and exits non-zero.
  const auto run = test::RunIn(dir, std::string(RUBID_CLI) + " report empty");
  EXPECT_NE(run.code, 0);
  EXPECT_NE(run.err.find("neither result.json"), std::string::npos) << run.err;
  EXPECT_NE(test::RunIn(dir, std::string(RUBID_CLI) + " report kind -o out").err.find("kind 'map'"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace rubid
