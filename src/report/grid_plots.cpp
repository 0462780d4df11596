#include "rubid/report/grid_plots.h"

#include <algorithm>
#include <cmath>

#include "gnuplot_run.h"

namespace rubid {
namespace {

using report_internal::Num;
using report_internal::Q;
using report_internal::ScriptBuilder;

// Okabe-Ito colours for classes (as the motion map's), grey for a cell without a value.
const char* const kClassColours[8] = {"#0072b2", "#56b4e9", "#e69f00", "#d55e00",
                                      "#009e73", "#cc79a7", "#f0e442", "#000000"};
const char* const kNoValue = "#bdbdbd";

// The edges of each cell: half-way to its neighbours (geometric half-way on a log axis), the
// outer ones as far out as the inner ones, or a tenth of the value for a single cell.
void Edges(const std::vector<double>& v, bool log, std::vector<double>* lo, std::vector<double>* hi) {
  const size_t n = v.size();
  auto mid = [log](double a, double b) { return log ? std::sqrt(a * b) : 0.5 * (a + b); };
  lo->assign(n, 0.0);
  hi->assign(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    if (n == 1) {
      const double h = std::max(std::abs(v[0]) * 0.1, 1e-12);
      (*lo)[0] = log ? v[0] / 1.1 : v[0] - h;
      (*hi)[0] = log ? v[0] * 1.1 : v[0] + h;
      continue;
    }
    (*lo)[i] = i > 0 ? mid(v[i - 1], v[i]) : (log ? v[0] * v[0] / mid(v[0], v[1]) : 2 * v[0] - mid(v[0], v[1]));
    (*hi)[i] = i + 1 < n ? mid(v[i], v[i + 1])
                         : (log ? v[n - 1] * v[n - 1] / mid(v[n - 2], v[n - 1]) : 2 * v[n - 1] - mid(v[n - 2], v[n - 1]));
  }
}

// Three significant digits without an exponent for the magnitudes of a map (up to 10^6).
std::string Label(double v) {
  char buf[32];
  if (std::abs(v) >= 1000 && std::abs(v) < 1e6) std::snprintf(buf, sizeof buf, "%.0f", v);
  else std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

void Palette(const ColourMapFigure& m, std::ostringstream& s) {
  if (m.categories.empty()) {
    // A perceptually ordered palette (viridis' end points and middle), light for high values.
    s << "set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', 1 '#fde725')\n";
    double lo = INFINITY, hi = -INFINITY;
    for (double v : m.values) {
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
    if (std::isfinite(lo)) s << "set cbrange [" << Num(lo) << ":" << Num(hi > lo ? hi : lo + 1) << "]\n";
    s << "set cblabel " << Q(m.value_label) << "\n";
    return;
  }
  const int n = static_cast<int>(m.categories.size());
  s << "set palette defined (";
  for (int k = 0; k < n; ++k) {
    const char* c = kClassColours[k % 8];
    s << (k ? ", " : "") << k - 0.5 << " " << Q(c) << ", " << k + 0.5 << " " << Q(c);
  }
  s << ")\nset cbrange [-0.5:" << n - 0.5 << "]\nset cbtics (";
  for (int k = 0; k < n; ++k) s << (k ? ", " : "") << Q(m.categories[k]) << " " << k;
  s << ")\nset cbtics scale 0\nset rmargin 20\n";  // room for the class names
}

bool ColourMap(const ColourMapFigure& m, ScriptBuilder* b, std::string* error) {
  if (m.x.empty() || m.y.empty() || m.values.size() != m.x.size() * m.y.size()) {
    if (error) *error = m.name + ": the colour map needs x.size() * y.size() values";
    return false;
  }
  std::vector<double> xl, xh, yl, yh;
  Edges(m.x, m.log_x, &xl, &xh);
  Edges(m.y, m.log_y, &yl, &yh);
  std::vector<std::vector<double>> cells(7), empty(6);
  std::vector<std::string> texts;
  for (size_t iy = 0; iy < m.y.size(); ++iy) {
    for (size_t ix = 0; ix < m.x.size(); ++ix) {
      const double v = m.values[iy * m.x.size() + ix];
      auto& c = std::isfinite(v) ? cells : empty;
      const double row[6] = {m.x[ix], m.y[iy], xl[ix], xh[ix], yl[iy], yh[iy]};
      for (int k = 0; k < 6; ++k) c[k].push_back(row[k]);
      if (std::isfinite(v)) cells[6].push_back(v), texts.push_back(Label(v));
    }
  }
  const int w = 720 + 160 * !m.categories.empty(), h = 560;
  b->Terminal(w, h, m.name);
  auto& s = b->s();
  s << "unset grid\nset title " << Q(m.title) << "\n"
    << "set xlabel " << Q(m.x_label) << "\nset ylabel " << Q(m.y_label) << "\n"
    << "set xrange [" << Num(xl.front()) << ":" << Num(xh.back()) << "]\n"
    << "set yrange [" << Num(yl.front()) << ":" << Num(yh.back()) << "]\n";
  if (m.log_x) s << "set logscale x\n";
  if (m.log_y) s << "set logscale y\n";
  // A tic at every grid value on small grids; gnuplot's own tics where they would overlap.
  auto tics = [&s](const char* axis, const std::vector<double>& v) {
    if (v.size() > 12) return;
    s << "set " << axis << "tics (";
    for (size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << Q(Label(v[i])) << " " << Num(v[i]);
    s << ")\nunset m" << axis << "tics\n";
  };
  tics("x", m.x);
  tics("y", m.y);
  Palette(m, s);
  std::vector<std::string> plots;
  if (!cells[0].empty()) {
    const std::string d = b->Data(cells);
    plots.push_back(Q(d) + " using 1:2:3:4:5:6:7 with boxxyerror fs solid 1.0 noborder lc palette notitle");
    const bool small = m.x.size() * m.y.size() <= 144 && m.x.size() <= 12;
    if (m.labels && small && m.categories.empty()) {
      // White on the dark lower half of the palette, black on the light upper half.
      const double lo = *std::min_element(cells[6].begin(), cells[6].end());
      const double hi = *std::max_element(cells[6].begin(), cells[6].end());
      for (int dark = 0; dark < 2; ++dark) {
        std::ostringstream set;
        for (size_t i = 0; i < cells[6].size(); ++i) {
          const bool is_dark = hi > lo && (cells[6][i] - lo) / (hi - lo) < 0.5;
          if (is_dark != (dark == 1)) continue;
          set << "set label " << Q(texts[i]) << " at " << Num(cells[0][i]) << "," << Num(cells[1][i])
              << " center front tc rgb " << Q(dark ? "#ffffff" : "#000000") << "\n";
        }
        s << set.str();
      }
    }
  }
  if (!empty[0].empty()) {
    plots.push_back(Q(b->Data(empty)) + " using 1:2:3:4:5:6 with boxxyerror fs solid 1.0 noborder lc rgb " +
                    Q(kNoValue) + " title 'no value (failed)'");
  }
  s << "set key outside bottom center horizontal\nplot ";
  for (size_t i = 0; i < plots.size(); ++i) s << (i ? ", \\\n     " : "") << plots[i];
  s << "\nunset output\n";
  return true;
}

bool Scatter(const ScatterFigure& f, ScriptBuilder* b, std::string* error) {
  if (f.x.size() != f.y.size() || f.group.size() != f.x.size()) {
    if (error) *error = f.name + ": the scatter needs as many y and groups as x";
    return false;
  }
  b->Terminal(640, 560, f.name);
  auto& s = b->s();
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < f.x.size(); ++i) {
    for (double v : {f.x[i], f.y[i]}) {
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
  }
  if (!std::isfinite(lo)) lo = 0, hi = 1;
  const bool log = f.log && lo > 0;
  const double pad = hi > lo ? 0.05 * (hi - lo) : std::max(std::abs(lo) * 0.1, 1.0);
  const double x0 = log ? lo / 1.2 : lo - pad, x1 = log ? hi * 1.2 : hi + pad;
  s << "set title " << Q(f.title) << "\nset xlabel " << Q(f.x_label) << "\nset ylabel " << Q(f.y_label) << "\n"
    << "set xrange [" << Num(x0) << ":" << Num(x1) << "]\nset yrange [" << Num(x0) << ":" << Num(x1) << "]\n"
    << (log ? "set logscale xy\n" : "") << "set size ratio -1\nset key outside bottom center horizontal\n";
  std::vector<std::string> plots;
  if (f.diagonal) plots.push_back("x with lines lc rgb '#999999' dt 2 title 'estimate = truth'");
  const char* colours[4] = {"#0072b2", "#d55e00", "#999999", "#009e73"};
  const char* points[4] = {"7", "5", "6", "9"};
  for (size_t g = 0; g < f.group_names.size(); ++g) {
    std::vector<std::vector<double>> cols(2);
    for (size_t i = 0; i < f.x.size(); ++i) {
      if (f.group[i] != static_cast<int>(g) || !std::isfinite(f.x[i]) || !std::isfinite(f.y[i])) continue;
      cols[0].push_back(f.x[i]);
      cols[1].push_back(f.y[i]);
    }
    if (cols[0].empty()) continue;
    plots.push_back(Q(b->Data(cols)) + " using 1:2 with points pt " + points[g % 4] + " ps 1.1 lc rgb " +
                    Q(colours[g % 4]) + " title " + Q(f.group_names[g] + " (" + std::to_string(cols[0].size()) + ")"));
  }
  s << "plot ";
  for (size_t i = 0; i < plots.size(); ++i) s << (i ? ", \\\n     " : "") << plots[i];
  s << "\nunset output\n";
  return true;
}

}  // namespace

bool DrawGridFigures(const std::vector<ColourMapFigure>& maps,
                     const std::vector<ScatterFigure>& scatters, const PlotOptions& options,
                     std::vector<PlotFile>* figures, std::string* error) {
  figures->clear();
  if (maps.empty() && scatters.empty()) return true;
  if (!options.IsValid(error)) return false;
  report_internal::GnuplotJob job;
  if (!job.Start(options, error)) return false;
  ScriptBuilder b(job.tmp.path(), options);
  b.s() << "set encoding utf8\n";
  std::vector<PlotFile> out;
  for (const ColourMapFigure& m : maps) {
    if (!ColourMap(m, &b, error)) return false;
    out.push_back({PlotKind::kColourMap, m.name, m.title, m.caption, ""});
  }
  for (const ScatterFigure& f : scatters) {
    if (!Scatter(f, &b, error)) return false;
    out.push_back({PlotKind::kScatter, f.name, f.title, f.caption, ""});
  }
  if (!b.failed().empty()) {
    if (error) *error = "writing gnuplot data: " + b.failed();
    return false;
  }
  if (!report_internal::RunGnuplot(job.gnuplot, job.tmp.path(), b.s().str(), "the study's figures", &out, error))
    return false;
  *figures = std::move(out);
  return true;
}

}  // namespace rubid
