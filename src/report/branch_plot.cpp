#include "rubid/report/branch_plot.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "branch_figure.h"
#include "gnuplot_run.h"

namespace rubid {
namespace {

using report_internal::Q;
using report_internal::ScriptBuilder;

// Okabe-Ito, one colour per period.
const char* const kColours[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"};

// A branch cut into runs of one stability: stable runs drawn solid, unstable ones dashed, each
// unstable run reaching one point into its stable neighbours so that the curve has no hole.
struct Run {
  bool stable = true;
  std::vector<double> coord, pp_x, pp_y;  // rpm (or the parameter, SI); um
};

std::vector<Run> Split(const Branch& b, bool by_param) {
  std::vector<Run> runs;
  const size_t n = b.points.size();
  auto add = [&](Run* r, size_t i) {
    const BranchPoint& p = b.points[i];
    r->coord.push_back(by_param ? p.parameter : p.orbit.speed_rpm);
    r->pp_x.push_back(p.features.pp_x * 1e6);
    r->pp_y.push_back(p.features.pp_y * 1e6);
  };
  for (size_t i = 0; i < n;) {
    Run r;
    r.stable = b.points[i].orbit.stable;
    if (!r.stable && i > 0) add(&r, i - 1);
    size_t j = i;
    for (; j < n && b.points[j].orbit.stable == r.stable; ++j) add(&r, j);
    if (!r.stable && j < n) add(&r, j);
    runs.push_back(std::move(r));
    i = j;
  }
  return runs;
}

struct Curve {
  std::string data;   // file: coord, pp_x, pp_y
  bool stable;
  int colour;         // index into the colours: one per period
  std::string title;  // the first curve of each period names it ("period 2"); others none
};

// The plot commands of one panel (column 2: pk-pk x, 3: pk-pk y); measured: files of speed,
// pk-pk x, pk-pk y with their legend and whether a down sweep (open circles).
struct Measured {
  std::string data, label;
  bool down;
};

// Drawn in this order, later on top: the measured sweeps as small half-transparent grey
// markers (filled up, open down), so that the branches show through a dense sweep; then the
// branches, stable thick solid and unstable dashed; then the bifurcations as open black markers
// that leave the branch visible inside them.
std::string Panel(const std::vector<Curve>& curves, const std::vector<std::string>& marks,
                  const std::vector<Measured>& measured, int col) {
  std::string cmd = "plot ";
  for (const Measured& m : measured) {
    cmd += Q(m.data) + " using 1:" + std::to_string(col) + " with points pt " +
           (m.down ? "6 ps 0.5 lc rgb '#66505050'" : "7 ps 0.4 lc rgb '#A0505050'") + " title " +
           Q(m.label) + ", ";
  }
  for (size_t i = 0; i < curves.size(); ++i) {
    const Curve& c = curves[i];
    if (i) cmd += ", ";
    cmd += Q(c.data) + " using 1:" + std::to_string(col) + " with lines " +
           (c.stable ? "lw 2.5 dt 1" : "lw 2.5 dt (5,4)") + " lc rgb " + Q(kColours[c.colour % 7]) +
           (c.title.empty() ? " notitle" : " title " + Q(c.title));
  }
  static const char* const kNames[] = {"", "fold", "period doubling", "Neimark–Sacker", "grazing"};
  static const int kPoints[] = {0, 6, 4, 8, 12};  // open circle, square, triangle, diamond
  for (int k = 1; k <= 4; ++k) {
    if (marks[k].empty()) continue;
    cmd += ", " + Q(marks[k]) + " using 1:" + std::to_string(col) + " with points pt " +
           std::to_string(kPoints[k]) + " ps 1.4 lw 1.5 lc rgb '#000000' title " + Q(kNames[k]);
  }
  return cmd + "\n";
}

}  // namespace

namespace report_internal {

double MarkTolerance(const BranchSet& set, bool by_param) {
  if (!by_param) return 0.1;  // rpm: ContinuationOptions::locate_rpm's default
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (const Branch& b : set.branches)
    for (const BranchPoint& p : b.points) {
      lo = std::min(lo, p.parameter);
      hi = std::max(hi, p.parameter);
    }
  return hi > lo ? 1e-4 * (hi - lo) : 0.0;  // locate_rpm in the parameter's 1/1000 range units
}

void BranchFigure(const BranchSet& set, const std::string& param,
                  const std::vector<MeasuredPkPk>& measured, const std::string& title,
                  const std::string& file, ScriptBuilder* b) {
  const bool by_param = !param.empty();
  std::vector<Curve> curves;
  std::vector<std::vector<double>> mark_cols[5];
  for (auto& m : mark_cols) m.assign(3, {});
  // Colours by period, not by branch: a cascade has many branches, and which period a sweep
  // rides is what a user reads off.
  std::vector<int> periods;
  for (const Branch& br : set.branches) periods.push_back(br.period_revs);
  std::sort(periods.begin(), periods.end());
  periods.erase(std::unique(periods.begin(), periods.end()), periods.end());
  std::vector<bool> named(periods.size(), false);
  for (size_t bi = 0; bi < set.branches.size(); ++bi) {
    const Branch& br = set.branches[bi];
    const int colour = static_cast<int>(
        std::lower_bound(periods.begin(), periods.end(), br.period_revs) - periods.begin());
    for (const Run& r : Split(br, by_param)) {
      std::string title;
      if (!named[colour] && r.stable) {  // the legend's line is solid
        title = "period " + std::to_string(br.period_revs);
        named[colour] = true;
      }
      curves.push_back({b->Data({r.coord, r.pp_x, r.pp_y}), r.stable, colour, title});
    }
  }
  // Each point once, however many branches mark it (a doubling is on its branch and on the one
  // switched from it).
  for (const DistinctBifurcation& d : DistinctBifurcations(set, by_param, MarkTolerance(set, by_param), 0.5e-6)) {
    const int k = static_cast<int>(d.kind);
    mark_cols[k][0].push_back(d.coord);
    mark_cols[k][1].push_back(d.pp_x * 1e6);
    mark_cols[k][2].push_back(d.pp_y * 1e6);
  }
  for (Curve& c : curves) {
    if (named[c.colour]) continue;
    c.title = "period " + std::to_string(periods[c.colour]) + " (unstable)";
    named[c.colour] = true;
  }
  std::vector<std::string> marks(5);
  for (int k = 1; k <= 4; ++k) {
    if (!mark_cols[k][0].empty()) marks[k] = b->Data(mark_cols[k]);
  }
  std::vector<Measured> shown;
  for (const MeasuredPkPk& m : measured) {
    shown.push_back({b->Data({m.speed_rpm, m.pp_x_um, m.pp_y_um}), m.label, m.down});
  }
  const PlotOptions& o = b->options();
  const std::string xlabel =
      by_param ? param + ", " + std::string(ParameterUnit(param)) : "speed, rpm";
  b->Terminal(o.speed_width_px, o.speed_height_px, file);
  auto& s = b->s();
  s << "set multiplot layout 1,2";
  if (!title.empty()) s << " title " << Q(title) << " font '," << o.font_pt + 2 << "'";
  // One legend for both panels, below them, so that it hides no data.
  s << "\nset bmargin 8\nset key at screen 0.5, screen 0.015 center bottom horizontal maxrows 2"
    << " Left reverse samplen 3 width 2 font '," << o.font_pt - 1 << "'\n"
    << "set xlabel " << Q(xlabel) << "\nset ylabel 'pk-pk x, µm'\n"
    << Panel(curves, marks, shown, 2) << "unset key\nset ylabel 'pk-pk y, µm'\n"
    << Panel(curves, marks, shown, 3) << "unset multiplot\nunset bmargin\nset output\n";
}

}  // namespace report_internal

bool PlotBranches(const BranchSet& set, const std::string& param, const PlotOptions& options,
                  PlotFile* figure, std::string* error) {
  if (!options.IsValid(error)) return false;
  if (set.branches.empty()) {
    if (error) *error = "no branch to draw";
    return false;
  }
  report_internal::GnuplotJob job;
  if (!job.Start(options, error)) return false;
  const bool by_param = !param.empty();
  ScriptBuilder b(job.tmp.path(), options);
  figure->kind = PlotKind::kPkPk;
  figure->name = "branch.svg";
  figure->title = "Periodic orbits against " + (by_param ? param : std::string("speed"));
  figure->caption = "pk-pk of each branch's orbits, stable solid, unstable dashed, bifurcations marked.";
  b.s() << "set encoding utf8\n";
  report_internal::BranchFigure(set, param, {}, "", figure->name, &b);
  if (!b.failed().empty()) {
    if (error) *error = "writing gnuplot data: " + b.failed();
    return false;
  }
  std::vector<PlotFile> figures = {*figure};
  if (!report_internal::RunGnuplot(job.gnuplot, job.tmp.path(), b.s().str(), "the bifurcation diagram",
                                   &figures, error))
    return false;
  *figure = figures.front();
  return true;
}

}  // namespace rubid
