// The report: built from a small result.json (tests/data/report_result.json, made with rubid's
// simulator) into a temporary folder, with the real gnuplot.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>

#include "rubid/report/fit_summary.h"
#include "rubid/report/report.h"
#include "rubid/report/user_units.h"
#include "rubid/util/atomic_write.h"
#include "rubid/version.h"
#include "misfit_fixture.h"
#include "nested_fixture.h"

namespace rubid {
namespace {
namespace fs = std::filesystem;

const std::string kFixture = std::string(RUBID_TEST_DATA) + "/report_result.json";

std::string Slurp(const fs::path& path) {
  std::string s, err;
  EXPECT_TRUE(ReadWholeFile(path.string(), &s, &err)) << err;
  return s;
}

int Count(const std::string& hay, const std::string& needle) {
  int n = 0;
  for (auto p = hay.find(needle); p != std::string::npos; p = hay.find(needle, p + 1)) ++n;
  return n;
}

class Report : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rubid-report-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    result_ = (dir_ / "result.json").string();
    fs::copy_file(kFixture, result_);
    fixture_ = nlohmann::json::parse(Slurp(kFixture));
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Every file of the report, by path relative to the folder, with its bytes.
  std::map<std::string, std::string> Files() const {
    std::map<std::string, std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
      if (e.is_regular_file()) out[fs::relative(e.path(), dir_).string()] = Slurp(e.path());
    }
    return out;
  }

  fs::path dir_;
  std::string result_;
  nlohmann::json fixture_;
};

TEST_F(Report, ReadsTheFixture) {
  FitSummary r;
  std::string error;
  ASSERT_TRUE(ReadFitSummary(result_, &r, &error)) << error;
  ASSERT_EQ(r.sweeps.size(), fixture_["sweeps"].size());
  ASSERT_EQ(r.laws.size(), fixture_["models"].size());
  EXPECT_TRUE(r.AnySynthetic());
  const LawSummary* pw = r.Find("piecewise");
  ASSERT_NE(pw, nullptr);
  ASSERT_NE(pw->Find("Kc"), nullptr);
  EXPECT_DOUBLE_EQ(pw->Find("Kc")->value, fixture_["models"][0]["parameters"]["Kc"]["value"].get<double>());
  EXPECT_TRUE(pw->Find("Kc")->free);
  EXPECT_FALSE(pw->Find("k")->free);
  EXPECT_EQ(pw->curves.size(), 2u);
  EXPECT_EQ(r.sweeps[0].measured.speed_rpm.size(), fixture_["sweeps"][0]["measured"]["speed_rpm"].size());
  EXPECT_EQ(pw->starts.total, 8);
  const LawSummary* rb = r.Find("rebound");
  ASSERT_NE(rb, nullptr);
  EXPECT_FALSE(rb->Find("nu")->identifiable);
  EXPECT_EQ(rb->starts.failed, 1);
}

