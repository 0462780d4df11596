// Pieces the result.json and fit.h5 writers share (private to src/fit).
#pragma once

#include <string>
#include <vector>

#include "rubid/features/features.h"

namespace rubid::output_internal {

// Every feature column, in the measurement store's order, with its conversion to user units.
struct Column {
  const char* name;
  double Features::*member;  // nullptr: speed_rpm / n_revs / period
  double scale;
};
inline const std::vector<Column>& Columns() {
  static const std::vector<Column> c = {
      {"speed_rpm", nullptr, 1},
      {"n_revs", nullptr, 1},
      {"pp_x_um", &Features::pp_x, 1e6},
      {"pp_y_um", &Features::pp_y, 1e6},
      {"mean_x_um", &Features::mean_x, 1e6},
      {"mean_y_um", &Features::mean_y, 1e6},
      {"amp_1x_x_um", &Features::amp_1x_x, 1e6},
      {"phase_1x_x_deg", &Features::phase_1x_x, 1},
      {"amp_1x_y_um", &Features::amp_1x_y, 1e6},
      {"phase_1x_y_deg", &Features::phase_1x_y, 1},
      {"amp_2x_x_um", &Features::amp_2x_x, 1e6},
      {"amp_2x_y_um", &Features::amp_2x_y, 1e6},
      {"amp_3x_x_um", &Features::amp_3x_x, 1e6},
      {"amp_3x_y_um", &Features::amp_3x_y, 1e6},
      {"amp_half_x_um", &Features::amp_half_x, 1e6},
      {"amp_half_y_um", &Features::amp_half_y, 1e6},
      {"amp_third_x_um", &Features::amp_third_x, 1e6},
      {"amp_third_y_um", &Features::amp_third_y, 1e6},
      {"period", nullptr, 1},
  };
  return c;
}

inline double ColumnValue(const Features& f, const Column& c) {
  if (c.member) return f.*(c.member) * c.scale;
  if (std::string(c.name) == "speed_rpm") return f.speed_rpm;
  if (std::string(c.name) == "n_revs") return f.n_revs;
  return f.period;
}

// Column values along a sweep; phases unwrapped so that the curve does not jump at 360 deg.
inline std::vector<double> ColumnValues(const std::vector<Features>& bins, const Column& c) {
  std::vector<double> v;
  for (const Features& f : bins) v.push_back(ColumnValue(f, c));
  if (std::string(c.name).find("phase") == 0) UnwrapPhaseDeg(&v);
  return v;
}

}  // namespace rubid::output_internal
