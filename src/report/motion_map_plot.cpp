#include "rubid/report/motion_map_plot.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <algorithm>
#include <vector>

#include "gnuplot_run.h"

namespace rubid {
namespace {

using report_internal::Q;
using report_internal::ScriptBuilder;

// Okabe-Ito colours per class, with grey for what is not a motion (not settled, failed).
const char* const kColours[8] = {"#e8e8e8", "#0072b2", "#56b4e9", "#009e73",
                                 "#e69f00", "#d55e00", "#999999", "#000000"};
const char* const kNames[8] = {"no contact", "period 1", "period 2", "period 3+",
                               "quasi-periodic", "chaotic", "not settled", "failed"};

// Half the spacing of a sorted grid (1 for a single value, so that its row still shows).
double HalfSpacing(const std::vector<double>& v, double scale) {
  return v.size() > 1 ? 0.5 * std::abs(v[1] - v[0]) * scale : 0.5 * std::max(std::abs(v[0] * scale) * 0.1, 1e-12);
}

// One panel: a filled box per cell, coloured by its class on a stepped palette.
void Panel(const MotionMap& map, bool up, const UserUnit& x_unit, const UserUnit& unit,
           ScriptBuilder* b) {
  std::vector<std::vector<double>> cols(3);
  for (size_t v = 0; v < map.values.size(); ++v) {
    for (size_t s = 0; s < map.swept_values.size(); ++s) {
      cols[0].push_back(map.swept_values[s] * x_unit.per_si);
      cols[1].push_back(map.values[v] * unit.per_si);
      cols[2].push_back(MotionColourClass(up ? map.Up(v, s) : map.Down(v, s)));
    }
  }
  const std::string data = b->Data(cols);
  const double dx = HalfSpacing(map.swept_values, x_unit.per_si);
  const double dy = HalfSpacing(map.values, unit.per_si);
  auto& s = b->s();
  s << "set title " << Q(up ? "up from rest" : "down from the top") << "\n"
    << "set xrange [" << report_internal::Num(map.swept_values.front() * x_unit.per_si - dx) << ":"
    << report_internal::Num(map.swept_values.back() * x_unit.per_si + dx) << "]\n"
    << "set yrange [" << report_internal::Num(map.values.front() * unit.per_si - dy) << ":"
    << report_internal::Num(map.values.back() * unit.per_si + dy) << "]\n"
    // Boxes 1 % wider than the grid, so that no hairline of background shows between cells.
    << "plot " << Q(data) << " using 1:2:(" << report_internal::Num(1.01 * dx) << "):(" << report_internal::Num(1.01 * dy)
    << "):3 with boxxyerror fs solid 1.0 noborder lc palette notitle\n";
}

}  // namespace

int MotionColourClass(const MotionCell& c) {
  switch (c.motion) {
    case MotionType::kNoContact: return 0;
    case MotionType::kPeriodic: return c.period >= 3 ? 3 : c.period;
    case MotionType::kQuasiPeriodic: return 4;
    case MotionType::kChaotic: return 5;
    case MotionType::kNotSettled: return 6;
    case MotionType::kFailed: return 7;
  }
  return 7;
}

bool DrawMotionMap(const MotionMap& map, const UserUnit& swept_unit, const UserUnit& unit,
                   const std::string& title,
                   const PlotOptions& options, PlotFormat format, PlotFile* figure,
                   std::string* error) {
  if (!options.IsValid(error)) return false;
  if (map.swept_values.empty() || map.values.empty()) {
    if (error) *error = "the motion map is empty";
    return false;
  }
  report_internal::GnuplotJob job;
  if (!job.Start(options, error)) return false;
  ScriptBuilder b(job.tmp.path(), options);
  const std::string name = format == PlotFormat::kPng ? "map.png" : "map.svg";
  b.s() << "set encoding utf8\n";
  b.Terminal(options.speed_width_px + 300, options.speed_height_px, name, format);
  auto& s = b.s();
  s << "set palette defined (";
  for (int k = 0; k < 8; ++k) {
    s << (k ? ", " : "") << k - 0.5 << " " << Q(kColours[k]) << ", " << k + 0.5 << " " << Q(kColours[k]);
  }
  s << ")\nset cbrange [-0.5:7.5]\nset cbtics (";
  for (int k = 0; k < 8; ++k) s << (k ? ", " : "") << Q(kNames[k]) << " " << k;
  s << ")\nset cbtics scale 0\nunset grid\n"
    << "set xlabel " << Q(map.SweptIsSpeed() ? "speed, rpm" : map.swept + ", " + swept_unit.label) << "\n"
    << "set ylabel " << Q(map.parameter + ", " + unit.label) << "\n"
    << "set multiplot layout 1,2 title " << Q(title) << "\n"
    << "unset colorbox\n";
  Panel(map, true, swept_unit, unit, &b);
  s << "set colorbox\nset rmargin 16\n";
  Panel(map, false, swept_unit, unit, &b);
  s << "unset multiplot\nunset output\n";
  if (!b.failed().empty()) {
    if (error) *error = "writing gnuplot data: " + b.failed();
    return false;
  }
  std::vector<PlotFile> figures(1);
  figures[0].kind = PlotKind::kMotionMap;
  figures[0].name = name;
  figures[0].title = title;
  figures[0].caption = "Motion type per cell: the up sweep (left) and the down sweep (right).";
  if (!report_internal::RunGnuplot(job.gnuplot, job.tmp.path(), s.str(), "the motion map", &figures, error))
    return false;
  *figure = std::move(figures[0]);
  return true;
}

}  // namespace rubid
