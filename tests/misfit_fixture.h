// A result.json whose replay could not follow the data, made from
// tests/data/report_result.json: every law misfits, piecewise by a weighted rms of 57.5 and
// rebound by 58.4, and the misfit sits in the first three bins of the run-down (its start
// state), the other bins within the noise (+-1 sigma).
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

namespace rubid::test {

// Residuals per bin (in sigma) for one law's sweep: +-1, and `first` in the first 3 bins.
inline nlohmann::json StartStateResiduals(int n_bins, double first) {
  nlohmann::json r = nlohmann::json::object();
  for (const char* c : {"pp_x_um", "pp_y_um"}) {
    nlohmann::json a = nlohmann::json::array();
    for (int b = 0; b < n_bins; ++b) a.push_back(b < 3 && first > 0 ? first : (b % 2 ? 1.0 : -1.0));
    r[c] = a;
  }
  return r;
}

// Rewrites the fixture: models[i] rms and cost set to the target, residuals added so that their
// rms is that target (the trivial loss: cost = 0.5 n rms^2), and the fitted curves moved to
// measured + residual x sigma (the fixture's sigma, 1.5 um), so that the figures agree.
inline void MakeStartStateRecord(nlohmann::json* doc) {
  const double targets[] = {57.5, 58.4};
  for (int i = 0; i < 2; ++i) {
    nlohmann::json& m = (*doc)["models"][i];
    const int n = m["n_residuals"].get<int>();  // 2 sweeps x 17 bins x 2 features = 68
    const double rms = targets[i];
    m["rms"] = rms;
    m["cost"] = 0.5 * n * rms * rms;
    // Sum r^2 = n rms^2 = (n - 6) * 1 + 6 first^2, from the down sweep's first 3 bins x 2 features.
    const double first = std::sqrt((n * rms * rms - (n - 6)) / 6.0);
    for (std::size_t j = 0; j < m["sweeps"].size(); ++j) {
      auto& s = m["sweeps"][j];
      const bool down = s["name"] == "d100_down";
      const int bins = 17;
      s["residuals"] = StartStateResiduals(bins, down ? first : 0.0);
      s["rms"] = down ? std::sqrt((6 * first * first + 28) / 34.0) : 1.0;
      const double sigma = (*doc)["settings"]["features"]["pp_x"]["sigma"];
      for (auto& c : m["curves"]) {
        if (c["sweep"] != s["name"]) continue;
        for (const char* col : {"pp_x_um", "pp_y_um"}) {
          for (int b = 0; b < bins; ++b) {
            c[col][b] = (*doc)["sweeps"][j]["measured"][col][b].get<double>() +
                        sigma * s["residuals"][col][b].get<double>();
          }
        }
      }
    }
  }
}

}  // namespace rubid::test
