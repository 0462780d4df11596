// Unit-carrying values of model parameters and plain quantities.
#include "rubid/util/units.h"

#include <gtest/gtest.h>

#include <string>

namespace rubid {
namespace {

constexpr double kShaftK = 35000.0;  // N/m, Table 1

double Param(const char* name, const char* text) {
  double v = -12345.0;
  std::string why;
  EXPECT_TRUE(ParseParameterValue(name, text, kShaftK, &v, &why)) << name << "=" << text << ": " << why;
  return v;
}

// Parses, expects failure, returns the message.
std::string ParamError(const char* name, const char* text) {
  double v = -12345.0;
  std::string why;
  EXPECT_FALSE(ParseParameterValue(name, text, kShaftK, &v, &why)) << name << "=" << text;
  EXPECT_EQ(v, -12345.0) << "value written on failure";
  return why;
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(Units, LengthsInEveryUnit) {
  EXPECT_DOUBLE_EQ(Param("d", "0.1mm"), 1e-4);
  EXPECT_DOUBLE_EQ(Param("d", "0.1 mm"), 1e-4);
  EXPECT_DOUBLE_EQ(Param("d", "  0.1 mm "), 1e-4);
  EXPECT_DOUBLE_EQ(Param("e", "36um"), 36e-6);
  EXPECT_DOUBLE_EQ(Param("e", "36\xC2\xB5m"), 36e-6);  // micro sign
  EXPECT_DOUBLE_EQ(Param("e", "36\xCE\xBCm"), 36e-6);  // Greek mu
  EXPECT_DOUBLE_EQ(Param("db", "1.5mil"), 1.5 * 25.4e-6);
  EXPECT_DOUBLE_EQ(Param("Rs", "5e-3"), 5e-3);
  EXPECT_DOUBLE_EQ(Param("e", "2e-5"), 2e-5);
  EXPECT_DOUBLE_EQ(Param("d", "+0.5mm"), 5e-4);
  EXPECT_DOUBLE_EQ(Param("d", "-0.5m"), -0.5);  // ranges are the model's IsValid business
}

TEST(Units, AnglesStiffnessMassDamping) {
  EXPECT_DOUBLE_EQ(Param("beta", "90deg"), kPi / 2);
  EXPECT_DOUBLE_EQ(Param("beta", "1.2rad"), 1.2);
  EXPECT_DOUBLE_EQ(Param("beta", "1.2"), 1.2);
  EXPECT_DOUBLE_EQ(Param("Kc", "2000k"), 2000 * kShaftK);
  EXPECT_DOUBLE_EQ(Param("Kc", "2000 k"), 2000 * kShaftK);
  EXPECT_DOUBLE_EQ(Param("k", "35N/mm"), 35000.0);
  EXPECT_DOUBLE_EQ(Param("Kc", "7e7N/m"), 7e7);
  EXPECT_DOUBLE_EQ(Param("Kc", "7e7"), 7e7);
  EXPECT_DOUBLE_EQ(Param("m", "1.25kg"), 1.25);
  EXPECT_DOUBLE_EQ(Param("m", "1250 g"), 1.25);
  EXPECT_DOUBLE_EQ(Param("c", "8.5kg/s"), 8.5);
  EXPECT_DOUBLE_EQ(Param("c", "8.5N.s/m"), 8.5);
  EXPECT_DOUBLE_EQ(Param("mu", "0.1"), 0.1);
  EXPECT_DOUBLE_EQ(Param("nu", "0.25"), 0.25);
  EXPECT_DOUBLE_EQ(Param("Kh", "7e10"), 7e10);
  EXPECT_DOUBLE_EQ(Param("hc_alpha", "0.5"), 0.5);
  EXPECT_DOUBLE_EQ(Param("Cc", "1500N*s/m"), 1500.0);
  EXPECT_DOUBLE_EQ(Param("Cc", "1.5e3"), 1500.0);
  EXPECT_DOUBLE_EQ(Param("W", "12.3N"), 12.3);
  EXPECT_DOUBLE_EQ(Param("W", "0.0123kN"), 12.3);
  EXPECT_NEAR(Param("W_angle", "-90deg"), -kPi / 2, 1e-15);
}

TEST(Units, SpeedsIntoRadPerSecondBareIsRpm) {
  double w = 0.0;
  std::string why;
  ASSERT_TRUE(ParseQuantity("1600rpm", "speed", &w, &why)) << why;
  EXPECT_DOUBLE_EQ(w, RpmToRadPerSec(1600.0));
  ASSERT_TRUE(ParseQuantity("1600", "speed", &w, &why)) << why;
  EXPECT_DOUBLE_EQ(w, RpmToRadPerSec(1600.0));
  ASSERT_TRUE(ParseQuantity("26.7Hz", "speed", &w, &why)) << why;
  EXPECT_DOUBLE_EQ(w, 2 * kPi * 26.7);
  ASSERT_TRUE(ParseQuantity("167 rad/s", "speed", &w, &why)) << why;
  EXPECT_DOUBLE_EQ(w, 167.0);
  EXPECT_NEAR(RadPerSecToRpm(RpmToRadPerSec(1600.0)), 1600.0, 1e-12);
  ASSERT_TRUE(ParseQuantity("20ms", "time", &w, &why)) << why;
  EXPECT_DOUBLE_EQ(w, 0.02);
  ASSERT_TRUE(ParseQuantity("0.1mm", "length", &w, &why)) << why;
  EXPECT_DOUBLE_EQ(w, 1e-4);
  ASSERT_TRUE(ParseQuantity("0.3", "none", &w, &why)) << why;
  EXPECT_DOUBLE_EQ(w, 0.3);
}

TEST(Units, RejectsMalformedText) {
  EXPECT_TRUE(Contains(ParamError("d", ""), "empty"));
  EXPECT_TRUE(Contains(ParamError("d", "   "), "empty"));
  EXPECT_TRUE(Contains(ParamError("d", "abc"), "not a number"));
  EXPECT_TRUE(Contains(ParamError("d", "mm"), "not a number"));
  const std::string trailing = ParamError("d", "0.1mmx");
  EXPECT_TRUE(Contains(trailing, "\"0.1mmx\"")) << trailing;
  EXPECT_TRUE(Contains(trailing, "mmx")) << trailing;
  EXPECT_TRUE(Contains(ParamError("d", "0.1 mm 3"), "unknown unit")) ;
  EXPECT_TRUE(Contains(ParamError("d", "1,5mm"), "unknown unit"));
  EXPECT_TRUE(Contains(ParamError("d", "nan"), "finite"));
  EXPECT_TRUE(Contains(ParamError("d", "inf mm"), "finite"));
  EXPECT_TRUE(Contains(ParamError("d", "-infinity"), "finite"));
  EXPECT_TRUE(Contains(ParamError("d", "1e999"), "out of range"));
  EXPECT_TRUE(Contains(ParamError("mu", "0.1mm"), "dimensionless"));
  EXPECT_TRUE(Contains(ParamError("Kh", "7e10N/m"), "N/m^1.5"));
}

TEST(Units, RejectsUnitOfWrongDimension) {
  const std::string d = ParamError("d", "2000k");
  EXPECT_TRUE(Contains(d, "d = \"2000k\"")) << d;
  EXPECT_TRUE(Contains(d, "stiffness")) << d;
  EXPECT_TRUE(Contains(d, "expected a length")) << d;
  const std::string e = ParamError("e", "3rpm");
  EXPECT_TRUE(Contains(e, "\"3rpm\"")) << e;
  EXPECT_TRUE(Contains(e, "speed")) << e;
  EXPECT_TRUE(Contains(e, "expected a length")) << e;
  EXPECT_TRUE(Contains(ParamError("beta", "5mm"), "expected an angle"));
  EXPECT_TRUE(Contains(ParamError("Kc", "5deg"), "expected a stiffness"));
  EXPECT_TRUE(Contains(ParamError("m", "5N/m"), "expected a mass"));

  double v = 0.0;
  std::string why;
  EXPECT_FALSE(ParseQuantity("1600mm", "speed", &v, &why));
  EXPECT_TRUE(Contains(why, "expected a speed")) << why;
  EXPECT_FALSE(ParseQuantity("2000k", "stiffness", &v, &why));  // no shaft stiffness here
  EXPECT_TRUE(Contains(why, "shaft stiffness")) << why;
  EXPECT_FALSE(ParseParameterValue("Kc", "2000k", 0.0, &v, &why));
  EXPECT_TRUE(Contains(why, "k > 0")) << why;
  EXPECT_FALSE(ParseQuantity("1", "colour", &v, &why));
  EXPECT_TRUE(Contains(why, "colour")) << why;
}

TEST(Units, RejectsUnknownParameter) {
  const std::string why = ParamError("Kx", "1.0");
  EXPECT_TRUE(Contains(why, "unknown parameter \"Kx\"")) << why;
  EXPECT_TRUE(Contains(why, "hc_alpha")) << why;  // lists the known names
  ParamError("kc", "2000k");  // names are case-sensitive: Kc, not kc
}

}  // namespace
}  // namespace rubid
