// Whether an interval holds the truth (rubid/fit/coverage.h): the profile's interval where both
// its ends were found, Wald's otherwise, and the phase compared within a turn.
#include "rubid/fit/coverage.h"

#include <gtest/gtest.h>

#include "rubid/util/units.h"

namespace rubid {
namespace {

ParameterEstimate Estimate(const std::string& name, double value, double lo, double hi) {
  ParameterEstimate p;
  p.name = name;
  p.free = true;
  p.identifiable = true;
  p.value = value;
  p.ci_lower = lo;
  p.ci_upper = hi;
  return p;
}

TEST(Coverage, ProfileIntervalReplacesWaldWhereBothEndsWereFound) {
  LawFit fit;
  const ParameterEstimate kc = Estimate("Kc", 100.0, 95.0, 105.0);
  EXPECT_TRUE(IntervalHoldsTruth(fit, kc, 104.0));  // Wald
  ParameterProfile pr;
  pr.name = "Kc";
  pr.lower = 99.0, pr.upper = 101.0;
  pr.lower_found = pr.upper_found = true;
  fit.profiles.push_back(pr);
  EXPECT_FALSE(IntervalHoldsTruth(fit, kc, 104.0));  // the profile's, narrower
  EXPECT_TRUE(IntervalHoldsTruth(fit, kc, 100.5));
  fit.profiles[0].upper_found = false;  // a side that reached a bound: back to Wald
  EXPECT_TRUE(IntervalHoldsTruth(fit, kc, 104.0));
}

// beta = 179 deg estimated, interval 175-183 deg: a truth of -179 deg is 181 deg, inside.
TEST(Coverage, PhaseIsComparedWithinATurn) {
  const double deg = kPi / 180.0;
  LawFit fit;
  const ParameterEstimate beta = Estimate("beta", 179 * deg, 175 * deg, 183 * deg);
  EXPECT_TRUE(IntervalHoldsTruth(fit, beta, -179 * deg));
  EXPECT_FALSE(IntervalHoldsTruth(fit, beta, -170 * deg));
  // Another parameter is not wrapped.
  const ParameterEstimate e = Estimate("e", 179 * deg, 175 * deg, 183 * deg);
  EXPECT_FALSE(IntervalHoldsTruth(fit, e, -179 * deg));
}

}  // namespace
}  // namespace rubid
