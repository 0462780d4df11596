// Speed profiles: angle, speed and their inverse, for constant, ramp, table and keyphasor marks.
#include "rubid/model/speed_profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace rubid {
namespace {

constexpr double kTwoPi = 2 * 3.14159265358979323846;

TEST(SpeedProfile, RampAngleIsTheIntegralOfSpeed) {
  const SpeedProfile p = SpeedProfile::Ramp(1200, 20, 30);  // 1200 -> 1800 rpm
  const double w0 = 1200 * kTwoPi / 60, a = 20 * kTwoPi / 60;
  for (double t : {0.0, 1.0, 12.5, 30.0}) {
    EXPECT_NEAR(p.Omega(t), w0 + a * t, 1e-9);
    EXPECT_NEAR(p.Theta(t), w0 * t + 0.5 * a * t * t, 1e-9);
    EXPECT_NEAR(p.Acceleration(t), t < 30 ? a : 0.0, 1e-12);
  }
  EXPECT_NEAR(p.Omega(40), 1800 * kTwoPi / 60, 1e-9);  // held past the end
}

TEST(SpeedProfile, TimeAtAngleInvertsTheta) {
  for (const SpeedProfile& p : {SpeedProfile::Constant(1600), SpeedProfile::Ramp(2000, -25, 20),
                                SpeedProfile::Table({0, 5, 9}, {1300, 1700, 1650})}) {
    for (double th : {0.0, 1.0, 100.0, 1234.5}) {
      EXPECT_NEAR(p.Theta(p.TimeAtAngle(th)), th, 1e-9 * std::max(1.0, th));
    }
  }
}

// Keyphasor marks become revolutions: theta = 2 pi n exactly at each mark.
TEST(SpeedProfile, FromRevolutionsPutsMarksAtWholeTurns) {
  std::vector<double> marks{0.1};
  for (int i = 0; i < 50; ++i) marks.push_back(marks.back() + 60.0 / (1500 + 3.0 * i));
  const SpeedProfile p = SpeedProfile::FromRevolutions(marks);
  for (size_t n = 0; n < marks.size(); ++n) {
    EXPECT_NEAR(p.Theta(marks[n]), kTwoPi * n, 1e-9);
    EXPECT_NEAR(p.TimeAtAngle(kTwoPi * n), marks[n], 1e-12);
  }
  EXPECT_NEAR(p.Omega(0.5 * (marks[3] + marks[4])), kTwoPi / (marks[4] - marks[3]), 1e-9);
  EXPECT_EQ(p.Acceleration(marks[2] + 1e-4), 0.0);
}

TEST(SpeedProfile, BadTablesNameTheRow) {
  try {
    SpeedProfile::Table({0, 1, 1}, {1000, 1100, 1200});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("row 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SpeedProfile::Table({0, 1}, {1000, -5}), std::invalid_argument);
  EXPECT_THROW(SpeedProfile::Constant(0), std::invalid_argument);
  EXPECT_THROW(SpeedProfile::Ramp(1000, -100, 20), std::invalid_argument);  // would reach < 0
  EXPECT_THROW(SpeedProfile::FromRevolutions({0.0, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace rubid
