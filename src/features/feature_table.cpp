#include "rubid/features/feature_table.h"

#include <cmath>
#include <stdexcept>

namespace rubid {
namespace {

// One table column: how to get it from the features (SI) and how to put it back.
struct ColumnSpec {
  const char* name;
  const char* unit;
  const char* description;
  double scale;  // SI -> table unit
  bool integer;
  double Features::*member;  // nullptr for the integer fields, handled by name
};

constexpr double kUm = 1e6;

const std::vector<ColumnSpec>& Specs() {
  static const std::vector<ColumnSpec> specs = {
      {"speed_rpm", "rpm", "mean speed of the revolutions in the bin", 1.0, false,
       &Features::speed_rpm},
      {"n_revs", "1", "revolutions used", 1.0, true, nullptr},
      {"pp_x_um", "um", "direct pk-pk, x (horizontal)", kUm, false, &Features::pp_x},
      {"pp_y_um", "um", "direct pk-pk, y (toward the protrusion)", kUm, false, &Features::pp_y},
      {"mean_x_um", "um", "orbit centre, x", kUm, false, &Features::mean_x},
      {"mean_y_um", "um", "orbit centre, y", kUm, false, &Features::mean_y},
      {"amp_1x_x_um", "um", "1X amplitude, pk-pk, x", kUm, false, &Features::amp_1x_x},
      {"phase_1x_x_deg", "deg", "1X phase lag (Bently), x, unwrapped along the sweep", 1.0, false,
       &Features::phase_1x_x},
      {"amp_1x_y_um", "um", "1X amplitude, pk-pk, y", kUm, false, &Features::amp_1x_y},
      {"phase_1x_y_deg", "deg", "1X phase lag (Bently), y, unwrapped along the sweep", 1.0, false,
       &Features::phase_1x_y},
      {"amp_2x_x_um", "um", "2X amplitude, pk-pk, x", kUm, false, &Features::amp_2x_x},
      {"amp_2x_y_um", "um", "2X amplitude, pk-pk, y", kUm, false, &Features::amp_2x_y},
      {"amp_3x_x_um", "um", "3X amplitude, pk-pk, x", kUm, false, &Features::amp_3x_x},
      {"amp_3x_y_um", "um", "3X amplitude, pk-pk, y", kUm, false, &Features::amp_3x_y},
      {"amp_half_x_um", "um", "1/2X amplitude, pk-pk, x", kUm, false, &Features::amp_half_x},
      {"amp_half_y_um", "um", "1/2X amplitude, pk-pk, y", kUm, false, &Features::amp_half_y},
      {"amp_third_x_um", "um", "1/3X amplitude, pk-pk, x", kUm, false, &Features::amp_third_x},
      {"amp_third_y_um", "um", "1/3X amplitude, pk-pk, y", kUm, false, &Features::amp_third_y},
      {"period", "rev", "revolutions per repeat of the motion (0: not periodic)", 1.0, true,
       nullptr},
  };
  return specs;
}

}  // namespace

ReducedTable MakeReducedTable(const std::vector<Features>& bins) {
  ReducedTable table;
  for (const ColumnSpec& spec : Specs()) {
    ReducedColumn col{spec.name, spec.unit, spec.description, spec.integer, {}};
    for (const Features& f : bins) {
      double v = 0.0;
      if (spec.member) v = f.*spec.member * spec.scale;
      else if (col.name == "n_revs") v = f.n_revs;
      else v = f.period;
      col.values.push_back(v);
    }
    if (col.unit == "deg") UnwrapPhaseDeg(&col.values);
    table.columns.push_back(std::move(col));
  }
  return table;
}

bool FeaturesFromTable(const ReducedTable& table, std::vector<Features>* bins,
                       std::string* error) {
  const std::size_t rows = table.rows();
  bins->assign(rows, Features());
  for (const ColumnSpec& spec : Specs()) {
    const ReducedColumn* col = table.Find(spec.name);
    if (!col) {
      *error = std::string("reduced table has no column '") + spec.name + "'";
      return false;
    }
    if (col->values.size() != rows) {
      *error = std::string("reduced column '") + spec.name + "' has " +
               std::to_string(col->values.size()) + " rows, expected " + std::to_string(rows);
      return false;
    }
    for (std::size_t i = 0; i < rows; ++i) {
      double v = col->values[i];
      Features& f = (*bins)[i];
      if (spec.member) {
        if (col->unit == "deg") v = std::fmod(std::fmod(v, 360.0) + 360.0, 360.0);
        f.*spec.member = v / spec.scale;
      } else if (col->name == "n_revs") {
        f.n_revs = static_cast<int>(std::lround(v));
      } else {
        f.period = static_cast<int>(std::lround(v));
      }
    }
  }
  return true;
}

FullSpectrumTable MakeFullSpectrumTable(const std::vector<FullSpectrum>& bins) {
  FullSpectrumTable t;
  if (bins.empty()) return t;
  t.order = bins.front().order;
  for (const FullSpectrum& b : bins) {
    if (b.order != t.order) throw std::invalid_argument("full spectra on different order grids");
    for (double a : b.amp_pp) t.amp_pp_um.push_back(a * 1e6);
    t.n_revs.push_back(b.n_revs);
  }
  return t;
}

}  // namespace rubid
