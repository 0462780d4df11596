// Values with units on the command line and in configs: "0.1mm", "36um", "2000k", "1600rpm".
#pragma once

#include <string>
#include <string_view>

namespace rubid {

// Parses the value of the named model parameter into SI.
// Lengths (e, d, db, Rs): m, mm, um (or µm), mil; angles (beta, W_angle): rad, deg;
// stiffness (Kc, k): N/m, N/mm, or a multiple of the shaft stiffness k written "2000k";
// mass (m): kg, g; damping (c, Cc): kg/s, N.s/m; mu, nu: bare; Kh: bare N/m^1.5; hc_alpha: bare
// s/m; force (W): N, kN;
// a bare number is SI. On failure (also for an unknown name, a unit of the wrong dimension,
// NaN/Inf, trailing text) returns false and says why, naming the parameter, the text and what
// was expected.
bool ParseParameterValue(std::string_view name, std::string_view text, double shaft_stiffness,
                         double* value, std::string* why);

// Parses a plain quantity with an optional unit of the given dimension into SI (a speed into
// rad/s, although a bare speed is read as rpm).
// dimension: "length", "angle", "speed" (rpm, Hz, rad/s; bare = rpm), "time", "none"; also
// "stiffness" (without the "2000k" form: no shaft stiffness is known here), "mass", "damping".
bool ParseQuantity(std::string_view text, std::string_view dimension, double* value,
                   std::string* why);

constexpr double kPi = 3.14159265358979323846;
inline double RpmToRadPerSec(double rpm) { return rpm * 2.0 * kPi / 60.0; }
inline double RadPerSecToRpm(double w) { return w * 60.0 / (2.0 * kPi); }

}  // namespace rubid