TEST_F(Report, WritesSelfContainedHtmlMarkdownAndFigures) {
  ReportFiles files;
  std::string error;
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, &files, &error)) << error;
  ASSERT_TRUE(fs::exists(dir_ / "report.html"));
  ASSERT_TRUE(fs::exists(dir_ / "report.md"));
  ASSERT_FALSE(files.plots.empty());
  const std::string html = Slurp(dir_ / "report.html");
  const std::string md = Slurp(dir_ / "report.md");

  // Self-contained: every figure inline, nothing loaded from elsewhere.
  EXPECT_EQ(Count(html, "<svg"), static_cast<int>(files.plots.size()));
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<?xml"), std::string::npos);
  // Every local href points at an anchor of this page.
  const std::regex href("href=[\"']([^\"']*)[\"']");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), href); it != std::sregex_iterator(); ++it) {
    EXPECT_EQ((*it)[1].str().rfind("#", 0), 0u) << (*it)[1].str();
  }
  // Figures: two per clearance (pk-pk, residuals), one per orbit speed and sweep.
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "pkpk-1.svg"));
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "residuals-1.svg"));
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "orbit-1.svg"));
  for (const std::string& p : files.plots) {
    const std::string name = fs::path(p).filename().string();
    EXPECT_NE(md.find("](plots/" + name + ")"), std::string::npos) << name;
    const std::string svg = Slurp(p);
    EXPECT_NE(svg.find("<svg"), std::string::npos);
    EXPECT_NE(svg.find("GNUPLOT"), std::string::npos) << "drawn by gnuplot";
  }
  const std::string pkpk = Slurp(dir_ / "plots" / "pkpk-1.svg");
  EXPECT_NE(pkpk.find("speed (rpm)"), std::string::npos);
  EXPECT_NE(pkpk.find("pk-pk (µm)"), std::string::npos);
  EXPECT_NE(pkpk.find("measured up"), std::string::npos);
  EXPECT_NE(pkpk.find("piecewise fit down"), std::string::npos);
  EXPECT_NE(pkpk.find("rebound fit up"), std::string::npos);
  const std::string orbit = Slurp(dir_ / "plots" / "orbit-1.svg");
  EXPECT_NE(orbit.find("x (µm)"), std::string::npos);
  EXPECT_NE(orbit.find("stop, d = 100 µm"), std::string::npos);
  EXPECT_NE(orbit.find("keyphasor mark"), std::string::npos);  // the fixture's orbits say their revolutions

  // The synthetic flag, shown first.
  EXPECT_NE(html.find("SYNTHETIC DATA"), std::string::npos);
  EXPECT_LT(html.find("SYNTHETIC DATA"), html.find("<h2"));
  EXPECT_NE(md.find("SYNTHETIC DATA"), std::string::npos);
}

TEST_F(Report, ParameterTableShowsUserUnits) {
  ReportFiles files;
  std::string error;
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, &files, &error)) << error;
  const std::string html = Slurp(dir_ / "report.html");
  const std::string md = Slurp(dir_ / "report.md");
  const auto& p = fixture_["models"][0]["parameters"];
  const double k = p["k"]["value"], kc = p["Kc"]["value"], e = p["e"]["value"];
  const double kc_se = p["Kc"]["stderr"];
  // Kc as a multiple of k, e in um, with the standard error and interval beside.
  const std::string kc_text = std::to_string(static_cast<long>(std::lround(kc / k))) + "k";
  const std::string se_text = "±" + std::to_string(static_cast<long>(std::lround(kc_se / k))) + "k";
  // e in um, to the decimal place of the second significant digit of its standard error.
  const double e_se_um = p["e"]["stderr"].get<double>() * 1e6;
  const int decimals = std::max(0, 1 - static_cast<int>(std::floor(std::log10(e_se_um))));
  char e_text[32];
  std::snprintf(e_text, sizeof e_text, "%.*f", decimals, e * 1e6);
  for (const std::string* doc : {&html, &md}) {
    EXPECT_NE(doc->find(kc_text), std::string::npos) << kc_text;
    EXPECT_NE(doc->find(se_text), std::string::npos) << se_text;
    EXPECT_NE(doc->find(e_text), std::string::npos) << e_text;
    EXPECT_NE(doc->find("µm"), std::string::npos);
    // The rebound law's nu is not identifiable: the report says so instead of a number.
    EXPECT_NE(doc->find("not determined"), std::string::npos);
    EXPECT_NE(doc->find(fixture_["models"][1]["parameters"]["nu"]["reason"].get<std::string>()),
              std::string::npos);
    EXPECT_NE(doc->find("explains the data best"), std::string::npos);
    EXPECT_NE(doc->find(std::string("rubid ") + RUBID_VERSION), std::string::npos);
    // The fit's settings; an object of scalars is one row.
    EXPECT_NE(doc->find("max_iterations = " + fixture_["settings"]["solver"]["max_iterations"].dump()),
              std::string::npos);
    EXPECT_NE(doc->find("piecewise, rebound"), std::string::npos);
  }
}

