// Values with units on the command line and in configs: "0.1mm", "36um", "2000k", "1600rpm".
#pragma once

#include <string>
#include <string_view>

namespace rubid {

// Parses the value of the named model parameter into SI.
// Lengths (e, d, db, Rs): m, mm, um (or µm), mil; angles (beta): rad, deg;
// stiffness (Kc, k): N/m, N/mm, or a multiple of the shaft stiffness k written "2000k";
// a bare number is SI. On failure returns false and says why (naming the text).
bool ParseParameterValue(std::string_view name, std::string_view text, double shaft_stiffness,
                         double* value, std::string* why);

// Parses a plain quantity with an optional unit of the given dimension into SI.
// dimension: "length", "angle", "speed" (rpm, Hz, rad/s; bare = rpm), "time", "none".
bool ParseQuantity(std::string_view text, std::string_view dimension, double* value,
                   std::string* why);

constexpr double kPi = 3.14159265358979323846;
inline double RpmToRadPerSec(double rpm) { return rpm * 2.0 * kPi / 60.0; }
inline double RadPerSecToRpm(double w) { return w * 60.0 / (2.0 * kPi); }

}  // namespace rubid
