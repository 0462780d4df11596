#include "rubid/model/model.h"

#include <cmath>
#include <sstream>

namespace rubid {

std::string_view LawName(ContactLaw law) {
  switch (law) {
    case ContactLaw::kPiecewiseLinear: return "piecewise";
    case ContactLaw::kRebound: return "rebound";
    case ContactLaw::kHuntCrossley: return "hunt-crossley";
    case ContactLaw::kKelvinVoigt: return "kelvin-voigt";
  }
  return "unknown";
}

bool ParseLaw(std::string_view name, ContactLaw* law) {
  if (name == "piecewise" || name == "piecewise-linear" || name == "pwl") {
    *law = ContactLaw::kPiecewiseLinear;
  } else if (name == "rebound" || name == "restitution") {
    *law = ContactLaw::kRebound;
  } else if (name == "hunt-crossley" || name == "hc" || name == "huntcrossley") {
    *law = ContactLaw::kHuntCrossley;
  } else if (name == "kelvin-voigt" || name == "kv" || name == "kelvinvoigt") {
    *law = ContactLaw::kKelvinVoigt;
  } else {
    return false;
  }
  return true;
}

const std::vector<std::string>& ParameterNames() {
  static const std::vector<std::string> names = {"m",  "c",  "k",  "e",  "beta", "db",      "d",
                                                 "Rs", "Kc", "mu", "nu", "Kh",   "hc_alpha",
                                                 "Cc", "W",  "W_angle"};
  return names;
}

bool LawHasParameter(ContactLaw law, std::string_view name) {
  if (name == "Kc") return law == ContactLaw::kPiecewiseLinear || law == ContactLaw::kKelvinVoigt;
  if (name == "Cc") return law == ContactLaw::kKelvinVoigt;
  if (name == "nu") return law == ContactLaw::kRebound;
  if (name == "Kh" || name == "hc_alpha") return law == ContactLaw::kHuntCrossley;
  for (const auto& n : ParameterNames()) {
    if (n == name) return true;  // shared: m, c, k, e, beta, db, d, Rs, mu, W, W_angle
  }
  return false;
}

std::string_view ParameterUnit(std::string_view name) {
  if (name == "m") return "kg";
  if (name == "c") return "kg/s";
  if (name == "k" || name == "Kc") return "N/m";
  if (name == "e" || name == "db" || name == "d" || name == "Rs") return "m";
  if (name == "beta" || name == "W_angle") return "rad";
  if (name == "Cc") return "N.s/m";
  if (name == "W") return "N";
  if (name == "Kh") return "N/m^1.5";
  if (name == "hc_alpha") return "s/m";
  return "-";
}

namespace {
// Appends a message when a value is non-finite or outside [lo, hi] (open at lo when strict).
bool Check(std::string_view name, double v, double lo, double hi, bool strict_lo,
           std::string* why) {
  const bool ok = std::isfinite(v) && (strict_lo ? v > lo : v >= lo) && v <= hi;
  if (!ok && why) {
    std::ostringstream os;
    os << "parameter " << name << " = " << v << " is outside the allowed range "
       << (strict_lo ? "(" : "[") << lo << ", " << hi << "]";
    *why = os.str();
  }
  return ok;
}
}  // namespace

template <>
bool ModelT<double>::IsValid(std::string* why) const {
  constexpr double inf = HUGE_VAL;
  return Check("m", m, 0, inf, true, why) && Check("c", c, 0, inf, false, why) &&
         Check("k", k, 0, inf, true, why) && Check("e", e, 0, 1.0, false, why) &&
         Check("beta", beta, -1e3, 1e3, false, why) && Check("db", db, 0, 1.0, false, why) &&
         Check("d", d, 0, 1.0, true, why) && Check("Rs", Rs, 0, 10.0, false, why) &&
         Check("Kc", Kc, 0, inf, false, why) && Check("mu", mu, 0, 10.0, false, why) &&
         Check("nu", nu, 0, 1.0, false, why) && Check("Kh", Kh, 0, inf, false, why) &&
         Check("hc_alpha", hc_alpha, 0, inf, false, why) && Check("Cc", Cc, 0, inf, false, why) &&
         Check("W", W, 0, 1e6, false, why) && Check("W_angle", W_angle, -1e3, 1e3, false, why) &&
         Check("stick_velocity", stick_velocity, 0, inf, false, why);
}

double NaturalFrequency(const Model& model) { return std::sqrt(model.k / model.m); }

double CriticalSpeedRpm(const Model& model) {
  return NaturalFrequency(model) * 60.0 / (2.0 * 3.14159265358979323846);
}

}  // namespace rubid