// A profile-likelihood interval gets its own column (only then), in user units, with an open
// end shown as such and the profile's note; a result without profiles has no such column.
TEST_F(Report, ProfileIntervalHasItsColumn) {
  std::string error;
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  EXPECT_EQ(Slurp(dir_ / "report.md").find("| profile 95 % |"), std::string::npos);
  auto& p = fixture_["models"][0]["parameters"];
  const double k = p["k"]["value"];
  p["Kc"]["profile"] = {{"ok", true}, {"ci95", {1900 * k, nullptr}}, {"threshold", 3.84},
                        {"lower_cost_found", true}, {"best_value", 2185 * k},
                        {"message", "upper end reached its upper bound"}};
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  const std::string md = Slurp(dir_ / "report.md");
  EXPECT_NE(md.find("| profile 95 % |"), std::string::npos) << md;
  EXPECT_NE(md.find("[1900k, open]"), std::string::npos) << md;
  EXPECT_NE(md.find("profile: upper end reached its upper bound, lowest at 2185k"), std::string::npos) << md;
}

TEST_F(Report, RebuildIsIdempotentAndRemovesStaleFigures) {
  std::string error;
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  const auto first = Files();
  // A figure left from an earlier report, and a file of the user's.
  WriteFileAtomic((dir_ / "plots" / "orbit-99.svg").string(), "<svg/>", &error);
  WriteFileAtomic((dir_ / "plots" / "notes.txt").string(), "mine", &error);
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  auto second = Files();
  EXPECT_FALSE(fs::exists(dir_ / "plots" / "orbit-99.svg"));
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "notes.txt"));
  second.erase("plots/notes.txt");
  EXPECT_EQ(first, second);  // byte for byte, also no temporaries left behind
}

TEST_F(Report, MissingGnuplotFailsClearlyAndWritesNothing) {
  ReportOptions options;
  options.plots.gnuplot = (dir_ / "no-such-gnuplot").string();
  std::string error;
  EXPECT_FALSE(WriteReportForResultFile(result_, options, nullptr, &error));
  EXPECT_NE(error.find("gnuplot"), std::string::npos) << error;
  EXPECT_NE(error.find("apt-get install gnuplot-nox"), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(dir_ / "report.html"));
  EXPECT_FALSE(fs::exists(dir_ / "report.md"));
  options.plots.gnuplot = "no-such-gnuplot-program";
  EXPECT_FALSE(WriteReportForResultFile(result_, options, nullptr, &error));
  EXPECT_NE(error.find("not found on PATH"), std::string::npos) << error;
}

TEST_F(Report, GnuplotFailureIsReported) {
  // A "gnuplot" that fails: its message reaches the error.
  const fs::path fake = dir_ / "fake-gnuplot";
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(fake.string(), "#!/bin/sh\necho 'line 3: bad plot' >&2\nexit 1\n", &error));
  fs::permissions(fake, fs::perms::owner_all);
  ReportOptions options;
  options.plots.gnuplot = fake.string();
  EXPECT_FALSE(WriteReportForResultFile(result_, options, nullptr, &error));
  EXPECT_NE(error.find("bad plot"), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(dir_ / "report.html"));
}

TEST_F(Report, OneFigurePerClearanceAndHeldOutSweepsMarked) {
  // A second clearance: copies of the sweeps at 0.5 mm, the down sweep held out.
  auto sweeps = fixture_["sweeps"];
  for (auto s : sweeps) {
    const std::string name = s["name"].get<std::string>() + "_d500";
    s["name"] = name;
    s["clearance_m"] = 5e-4;
    s["heldout"] = s["direction"] == "down";
    fixture_["sweeps"].push_back(s);
    for (auto& m : fixture_["models"]) {
      auto c = m["curves"][0];
      c["sweep"] = name;
      m["curves"].push_back(c);
    }
  }
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  ReportFiles files;
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, &files, &error)) << error;
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "pkpk-2.svg"));
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "residuals-2.svg"));
  EXPECT_FALSE(fs::exists(dir_ / "plots" / "pkpk-3.svg"));
  const std::string svg = Slurp(dir_ / "plots" / "pkpk-2.svg");
  EXPECT_NE(svg.find("clearance 500 µm"), std::string::npos);
  EXPECT_NE(svg.find("d100_down_d500 (down, held out)"), std::string::npos);
  const std::string md = Slurp(dir_ / "report.md");
  EXPECT_NE(md.find("held out (scored, not fitted)"), std::string::npos);
  EXPECT_NE(md.find("| 0.500 |"), std::string::npos) << "clearance in mm";
}

