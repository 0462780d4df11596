// Small robust statistics shared by the bin scatter (fit_data.cpp) and the bin selection
// (bin_selection.cpp): internal, not part of the public API.
#pragma once

#include <algorithm>
#include <vector>

namespace rubid::internal {

// Median (the upper one for an even count); 0 for none.
inline double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Least-squares slope of v against its index (per element); 0 for fewer than two.
inline double SlopePerIndex(const std::vector<double>& v) {
  const double mid = 0.5 * (static_cast<double>(v.size()) - 1.0);
  double sxy = 0.0, sxx = 0.0;
  for (size_t i = 0; i < v.size(); ++i) {
    sxy += (i - mid) * v[i];
    sxx += (i - mid) * (i - mid);
  }
  return sxx > 0 ? sxy / sxx : 0.0;
}

}  // namespace rubid::internal
