// Parameter values in the units a rotordynamics engineer reads: lengths in µm, angles in
// degrees, contact stiffness as a multiple of the shaft stiffness ("2000k"), k in N/mm.
#pragma once

#include <string>
#include <string_view>

namespace rubid {

struct UserUnit {
  double per_si = 1.0;     // user value = SI value * per_si
  std::string suffix;      // appended to each number ("k" for Kc), usually empty
  std::string label;       // the unit column ("µm", "deg", "× k", "-")
};

// The user unit of a named parameter; shaft_k (N/m) sets the Kc multiple. Unknown names keep
// their SI value and the given SI unit.
UserUnit UserUnitFor(std::string_view name, double shaft_k, std::string_view si_unit = "");

// "2000k", "36.0", "30.0": three significant digits in the user unit, with the suffix.
std::string FormatUser(const UserUnit& unit, double value_si);

// A number to the decimal place of its uncertainty's second significant digit (the usual way
// of quoting an estimate): 35.9983 with a standard error 0.0099, 1691k with 28k. Falls back to
// FormatUser for a zero or non-finite uncertainty, or magnitudes that would need an exponent.
std::string FormatUserAt(const UserUnit& unit, double value_si, double uncertainty_si);

}  // namespace rubid