TEST_F(Report, FailedReplayIsNotRankedAndStillReported) {
  // The rebound law's replay failed on one sweep: its curves are null there, its rms is void.
  auto& rb = fixture_["models"][1];
  rb["sweeps"][0]["ok"] = false;
  rb["sweeps"][0]["message"] = "simulation failed at t = 6.4 s";
  for (auto& v : rb["curves"][0]["pp_x_um"]) v = nullptr;
  for (auto& v : rb["curves"][0]["pp_y_um"]) v = nullptr;
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  const std::string md = Slurp(dir_ / "report.md");
  EXPECT_NE(md.find("only piecewise was fitted"), std::string::npos) << md;
  EXPECT_NE(md.find("rebound: the replay at the best parameters failed on d100_up"), std::string::npos);
  EXPECT_NE(md.find("### rebound (not ranked)"), std::string::npos);
  EXPECT_NE(md.find("failed: simulation failed at t = 6.4 s"), std::string::npos);

  // Both failed: no ranking, but a report that says so, and figures gnuplot could draw.
  auto& pw = fixture_["models"][0];
  pw["sweeps"][1]["ok"] = false;
  for (auto& c : pw["curves"])
    for (const char* k : {"pp_x_um", "pp_y_um"})
      for (auto& v : c[k]) v = nullptr;
  for (auto& c : rb["curves"])
    for (const char* k : {"pp_x_um", "pp_y_um"})
      for (auto& v : c[k]) v = nullptr;
  fixture_["sweeps"][1]["measured"]["pp_y_um"] = std::vector<std::nullptr_t>(17, nullptr);
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  EXPECT_NE(Slurp(dir_ / "report.md").find("no law could be ranked"), std::string::npos);
  EXPECT_NE(Slurp(dir_ / "plots" / "residuals-1.svg").find("no finite values"), std::string::npos);
}

TEST_F(Report, MeasuredDataHaveNoSyntheticBanner) {
  for (auto& s : fixture_["sweeps"]) s["synthetic"] = false;
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  EXPECT_EQ(Slurp(dir_ / "report.html").find("SYNTHETIC"), std::string::npos);
}

TEST_F(Report, WithoutCurvesTheReportSaysSo) {
  for (auto& s : fixture_["sweeps"]) {
    s.erase("measured");
    s.erase("orbits");
  }
  for (auto& m : fixture_["models"]) {
    m.erase("curves");
    m.erase("orbits");
  }
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  ReportFiles files;
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, &files, &error)) << error;
  EXPECT_TRUE(files.plots.empty());
  const std::string html = Slurp(dir_ / "report.html");
  EXPECT_EQ(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("carries no orbit samples"), std::string::npos);
}

TEST_F(Report, BadResultNamesTheField) {
  fixture_["models"][0]["curves"][0]["pp_x_um"].erase(0);
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  EXPECT_FALSE(WriteReportForResultFile(result_, {}, nullptr, &error));
  EXPECT_NE(error.find(result_), std::string::npos) << error;
  EXPECT_NE(error.find("models[0] (piecewise).curves[0]"), std::string::npos) << error;
  EXPECT_NE(error.find("length"), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(dir_ / "report.html"));

  fixture_ = nlohmann::json::parse(Slurp(kFixture));
  fixture_["models"][1]["parameters"]["mu"]["value"] = "0.1";
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  EXPECT_FALSE(WriteReportForResultFile(result_, {}, nullptr, &error));
  EXPECT_NE(error.find("parameters.mu.value: not a number"), std::string::npos) << error;
}

