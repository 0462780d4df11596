#include "rubid/report/user_units.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rubid/rank/rank.h"
#include "rubid/util/units.h"

namespace rubid {

UserUnit UserUnitFor(std::string_view name, double shaft_k, std::string_view si_unit) {
  if (name == "e" || name == "db" || name == "d") return {1e6, "", "µm"};
  if (name == "Rs") return {1e3, "", "mm"};
  if (name == "beta" || name == "W_angle") return {180.0 / kPi, "", "deg"};
  if (name == "Kc" && shaft_k > 0) return {1.0 / shaft_k, "k", "× k"};
  if (name == "k") return {1e-3, "", "N/mm"};
  if (name == "m") return {1.0, "", "kg"};
  if (name == "c") return {1.0, "", "kg/s"};
  if (name == "mu" || name == "nu") return {1.0, "", "-"};
  if (name == "Kh") return {1.0, "", "N/m^1.5"};
  if (name == "hc_alpha") return {1.0, "", "s/m"};
  return {1.0, "", si_unit.empty() ? std::string("SI") : std::string(si_unit)};
}

std::string FormatUser(const UserUnit& unit, double value_si) {
  return FormatSignificant(value_si * unit.per_si, 3) + unit.suffix;
}

std::string FormatUserAt(const UserUnit& unit, double value_si, double uncertainty_si) {
  const double v = value_si * unit.per_si, u = std::abs(uncertainty_si * unit.per_si);
  if (!(u > 0) || !std::isfinite(u) || !std::isfinite(v) || std::abs(v) >= 1e6 || u < 1e-8) {
    return FormatUser(unit, value_si);
  }
  const int decimals = std::max(0, 1 - static_cast<int>(std::floor(std::log10(u))));
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf + unit.suffix;
}

}  // namespace rubid
