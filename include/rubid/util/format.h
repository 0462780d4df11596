// Numbers in messages, reports and files: one formatter for the whole library.
#pragma once

#include <string>

namespace rubid {

// printf's %.<digits>g (the format an ostream writes with precision(digits)): "0.1", "2.5e+07".
std::string FormatG(double value, int digits = 6);

// printf's %.<decimals>f: "1530.25".
std::string FormatFixed(double value, int decimals);

// `digits` significant digits in fixed notation with trailing zeros ("30.00", "0.1004",
// "2029"), scientific below 1e-4 and from 1e6 ("2.03e+09"); "nan", "inf", "-inf", "0".
std::string FormatSignificant(double value, int digits = 3);

}  // namespace rubid