// Issue 14: no law explains the data; the report says so, calls the ranking relative only and
// shows where the misfit sits and why.
TEST_F(Report, NoLawWithinTheNoiseSaysSoAndShowsWhereTheMisfitSits) {
  test::MakeStartStateRecord(&fixture_);
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  const std::string html = Slurp(dir_ / "report.html");
  const std::string md = Slurp(dir_ / "report.md");
  for (const std::string* doc : {&html, &md}) {
    EXPECT_EQ(doc->find("explains the data best"), std::string::npos);
    EXPECT_NE(doc->find("no law explains the data to within the noise: the best, piecewise, misfits by 57.5 × the noise"),
              std::string::npos);
    EXPECT_NE(doc->find("Relative only"), std::string::npos);
    EXPECT_NE(doc->find("Where the misfit sits"), std::string::npos);
    EXPECT_NE(doc->find("Likely causes"), std::string::npos);
    EXPECT_NE(doc->find("start state: the misfit sits in the first bins"), std::string::npos);
    EXPECT_NE(doc->find("start_state = "), std::string::npos);
  }
  // The section's own heading in HTML, with the worst-bin table under it.
  const auto at = html.find("<h2 id=\"s3\">Where the misfit sits</h2>");
  ASSERT_NE(at, std::string::npos);
  EXPECT_NE(html.find("<th>residual (σ)</th>", at), std::string::npos);
  EXPECT_NE(html.find("<td>d100_down</td>", at), std::string::npos);
}

TEST_F(Report, AFitWithinTheNoiseKeepsItsVerdict) {
  std::string error;
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  const std::string md = Slurp(dir_ / "report.md");
  EXPECT_NE(md.find("piecewise explains the data best"), std::string::npos);
  EXPECT_NE(md.find("## Where the misfit sits"), std::string::npos);
  EXPECT_NE(md.find("piecewise fits to within the noise (weighted rms 1.29 ≤ 2.00): no cause is looked for."),
            std::string::npos) << md;
  EXPECT_EQ(md.find("Relative only"), std::string::npos);
  EXPECT_EQ(md.find("Likely causes"), std::string::npos);
}

// Kelvin-Voigt fits the fixture's piecewise data better by a likelihood ratio of 0.8 only:
// the verdict, the ranking's note and the figures name piecewise (docs/ranking.md, "Nested laws").
TEST_F(Report, NestedPairNamesTheNarrowerLaw) {
  test::AddNestedKelvinVoigt(&fixture_, 0.8);
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(result_, fixture_.dump(), &error));
  ASSERT_TRUE(WriteReportForResultFile(result_, {}, nullptr, &error)) << error;
  const std::string html = Slurp(dir_ / "report.html");
  const std::string md = Slurp(dir_ / "report.md");
  for (const std::string* doc : {&html, &md}) {
    EXPECT_NE(doc->find("piecewise explains the data best: kelvin-voigt's C_c does not improve the fit"),
              std::string::npos);
    EXPECT_NE(doc->find("kelvin-voigt's C_c does not improve the fit (likelihood ratio 0.800"), std::string::npos);
    EXPECT_NE(doc->find("Nested laws: kelvin-voigt with C_c = 0 is piecewise"), std::string::npos);
    EXPECT_NE(doc->find("C_c is not needed, and piecewise is the answer although kelvin-voigt ranks first by rms"),
              std::string::npos);
    EXPECT_NE(doc->find("piecewise fits to within the noise (weighted rms"), std::string::npos);  // its misfit
    EXPECT_EQ(doc->find("kelvin-voigt fits to within the noise"), std::string::npos);
  }
  // The rank order stays by rms.
  EXPECT_NE(md.find("| 1 | kelvin-voigt |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 2 | piecewise (answer) |"), std::string::npos) << md;
}

TEST(UserUnits, EstimatesQuotedToTheirUncertainty) {
  const UserUnit um = UserUnitFor("e", 35000.0), k = UserUnitFor("Kc", 35000.0);
  EXPECT_EQ(um.label, "µm");
  EXPECT_EQ(FormatUserAt(um, 35.99383e-6, 0.00989e-6), "35.9938");
  EXPECT_EQ(FormatUserAt(um, 35.99383e-6, 0.4e-6), "35.99");
  EXPECT_EQ(FormatUserAt(k, 1691.4 * 35000.0, 28.3 * 35000.0), "1691k");
  EXPECT_EQ(FormatUserAt(k, 1691.4 * 35000.0, 0.0), "1691k");  // no error: 3 significant digits
  EXPECT_EQ(FormatUser(UserUnitFor("beta", 35000.0), 30.0 * 3.14159265358979 / 180.0), "30.0");
  EXPECT_EQ(UserUnitFor("k", 35000.0).label, "N/mm");
  EXPECT_EQ(FormatUser(UserUnitFor("k", 35000.0), 35000.0), "35.0");
}

