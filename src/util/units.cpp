// Unit-carrying values: a number, optional blanks, and a unit from one table of all dimensions, so
// that a unit of the wrong dimension is named as such ("rpm is a speed, expected a length").
#include "rubid/util/units.h"

#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

namespace rubid {
namespace {

struct Unit {
  std::string_view name;
  std::string_view dimension;
  double factor;  // SI value of one unit
};

// "k" (a multiple of the shaft stiffness) has factor 0: the caller supplies it.
constexpr Unit kUnits[] = {
    {"m", "length", 1.0},          {"cm", "length", 1e-2},       {"mm", "length", 1e-3},
    {"um", "length", 1e-6},        {"\xC2\xB5m", "length", 1e-6},  // U+00B5 micro sign
    {"\xCE\xBCm", "length", 1e-6},  // U+03BC Greek mu
    {"mil", "length", 25.4e-6},    {"in", "length", 25.4e-3},
    {"rad", "angle", 1.0},         {"deg", "angle", kPi / 180.0}, {"\xC2\xB0", "angle", kPi / 180.0},
    {"rpm", "speed", 2.0 * kPi / 60.0}, {"Hz", "speed", 2.0 * kPi}, {"rad/s", "speed", 1.0},
    {"s", "time", 1.0},            {"ms", "time", 1e-3},          {"us", "time", 1e-6},
    {"N/m", "stiffness", 1.0},     {"N/mm", "stiffness", 1e3},    {"N/um", "stiffness", 1e6},
    {"kN/m", "stiffness", 1e3},    {"kN/mm", "stiffness", 1e6},   {"MN/m", "stiffness", 1e6},
    {"k", "stiffness", 0.0},
    {"kg", "mass", 1.0},           {"g", "mass", 1e-3},
    {"kg/s", "damping", 1.0},      {"N.s/m", "damping", 1.0},     {"N*s/m", "damping", 1.0},
    {"Ns/m", "damping", 1.0},
    {"N/m^1.5", "hertzian stiffness", 1.0},
    {"s/m", "inverse velocity", 1.0},
    {"N", "force", 1.0},           {"kN", "force", 1e3},
};

// What a bare number means, and the units to list, per dimension.
struct Dimension {
  std::string_view name;
  std::string_view label;  // for messages, with its article
  std::string_view units;  // for messages; the first is what a bare number means
};
constexpr Dimension kDimensions[] = {
    {"length", "a length", "bare = m; m, cm, mm, um (µm), mil, in"},
    {"angle", "an angle", "bare = rad; rad, deg"},
    {"speed", "a speed", "bare = rpm; rpm, Hz, rad/s"},
    {"time", "a time", "bare = s; s, ms, us"},
    {"none", "a dimensionless number", "no unit"},
    {"stiffness", "a stiffness",
     "bare = N/m; N/m, N/mm, N/um, kN/m, kN/mm, MN/m, or a multiple of the shaft stiffness: 2000k"},
    {"mass", "a mass", "bare = kg; kg, g"},
    {"damping", "a damping coefficient", "bare = kg/s; kg/s, N.s/m"},
    {"hertzian stiffness", "a Hertzian stiffness", "a bare number in N/m^1.5"},
    {"inverse velocity", "a damping factor", "a bare number in s/m"},
    {"force", "a force", "bare = N; N, kN"},
};

const Dimension* FindDimension(std::string_view name) {
  for (const Dimension& d : kDimensions)
    if (d.name == name) return &d;
  return nullptr;
}

const Unit* FindUnit(std::string_view name) {
  for (const Unit& u : kUnits)
    if (u.name == name) return &u;
  return nullptr;
}

struct Parameter {
  std::string_view name, dimension;
};
constexpr Parameter kParameters[] = {
    {"m", "mass"},       {"c", "damping"},   {"k", "stiffness"},  {"e", "length"},
    {"beta", "angle"},   {"db", "length"},   {"d", "length"},     {"Rs", "length"},
    {"Kc", "stiffness"}, {"mu", "none"},     {"nu", "none"},      {"Kh", "hertzian stiffness"},
    {"hc_alpha", "inverse velocity"}, {"Cc", "damping"}, {"W", "force"}, {"W_angle", "angle"},
};

std::string_view Trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

// Built by appending: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
std::string Quoted(std::string_view v) {
  std::string q(1, '"');
  q.append(v);
  q.push_back('"');
  return q;
}

bool Fail(std::string_view text, const std::string& problem, std::string* why) {
  if (why) *why = Quoted(text).append(": ").append(problem);
  return false;
}

// shaft_stiffness == nullptr: not known here, so a multiple of k is an error.
bool Parse(std::string_view text, const Dimension& dim, const double* shaft_stiffness,
           double* value, std::string* why) {
  const std::string expected = "expected " + std::string(dim.label) + " (" +
                               std::string(dim.units) + ")";
  std::string_view s = Trim(text);
  if (s.empty()) return Fail(text, "empty value, " + expected, why);
  std::string_view digits = s;
  if (digits.front() == '+') digits.remove_prefix(1);  // from_chars does not take a '+'
  double number = 0.0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), number);
  if (ec == std::errc::result_out_of_range)
    return Fail(text, "number out of range, " + expected, why);
  if (ec != std::errc() || end == digits.data())
    return Fail(text, "not a number, " + expected, why);
  if (!std::isfinite(number)) return Fail(text, "not a finite number, " + expected, why);
  const std::string_view unit_text = Trim(std::string_view(end, digits.data() + digits.size() - end));

