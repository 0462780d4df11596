// The study figures (rubid/report/grid_plots.h) as gnuplot draws them: the lowest and highest
// cells of a colour map in the palette's end colours, a cell without a value grey, a scatter
// beside it, and figures whose sizes disagree refused.
#include "rubid/report/grid_plots.h"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>

namespace rubid {
namespace {

// How many of gnuplot's SVG polygons are filled with this colour (fill = 'rgb( 68,   1,  84)').
int Count(const std::string& svg, int r, int g, int b) {
  const std::regex colour("fill = 'rgb\\( *" + std::to_string(r) + ", *" + std::to_string(g) + ", *" + std::to_string(b) + "\\)");
  return static_cast<int>(std::distance(std::sregex_iterator(svg.begin(), svg.end(), colour), std::sregex_iterator()));
}

ColourMapFigure Map(std::vector<double> values) {
  ColourMapFigure m;
  m.name = "map-1.svg";
  m.title = "peak pk-pk";
  m.x_label = "mu, -";
  m.y_label = "Kc, × k";
  m.value_label = "µm";
  m.x = {0.0, 0.2};
  m.y = {500, 4000};
  m.values = std::move(values);
  m.log_y = true;
  return m;
}

TEST(GridPlots, ColourMapSpansThePaletteAndGreysMissingCells) {
  ScatterFigure s;
  s.name = "truth-1.svg";
  s.x = {1, 2, 3};
  s.y = {1.1, 1.9, 3.2};
  s.group = {0, 0, 1};
  s.group_names = {"covered", "missed"};
  std::vector<PlotFile> figures;
  std::string why;
  ASSERT_TRUE(DrawGridFigures({Map({10.0, 20.0, 15.0, std::nan("")})}, {s}, PlotOptions{}, &figures, &why)) << why;
  ASSERT_EQ(figures.size(), 2u);
  EXPECT_EQ(figures[0].kind, PlotKind::kColourMap);
  EXPECT_EQ(figures[1].kind, PlotKind::kScatter);
  EXPECT_GE(Count(figures[0].svg, 189, 189, 189), 1) << "the cell without a value grey (#bdbdbd)";
  EXPECT_NE(figures[1].svg.find("<svg"), std::string::npos);
  // The colour box shows the palette's ends whatever the cells; one more cell at the top of the
  // range (12 -> 20) is one more fill of the last colour (#fde725), one fewer of 12's, no grey.
  ASSERT_TRUE(DrawGridFigures({Map({10.0, 20.0, 15.0, 12.0})}, {}, PlotOptions{}, &figures, &why)) << why;
  const std::string a = figures[0].svg;
  ASSERT_TRUE(DrawGridFigures({Map({10.0, 20.0, 15.0, 20.0})}, {}, PlotOptions{}, &figures, &why)) << why;
  const std::string b = figures[0].svg;
  EXPECT_EQ(Count(a, 189, 189, 189), 0);
  EXPECT_EQ(Count(b, 253, 231, 37), Count(a, 253, 231, 37) + 1);
  // ... and the lowest cell stays in the first colour (#440154) in both.
  EXPECT_EQ(Count(b, 68, 1, 84), Count(a, 68, 1, 84));
}

TEST(GridPlots, SizesThatDisagreeAreRefused) {
  std::vector<PlotFile> figures;
  std::string why;
  EXPECT_FALSE(DrawGridFigures({Map({1.0, 2.0, 3.0})}, {}, PlotOptions{}, &figures, &why));
  EXPECT_NE(why.find("map-1.svg"), std::string::npos) << why;
  ScatterFigure s;
  s.name = "truth-1.svg";
  s.x = {1, 2};
  s.y = {1};
  s.group = {0, 0};
  EXPECT_FALSE(DrawGridFigures({}, {s}, PlotOptions{}, &figures, &why));
  EXPECT_NE(why.find("truth-1.svg"), std::string::npos) << why;
}

}  // namespace
}  // namespace rubid
