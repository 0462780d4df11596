// The colour maps of a sweep study: result columns (or columns derived from the per-speed ones)
// over the two parameters of its grid.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include "report_parts.h"
#include "rubid/model/model.h"
#include "rubid/report/user_units.h"
#include "rubid/study/report.h"
#include "rubid/study/task.h"

namespace rubid::study_internal {
namespace {

// The per-speed columns "<prefix><rpm>rpm" of one quantity and leg, by speed ascending.
std::vector<std::pair<double, const std::vector<double>*>> PerSpeed(const StudyResults& r,
                                                                    const std::string& prefix) {
  std::vector<std::pair<double, const std::vector<double>*>> out;
  for (size_t j = 0; j < r.number_names.size(); ++j) {
    const std::string& n = r.number_names[j];
    if (n.rfind(prefix, 0) != 0 || n.size() < prefix.size() + 4 || n.compare(n.size() - 3, 3, "rpm") != 0) continue;
    const std::string rpm = n.substr(prefix.size(), n.size() - prefix.size() - 3);
    char* end = nullptr;
    const double v = std::strtod(rpm.c_str(), &end);
    if (end && *end == '\0') out.emplace_back(v, &r.numbers[j]);
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

// Largest |change| of pk-pk x between neighbouring speeds of a leg, µm: a jump shows as one
// step far larger than the others.
std::vector<double> MaxJump(const StudyResults& r, const std::string& dir) {
  const auto legs = PerSpeed(r, "pp_x_um_" + dir + "_");
  std::vector<double> out(r.rows(), std::nan(""));
  for (size_t i = 0; i < r.rows() && legs.size() > 1; ++i) {
    double m = 0;
    for (size_t s = 1; s < legs.size(); ++s) m = std::max(m, std::abs((*legs[s].second)[i] - (*legs[s - 1].second)[i]));
    if (r.ok[i]) out[i] = m;
  }
  return out;
}

// Largest |up - down| pk-pk x at one speed, µm: where the legs differ the rotor has two
// attractors there (hysteresis).
std::vector<double> Hysteresis(const StudyResults& r) {
  const auto up = PerSpeed(r, "pp_x_um_up_"), down = PerSpeed(r, "pp_x_um_down_");
  std::vector<double> out(r.rows(), std::nan(""));
  for (size_t i = 0; i < r.rows(); ++i) {
    double m = -1;
    for (const auto& [rpm, col] : up) {
      for (const auto& [rpm2, col2] : down) {
        if (rpm2 == rpm) m = std::max(m, std::abs((*col)[i] - (*col2)[i]));
      }
    }
    if (r.ok[i] && m >= 0) out[i] = m;
  }
  return out;
}

// The worst motion over a leg: 0 period 1, 1 period 2, 2 period 3 or more, 3 not periodic.
std::vector<double> MotionClass(const StudyResults& r, const std::string& dir) {
  const auto periods = PerSpeed(r, "period_revs_" + dir + "_");
  std::vector<double> out(r.rows(), std::nan(""));
  for (size_t i = 0; i < r.rows() && !periods.empty(); ++i) {
    if (!r.ok[i]) continue;
    int worst = 0;
    for (const auto& [rpm, col] : periods) {
      const double p = (*col)[i];
      worst = std::max(worst, !(p >= 1) ? 3 : p >= 3 ? 2 : static_cast<int>(p) - 1);
    }
    out[i] = worst;
  }
  return out;
}

std::string Readable(const std::string& column) {
  std::string s = column;
  for (const char* axis : {"x", "y"}) {
    const std::string from = std::string("pp_") + axis, to = std::string("pk-pk ") + axis;
    const auto a = s.find(from);
    if (a != std::string::npos) s.replace(a, from.size(), to);
  }
  for (const char* from : {"_um", "_rpm", "_deg"}) {
    const auto a = s.find(from);
    if (a != std::string::npos) s.replace(a, std::string(from).size(), "");
  }
  std::replace(s.begin(), s.end(), '_', ' ');
  const bool um = column.find("_um") != std::string::npos, rpm = column.find("_rpm") != std::string::npos;
  return s + (um ? ", µm" : rpm ? ", rpm" : column.find("_deg") != std::string::npos ? ", deg" : "");
}

// Sorted distinct values and the index of each task's value among them (-1 for NaN).
std::vector<double> Distinct(const std::vector<double>& v, std::vector<int>* at) {
  std::vector<double> d;
  for (double x : v) {
    if (std::isfinite(x)) d.push_back(x);
  }
  std::sort(d.begin(), d.end());
  d.erase(std::unique(d.begin(), d.end()), d.end());
  at->clear();
  for (double x : v) {
    at->push_back(std::isfinite(x) ? static_cast<int>(std::lower_bound(d.begin(), d.end(), x) - d.begin()) : -1);
  }
  return d;
}

}  // namespace

std::vector<std::string> LabelAxes(const StudyResults& r) {
  std::vector<std::string> axes;
  if (r.rows() == 0) return axes;
  std::istringstream in(r.label[0]);
  for (std::string tok; in >> tok;) {
    const auto eq = tok.find('=');
    if (eq == std::string::npos || tok.rfind("sobol#", 0) == 0) continue;
    const std::string name = tok.substr(0, eq);
    if (name != "seed" && name != "law") axes.push_back(name);
  }
  return axes;
}

bool MapColumn(const StudyResults& r, const std::string& name, MapValues* out, std::string* error) {
  MapValues m;
  m.name = name;
  m.label = Readable(name);
  if (const auto* col = r.Numbers(name)) {
    m.values = *col;
  } else if (name == "hysteresis_pp_x_um") {
    m.values = Hysteresis(r);
    m.label = "largest |up - down| pk-pk x at one speed, µm";
  } else if (name == "max_jump_pp_x_um_up" || name == "max_jump_pp_x_um_down") {
    const std::string dir = name.substr(name.rfind('_') + 1);
    m.values = MaxJump(r, dir);
    m.label = "largest step of pk-pk x between speeds (" + dir + "), µm";
  } else if (name == "motion_class_up" || name == "motion_class_down") {
    const std::string dir = name.substr(name.rfind('_') + 1);
    m.values = MotionClass(r, dir);
    m.categories = {"period 1", "period 2", "period 3+", "no period found"};
    m.label = "worst motion over the speeds (" + dir + ")";
  } else {
    std::string derived;
    for (const auto& d : StudyDerivedMapColumns()) derived += (derived.empty() ? "" : ", ") + d;
    *error = "map column '" + name + "': not in " + r.path + " (give a number column of results.csv, or one of " +
             derived + ")";
    return false;
  }
  *out = std::move(m);
  return true;
}

std::vector<std::string> DefaultMapColumns(const StudyResults& r) {
  const bool up = r.Numbers("peak_pp_x_um_up"), down = r.Numbers("peak_pp_x_um_down");
  const std::string dir = up ? "up" : "down";
  std::vector<std::string> out;
  if (up || down) out.push_back("peak_pp_x_um_" + dir);
  if (up && down) out.push_back("hysteresis_pp_x_um");
  if (up || down) out.push_back("max_jump_pp_x_um_" + dir);
  // The class only where some speed's motion was found periodic: the sweep's classifier asks
  // the motion to repeat to 1e-6 (SweepOptions), which short settles do not reach.
  bool periodic = false;
  for (const auto& [rpm, col] : PerSpeed(r, "period_revs_" + dir + "_")) {
    for (double p : *col) periodic = periodic || p >= 1;
  }
  if (periodic) out.push_back("motion_class_" + dir);
  return out;
}

bool SweepMaps(const StudyResults& r, const std::vector<std::string>& columns, double shaft_k,
               std::vector<ColourMapFigure>* maps, std::string* note, std::string* error) {
  maps->clear();
  std::vector<MapValues> values;
  for (const auto& c : columns) {  // every column checked before any note: a typo is an error
    values.emplace_back();
    if (!MapColumn(r, c, &values.back(), error)) return false;
  }
  const std::vector<std::string> axes = LabelAxes(r);
  if (axes.size() != 2 || !r.Numbers(StudyColumn(axes[0])) || !r.Numbers(StudyColumn(axes[1]))) {
    *note = "No colour map: the maps need a [[grid]] of exactly two parameters (this study's tasks vary " +
            std::to_string(axes.size()) + (r.label.empty() || r.label[0].find("sobol#") == std::string::npos
                                                ? " grid parameters)." : " grid parameters and a Sobol design).");
    return true;
  }
  std::vector<int> ix, iy;
  const UserUnit ux = UserUnitFor(axes[1], shaft_k, ParameterUnit(axes[1]));
  const UserUnit uy = UserUnitFor(axes[0], shaft_k, ParameterUnit(axes[0]));
  std::vector<double> xs = *r.Numbers(StudyColumn(axes[1])), ys = *r.Numbers(StudyColumn(axes[0]));
  for (double& v : xs) v *= ux.per_si;
  for (double& v : ys) v *= uy.per_si;
  const std::vector<double> gx = Distinct(xs, &ix), gy = Distinct(ys, &iy);
  std::vector<int> seen(gx.size() * gy.size(), 0);
  for (size_t i = 0; i < r.rows(); ++i) {
    if (ix[i] < 0 || iy[i] < 0 || ++seen[iy[i] * gx.size() + ix[i]] > 1) {
      *note = "No colour map: task " + std::to_string(r.task[i]) + " (" + r.label[i] +
              ") is not one cell of a grid of " + axes[0] + " and " + axes[1] + ".";
      return true;
    }
  }
  for (size_t k = 0; k < values.size(); ++k) {
    ColourMapFigure f;
    f.name = "map-" + std::to_string(k + 1) + ".svg";
    f.title = values[k].label;
    f.caption = "Column " + values[k].name + " of " + r.path + " per grid cell (" + axes[0] + " up, " + axes[1] +
                " across); grey: a failed task.";
    f.x_label = axes[1] + ", " + ux.label;
    f.y_label = axes[0] + ", " + uy.label;
    f.value_label = values[k].label;
    f.x = gx;
    f.y = gy;
    f.values.assign(gx.size() * gy.size(), std::nan(""));
    for (size_t i = 0; i < r.rows(); ++i) f.values[iy[i] * gx.size() + ix[i]] = r.ok[i] ? values[k].values[i] : std::nan("");
    f.categories = values[k].categories;
    f.log_x = gx.front() > 0 && gx.back() / gx.front() >= 8;
    f.log_y = gy.front() > 0 && gy.back() / gy.front() >= 8;
    maps->push_back(std::move(f));
  }
  return true;
}

}  // namespace rubid::study_internal
