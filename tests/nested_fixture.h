// A result.json with a nested pair, made from tests/data/report_result.json: its piecewise fit
// copied as a Kelvin-Voigt fit (one free parameter more, C_c) that fits better by a chosen
// likelihood ratio, so that the ranking's nested test (docs/ranking.md, "Nested laws") applies.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>

namespace rubid::test {

// Appends models[0] (piecewise, trivial loss) as "kelvin-voigt" with Cc free and its weighted
// residuals scaled so that (n rms_pw^2 - n rms_kv^2) / max(1, rms_kv^2) = lr.
inline void AddNestedKelvinVoigt(nlohmann::json* doc, double lr) {
  nlohmann::json kv = (*doc)["models"][0];
  const double n = kv["n_residuals"].get<double>(), rms_pw = kv["rms"].get<double>();
  const double ss_pw = n * rms_pw * rms_pw;
  double ss_kv = ss_pw / (1.0 + lr / n);  // rms_kv >= 1: lr = (ss_pw - ss_kv) n / ss_kv
  if (ss_kv < n) ss_kv = ss_pw - lr;      // rms_kv < 1: the scale is 1
  const double rms_kv = std::sqrt(ss_kv / n);
  kv["law"] = "kelvin-voigt";
  kv["rms"] = rms_kv;
  kv["cost"] = 0.5 * ss_kv;
  kv["n_parameters"] = kv["n_parameters"].get<int>() + 1;
  kv["parameters"]["Cc"] = {{"value", 3.0},    {"stderr", 40.0}, {"ci95", {0.0, 81.0}}, {"unit", "N.s/m"},
                            {"free", true},    {"identifiable", true}, {"reason", ""}};
  for (auto& s : kv["sweeps"]) {
    if (s.contains("rms") && s["rms"].is_number()) s["rms"] = s["rms"].get<double>() * rms_kv / rms_pw;
    if (!s.contains("residuals") || !s["residuals"].is_object()) continue;
    for (auto& [name, column] : s["residuals"].items())
      for (auto& v : column)
        if (v.is_number()) v = v.get<double>() * rms_kv / rms_pw;
  }
  (*doc)["models"].push_back(kv);
}

}  // namespace rubid::test
