// The report's bifurcation diagram: the best law's model rebuilt from result.json, its branches
// the continuation's own, the measured sweeps drawn under them.
#include "rubid/report/bifurcation_plots.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include "rubid/bifurcation/continuation.h"

namespace rubid {
namespace {

const std::string kFixture = std::string(RUBID_TEST_DATA) + "/report_result.json";

FitSummary Fixture() {
  FitSummary r;
  std::string error;
  EXPECT_TRUE(ReadFitSummary(kFixture, &r, &error)) << error;
  return r;
}

TEST(BifurcationPlots, ModelOfLawTakesEveryReportedParameter) {
  const FitSummary r = Fixture();
  ASSERT_FALSE(r.laws.empty());
  Model m;
  std::string error;
  ASSERT_TRUE(ModelOfLaw(r.laws[0], &m, &error)) << error;
  ContactLaw law;
  ASSERT_TRUE(ParseLaw(r.laws[0].law, &law));
  EXPECT_EQ(m.law, law);
  for (const ReportedParameter& p : r.laws[0].parameters) {
    if (double* v = FindParameter(m, p.name)) EXPECT_EQ(*v, p.value) << p.name;
  }
  LawSummary bad = r.laws[0];
  bad.law = "elastic-plastic";
  EXPECT_FALSE(ModelOfLaw(bad, &m, &error));
  EXPECT_NE(error.find("elastic-plastic"), std::string::npos) << error;
}

// The figure's bifurcation speeds are the continuation's at the best law's parameters and the
// group's clearance, over the sweeps' range: two paths to the same branches.
TEST(BifurcationPlots, DiagramOfTheBestLawAtItsClearance) {
  const FitSummary r = Fixture();
  Ranking ranking;
  std::string error;
  ASSERT_TRUE(RankFitSummary(r, &ranking, &error)) << error;
  std::vector<PlotFile> plots;
  ASSERT_TRUE(AddBifurcationPlots(r, ranking, PlotOptions{}, &plots, &error)) << error;
  ASSERT_EQ(plots.size(), 1u);
  EXPECT_EQ(plots[0].kind, PlotKind::kBifurcation);
  EXPECT_EQ(plots[0].name, "bifurcation-1.svg");
  EXPECT_NE(plots[0].svg.find("<svg"), std::string::npos);
  EXPECT_NE(plots[0].svg.find("measured"), std::string::npos);

  const LawSummary* best = nullptr;
  for (const LawSummary& l : r.laws)
    if (l.law == ranking.best) best = &l;
  ASSERT_NE(best, nullptr);
  Model m;
  ASSERT_TRUE(ModelOfLaw(*best, &m, &error)) << error;
  m.d = r.sweeps[0].clearance_m;
  double lo = 1e9, hi = 0;
  for (const SweepSummary& s : r.sweeps) {
    lo = std::min(lo, s.speed_min_rpm);
    hi = std::max(hi, s.speed_max_rpm);
  }
  const BranchSet set = TraceBranches(m, 10 * std::floor(lo / 10), 10 * std::ceil(hi / 10),
                                      ContinuationOptions{});
  ASSERT_TRUE(set.ok) << set.message;
  int marked = 0;
  for (const Branch& b : set.branches)
    for (const BranchPoint& p : b.points) {
      if (p.bifurcation != BifurcationKind::kPeriodDoubling &&
          p.bifurcation != BifurcationKind::kFold)
        continue;
      ++marked;
      char at[32];
      std::snprintf(at, sizeof at, "%.1f", p.orbit.speed_rpm);
      EXPECT_NE(plots[0].caption.find(at), std::string::npos) << at << ": " << plots[0].caption;
    }
  EXPECT_GT(marked, 0);

  plots.clear();
  PlotOptions off;
  off.bifurcation = false;
  ASSERT_TRUE(AddBifurcationPlots(r, ranking, off, &plots, &error)) << error;
  EXPECT_TRUE(plots.empty());
}

// The caption lists each bifurcation once per kind: two speeds of one kind within 0.1 rpm are
// two points only apart in pk-pk, each then naming its branch (a doubling marked on its branch
// and on the one switched from it is one entry, naming both).
TEST(BifurcationPlots, CaptionListsEachBifurcationOnce) {
  const FitSummary r = Fixture();
  Ranking ranking;
  std::string error;
  ASSERT_TRUE(RankFitSummary(r, &ranking, &error)) << error;
  std::vector<PlotFile> plots;
  ASSERT_TRUE(AddBifurcationPlots(r, ranking, PlotOptions{}, &plots, &error)) << error;
  ASSERT_EQ(plots.size(), 1u);
  const std::string& c = plots[0].caption;
  int listed = 0;
  for (const char* kind : {"fold", "period doubling", "Neimark–Sacker point"}) {
    const size_t at = c.find(std::string(kind));
    if (at == std::string::npos) continue;
    const std::string section = c.substr(at, c.find(" rpm", at) - at);
    std::vector<std::pair<double, bool>> speeds;  // and whether the entry names its branch
    for (size_t i = 0; i < section.size(); ++i) {
      if (!std::isdigit(static_cast<unsigned char>(section[i])) || (i && std::isdigit(static_cast<unsigned char>(section[i - 1]))))
        continue;
      size_t used = 0;
      const double v = std::stod(section.substr(i), &used);
      if (section.substr(i, used).find('.') != std::string::npos)  // not a branch id
        speeds.push_back({v, section.compare(i + used, 8, " (branch") == 0});
      i += used;
    }
    std::sort(speeds.begin(), speeds.end());
    for (size_t i = 1; i < speeds.size(); ++i) {
      if (speeds[i].first - speeds[i - 1].first > 0.1) continue;
      EXPECT_TRUE(speeds[i].second && speeds[i - 1].second)
          << kind << " at " << speeds[i].first << " twice: " << c;
    }
    listed += static_cast<int>(speeds.size());
  }
  EXPECT_GT(listed, 0) << c;
}

// The measured sweeps are drawn first and the branches over them, so that a dense sweep does not
// hide a branch's dashed (unstable) stretch: gnuplot writes the plot elements (each with its
// legend entry) in drawing order; the measured markers are half transparent.
TEST(BifurcationPlots, BranchesAreDrawnOverTheMeasuredPoints) {
  const FitSummary r = Fixture();
  Ranking ranking;
  std::string error;
  ASSERT_TRUE(RankFitSummary(r, &ranking, &error)) << error;
  std::vector<PlotFile> plots;
  ASSERT_TRUE(AddBifurcationPlots(r, ranking, PlotOptions{}, &plots, &error)) << error;
  ASSERT_EQ(plots.size(), 1u);
  const std::string& svg = plots[0].svg;
  const size_t measured = svg.find("measured</text>");
  const size_t branch = svg.find("<text>period ");
  ASSERT_NE(measured, std::string::npos);
  ASSERT_NE(branch, std::string::npos);
  EXPECT_LT(measured, branch);
  // The first marker after the measured legend entry is see-through.
  const size_t marker = svg.find("<use xlink:href='#gpPt", measured);
  ASSERT_NE(marker, std::string::npos);
  const std::string line = svg.substr(marker, svg.find('\n', marker) - marker);
  EXPECT_NE(line.find("opacity="), std::string::npos) << line;
}

// A model the continuation cannot run gets a figure that says so, not a failed report.
TEST(BifurcationPlots, UntraceableModelGivesAFigureThatSaysWhy) {
  FitSummary r = Fixture();
  Ranking ranking;
  std::string error;
  ASSERT_TRUE(RankFitSummary(r, &ranking, &error)) << error;
  for (LawSummary& l : r.laws)
    for (ReportedParameter& p : l.parameters)
      if (p.name == "e") p.value = -1.0;  // invalid: the model check refuses it
  std::vector<PlotFile> plots;
  ASSERT_TRUE(AddBifurcationPlots(r, ranking, PlotOptions{}, &plots, &error)) << error;
  ASSERT_EQ(plots.size(), 1u);
  EXPECT_NE(plots[0].caption.find("no branch traced"), std::string::npos) << plots[0].caption;
  EXPECT_NE(plots[0].svg.find("no branch traced"), std::string::npos);
}

}  // namespace
}  // namespace rubid
