// The motion map's colour map: gnuplot draws both panels with the classes' legend, in the
// parameter's user unit, and a missing gnuplot is an error saying how to install it.
#include "rubid/report/motion_map_plot.h"

#include <gtest/gtest.h>

#include <string>

namespace rubid {
namespace {

MotionMap TinyMap() {
  MotionMap map;
  map.parameter = "e";
  map.swept_values = {1500, 1600};
  map.values = {36e-6, 60e-6};
  map.up.resize(4);
  map.down.resize(4);
  map.up[0].motion = MotionType::kNoContact;
  map.up[1].motion = MotionType::kPeriodic;
  map.up[1].period = 2;
  map.up[2].motion = MotionType::kChaotic;
  map.up[3].motion = MotionType::kQuasiPeriodic;
  return map;
}

TEST(MotionMapPlot, ColourClassesFollowTheMotion) {
  MotionCell c;
  c.motion = MotionType::kPeriodic;
  c.period = 5;
  EXPECT_EQ(MotionColourClass(c), 3);  // period 3 and more share a colour
  c.period = 2;
  EXPECT_EQ(MotionColourClass(c), 2);
  c.motion = MotionType::kNoContact;
  EXPECT_EQ(MotionColourClass(c), 0);
  c.motion = MotionType::kFailed;
  EXPECT_EQ(MotionColourClass(c), 7);
}

TEST(MotionMapPlot, DrawsBothPanelsWithTheLegend) {
  PlotFile fig;
  std::string error;
  const UserUnit rpm{1.0, "", "rpm"};
  ASSERT_TRUE(DrawMotionMap(TinyMap(), rpm, UserUnitFor("e", 35000.0), "Motion map", PlotOptions{},
                            PlotFormat::kSvg, &fig, &error))
      << error;
  EXPECT_EQ(fig.kind, PlotKind::kMotionMap);
  for (const char* text : {"<svg", "up from rest", "down from the top", "period 2", "chaotic",
                           "e, µm", "speed, rpm"}) {
    EXPECT_NE(fig.svg.find(text), std::string::npos) << text;
  }
}

TEST(MotionMapPlot, MissingGnuplotSaysHowToInstallIt) {
  PlotOptions o;
  o.gnuplot = "no-such-gnuplot-program";
  PlotFile fig;
  std::string error;
  EXPECT_FALSE(DrawMotionMap(TinyMap(), UserUnit{1.0, "", "rpm"}, UserUnitFor("e", 35000.0), "t", o,
                             PlotFormat::kSvg, &fig, &error));
  EXPECT_NE(error.find("apt-get install gnuplot-nox"), std::string::npos) << error;
}

}  // namespace
}  // namespace rubid