TEST(InlineSvg, PrefixesIdsAndDropsNamespaces) {
  const std::string svg =
      "<?xml version=\"1.0\"?>\n<svg viewBox=\"0 0 10 10\" xmlns=\"http://www.w3.org/2000/svg\"\n"
      " xmlns:xlink=\"http://www.w3.org/1999/xlink\">\n<defs><path id='gpPt1' d='M0,0'/></defs>\n"
      "<use xlink:href='#gpPt1' x='1'/><g clip-path=\"url(#gpPt1)\"/><a href=\"#elsewhere\"/></svg>";
  const std::string out = InlineSvg(svg, "f3-");
  EXPECT_EQ(out.find("<?xml"), std::string::npos);
  EXPECT_EQ(out.find("http://"), std::string::npos);
  EXPECT_NE(out.find("id='f3-gpPt1'"), std::string::npos) << out;
  EXPECT_NE(out.find("xlink:href='#f3-gpPt1'"), std::string::npos) << out;
  EXPECT_NE(out.find("url(#f3-gpPt1)"), std::string::npos) << out;
  EXPECT_NE(out.find("href=\"#elsewhere\""), std::string::npos) << "not an id of this figure";
  EXPECT_NE(out.find("viewBox=\"0 0 10 10\""), std::string::npos);
}

TEST_F(Report, CliRanksAndRebuilds) {
  const std::string cmd = std::string(RUBID_CLI) + " report '" + result_ + "' > '" +
                          (dir_ / "out.txt").string() + "' 2> '" + (dir_ / "err.txt").string() + "'";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << Slurp(dir_ / "err.txt");
  EXPECT_NE(Slurp(dir_ / "out.txt").find("report.html"), std::string::npos);
  EXPECT_NE(Slurp(dir_ / "err.txt").find("explains the data best"), std::string::npos);
  EXPECT_NE(Slurp(dir_ / "err.txt").find("misfit of piecewise (weighted rms"), std::string::npos);
  const auto doc = nlohmann::json::parse(Slurp(result_));
  EXPECT_EQ(doc["best"], "piecewise");
  EXPECT_EQ(doc["ranking"].size(), 2u);
  EXPECT_TRUE(fs::exists(dir_ / "report.html"));
  // Thresholds that contradict each other: refused, naming the flags.
  const std::string far = std::string(RUBID_CLI) + " report '" + result_ + "' --far-rms 1 2> '" +
                          (dir_ / "err3.txt").string() + "'";
  const int st3 = std::system(far.c_str());
  EXPECT_NE(WEXITSTATUS(st3), 0);
  EXPECT_NE(Slurp(dir_ / "err3.txt").find("--far-rms"), std::string::npos);
  // The fit's folder names its result.json.
  const std::string folder = std::string(RUBID_CLI) + " report '" + dir_.string() + "' > '" +
                             (dir_ / "out4.txt").string() + "' 2>&1";
  const int st4 = std::system(folder.c_str());
  EXPECT_EQ(WEXITSTATUS(st4), 0) << Slurp(dir_ / "out4.txt");
  EXPECT_NE(Slurp(dir_ / "out4.txt").find("report.html"), std::string::npos);
  // A missing result: an error naming it, non-zero exit.
  const std::string bad = std::string(RUBID_CLI) + " report '" + (dir_ / "nope.json").string() +
                          "' 2> '" + (dir_ / "err2.txt").string() + "'";
  const int st2 = std::system(bad.c_str());
  EXPECT_NE(WEXITSTATUS(st2), 0);
  EXPECT_NE(Slurp(dir_ / "err2.txt").find("nope.json"), std::string::npos);
}

}  // namespace
}  // namespace rubid
