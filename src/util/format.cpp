#include "rubid/util/format.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace rubid {

std::string FormatG(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, value);
  return buf;
}

std::string FormatFixed(double value, int decimals) {
  char buf[352];  // %.Nf of 1e308 with a few decimals
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

std::string FormatSignificant(double value, int digits) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  const double a = std::abs(value);
  if (a == 0.0) return "0";
  if (a >= 1e6 || a < 1e-4) {
    std::snprintf(buf, sizeof buf, "%.*e", digits - 1, value);
    return buf;
  }
  // Digits after the point so that `digits` significant digits show (none at or above 10^digits).
  const int magnitude = static_cast<int>(std::floor(std::log10(a)));
  int decimals = std::max(0, digits - 1 - magnitude);
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  // Rounding may have added a digit (9.996 -> "10.00"); one fewer decimal then.
  const double rounded = std::abs(std::strtod(buf, nullptr));
  if (decimals > 0 && rounded > 0 && static_cast<int>(std::floor(std::log10(rounded))) > magnitude) {
    std::snprintf(buf, sizeof buf, "%.*f", decimals - 1, value);
  }
  return buf;
}

}  // namespace rubid