  if (unit_text.empty()) {
    *value = dim.name == "speed" ? RpmToRadPerSec(number) : number;  // a bare speed is rpm
    return true;
  }
  const Unit* unit = FindUnit(unit_text);
  if (unit == nullptr)
    return Fail(text, "unknown unit or trailing text " + Quoted(unit_text) + ", " + expected, why);
  if (unit->dimension != dim.name)
    return Fail(text, Quoted(unit->name) + (unit->name == "k" ? " (a multiple of the shaft k)" : "") +
                          " is a unit of " + std::string(unit->dimension) + ", " + expected, why);
  double factor = unit->factor;
  if (unit->name == "k") {
    if (shaft_stiffness == nullptr)
      return Fail(text, "a multiple of the shaft stiffness k is not allowed here (no k known)", why);
    if (!(*shaft_stiffness > 0.0) || !std::isfinite(*shaft_stiffness))
      return Fail(text, "a multiple of the shaft stiffness needs k > 0, have k = " +
                            std::to_string(*shaft_stiffness) + " N/m", why);
    factor = *shaft_stiffness;
  }
  const double si = number * factor;
  if (!std::isfinite(si)) return Fail(text, "value out of range, " + expected, why);
  *value = si;
  return true;
}

}  // namespace

bool ParseQuantity(std::string_view text, std::string_view dimension, double* value,
                   std::string* why) {
  const Dimension* dim = FindDimension(dimension);
  if (dim == nullptr) {
    if (why) *why = "unknown dimension " + Quoted(dimension);
    return false;
  }
  return Parse(text, *dim, nullptr, value, why);
}

bool ParseParameterValue(std::string_view name, std::string_view text, double shaft_stiffness,
                         double* value, std::string* why) {
  for (const Parameter& p : kParameters) {
    if (p.name != name) continue;
    if (Parse(text, *FindDimension(p.dimension), &shaft_stiffness, value, why)) return true;
    if (why) *why = std::string(name).append(" = ").append(*why);
    return false;
  }
  if (why) {
    *why = "unknown parameter " + Quoted(name) + " (known:";
    for (const Parameter& p : kParameters) why->append(" ").append(p.name);
    *why += ")";
  }
  return false;
}

}  // namespace rubid
