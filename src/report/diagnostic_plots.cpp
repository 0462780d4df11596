#include "rubid/report/diagnostic_plots.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "gnuplot_run.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

using report_internal::Num;
using report_internal::Q;
using report_internal::ScriptBuilder;

std::string Colour(const DiagnosticSeries& s) { return s.colour.empty() ? "#000000" : s.colour; }

// The plot item of one series' column pair: markers for measured, lines for fitted.
std::string Item(ScriptBuilder* b, const DiagnosticSeries& s, const std::vector<double>& x,
                 const std::vector<double>& y, bool titled) {
  const std::string file = Q(b->Data({x, y}));
  const std::string title = titled ? " title " + Q(s.label) : " notitle";
  if (s.fitted) {
    return file + " using 1:2 with lines lw 2 dt " + (s.down ? "2" : "1") + " lc rgb '" + Colour(s) + "'" + title;
  }
  return file + " using 1:2 with points pt " + (s.down ? "6" : "7") + " ps 0.6 lc rgb '" + Colour(s) + "'" + title;
}

bool AnyFinite(const std::vector<double>& x, const std::vector<double>& y) {
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) return true;
  return false;
}

// A plot command of the items, or a panel saying there is nothing to draw.
void Plot(std::ostringstream& s, const std::vector<std::string>& items, const std::string& missing) {
  if (items.empty()) {
    s << "set xrange [0:1]\nset yrange [0:1]\nunset polar\nset label 9 " << Q(missing)
      << " at graph 0.5, graph 0.5 center\nplot NaN notitle\nunset label 9\nset autoscale\n";
    return;
  }
  s << "plot ";
  for (std::size_t i = 0; i < items.size(); ++i) s << (i ? ", \\\n     " : "") << items[i];
  s << "\n";
}

// The legend of a multi-panel figure: below the panels, in the first panel only.
void Key(std::ostringstream& s, bool first, const PlotOptions& o) {
  if (!first) {
    s << "unset key\n";
    return;
  }
  s << "set key at screen 0.5, screen 0.01 center bottom horizontal maxrows 2 Left reverse samplen 3"
    << " width 2 font '," << o.font_pt - 1 << "'\n";
}

// Phases unwrapped along each series, each series moved by whole turns to lie nearest the
// first series (measured and fitted lags then overlay instead of sitting 360 deg apart).
std::vector<std::vector<double>> AlignedPhases(const std::vector<DiagnosticSeries>& series, bool x) {
  std::vector<std::vector<double>> out;
  double reference = std::nan("");
  for (const DiagnosticSeries& s : series) {
    std::vector<double> p = x ? s.phase_1x_x_deg : s.phase_1x_y_deg;
    UnwrapPhaseDeg(&p);
    double sum = 0.0;
    int n = 0;
    for (double v : p)
      if (std::isfinite(v)) sum += v, ++n;
    if (n > 0) {
      const double mean = sum / n;
      if (std::isnan(reference)) reference = std::fmod(std::fmod(mean, 360.0) + 360.0, 360.0);
      const double shift = 360.0 * std::round((reference - mean) / 360.0);
      for (double& v : p) v += shift;
    }
    out.push_back(std::move(p));
  }
  return out;
}

void BodeFigure(const DiagnosticGroup& g, const std::string& out, PlotFormat format, ScriptBuilder* b) {
  const PlotOptions& o = b->options();
  b->Terminal(o.speed_width_px, static_cast<int>(o.speed_height_px * 1.6), out, format);
  auto& s = b->s();
  s << "set multiplot layout 2,2 margins 0.08,0.98,0.17,0.91 spacing 0.08,0.12 title "
    << Q("Bode plot, " + g.title) << " font '," << o.font_pt + 2 << "'\n";
  const auto phase_x = AlignedPhases(g.series, true), phase_y = AlignedPhases(g.series, false);
  for (int panel = 0; panel < 4; ++panel) {
    const bool x = panel % 2 == 0, amp = panel < 2;
    s << "set title " << Q(std::string(amp ? "1X amplitude, " : "1X phase lag, ") +
                          (x ? "x (horizontal)" : "y (vertical, toward the stop)")) << "\n";
    s << "set xlabel " << Q(amp ? "" : "speed (rpm)") << "\n";
    s << "set ylabel " << Q(amp ? "1X (µm pk-pk)" : "phase lag (deg)") << "\n";
    Key(s, panel == 0, o);
    std::vector<std::string> items;
    for (std::size_t i = 0; i < g.series.size(); ++i) {
      const DiagnosticSeries& d = g.series[i];
      const std::vector<double>& y = amp ? (x ? d.amp_1x_x_um : d.amp_1x_y_um) : (x ? phase_x[i] : phase_y[i]);
      if (AnyFinite(d.speed_rpm, y)) items.push_back(Item(b, d, d.speed_rpm, y, panel == 0));
    }
    Plot(s, items, "no 1X values");
  }
  s << "unset multiplot\nset output\n";
}

// A round tick step giving 2-4 steps up to v.
double NiceStep(double v) {
  if (!(v > 0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(v / 2)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (v / (m * p) <= 4) return m * p;
  return 10 * p;
}

// Polar: the 1X vector per probe, radius the amplitude, angle the phase lag from the top,
// increasing clockwise (against the rotation, +x toward +y counter-clockwise on the page).
void PolarFigure(const DiagnosticGroup& g, const std::string& out, PlotFormat format, ScriptBuilder* b) {
  const PlotOptions& o = b->options();
  b->Terminal(o.speed_width_px, o.speed_width_px / 2 + 90, out, format);
  auto& s = b->s();
  s << "set multiplot layout 1,2 margins 0.04,0.96,0.16,0.88 spacing 0.1,0 title "
    << Q("Polar plot (1X vector), " + g.title) << " font '," << o.font_pt + 2 << "'\n";
  for (int panel = 0; panel < 2; ++panel) {
    const bool x = panel == 0;
    double rmax = 0.0;
    for (const DiagnosticSeries& d : g.series)
      for (double v : x ? d.amp_1x_x_um : d.amp_1x_y_um)
        if (std::isfinite(v)) rmax = std::max(rmax, v);
    s << "unset title\nset label 30 " << Q(x ? "x probe (horizontal), 1X µm pk-pk" : "y probe (vertical), 1X µm pk-pk")
      << " at screen " << (x ? "0.27" : "0.76") << ", screen 0.9 center\n";
    s << "set polar\nset angles degrees\nset theta top clockwise\nset size square\nunset border\n"
      << "unset xtics\nunset ytics\nset rtics axis scale 0.5 format ''\n"
      << "set rtics " << Num(NiceStep(rmax)) << "\nset ttics 0,30\n"
      << "set grid polar 30 lc rgb '#d9d9d9'\nset rrange [0:" << Num(rmax > 0 ? rmax * 1.08 : 1.0) << "]\n";
    // The amplitude circles' values along the 135 deg ray (clear of the 90 deg label).
    const double step = NiceStep(rmax);
    for (int k = 1; rmax > 0 && k * step <= rmax * 1.08 && k < 10; ++k) {
      const double r = k * step, a = 135.0 * kPi / 180;
      s << "set label " << 40 + k << " " << Q(FormatSignificant(r, 3)) << " at first " << Num(r * std::sin(a))
        << ", first " << Num(r * std::cos(a)) << " center front tc rgb '#777777' font '," << o.font_pt - 3 << "'\n";
    }
    Key(s, panel == 0, o);
    std::vector<std::string> items;
    for (const DiagnosticSeries& d : g.series) {
      const auto& amp = x ? d.amp_1x_x_um : d.amp_1x_y_um;
      const auto& ph = x ? d.phase_1x_x_deg : d.phase_1x_y_deg;
      if (!AnyFinite(ph, amp)) continue;
      items.push_back(Item(b, d, ph, amp, panel == 0));
      if (d.fitted) continue;
      // A few speeds along the measured curve, to read where the rotor is.
      // Each label at least 1/6 of the radius from the others, so that they do not pile up
      // where the vector hardly moves.
      std::vector<double> lp, la, lr, px, py;
      for (std::size_t i = 0; i < d.speed_rpm.size() && i < ph.size() && i < amp.size(); ++i) {
        if (!std::isfinite(ph[i]) || !std::isfinite(amp[i])) continue;
        const double cx = amp[i] * std::sin(ph[i] * kPi / 180), cy = amp[i] * std::cos(ph[i] * kPi / 180);
        bool clear = true;
        for (std::size_t j = 0; j < px.size(); ++j) clear = clear && std::hypot(cx - px[j], cy - py[j]) > rmax / 6;
        if (!clear) continue;
        px.push_back(cx), py.push_back(cy);
        lp.push_back(ph[i]), la.push_back(amp[i]), lr.push_back(std::round(d.speed_rpm[i]));
      }
      items.push_back(Q(b->Data({lp, la, lr})) + " using 1:2:(sprintf('%.0f', $3)) with labels offset 1.8,0.6"
                      " font '," + std::to_string(o.font_pt - 3) + "' tc rgb '#555555' notitle");
    }
    Plot(s, items, "no 1X values");
    s << "unset polar\nset border\nunset label\n";
  }
  s << "unset multiplot\nset output\n";
}

struct CascadeScale {
  double rpm_lo = 1e300, rpm_hi = -1e300, amp_max = 0.0, max_order = 0.0;
  double per_um = 0.0;  // rpm of height per um pk-pk
};

CascadeScale ScaleOf(const DiagnosticGroup& g) {
  CascadeScale c;
  for (const DiagnosticSeries& d : g.series) {
    if (!d.spectrum) continue;
    for (double r : d.speed_rpm) c.rpm_lo = std::min(c.rpm_lo, r), c.rpm_hi = std::max(c.rpm_hi, r);
    for (double a : d.spectrum->amp_pp_um)
      if (std::isfinite(a)) c.amp_max = std::max(c.amp_max, a);
    for (double q : d.spectrum->order) c.max_order = std::max(c.max_order, std::abs(q));
  }
  const double span = std::max(c.rpm_hi - c.rpm_lo, 100.0);
  c.per_um = c.amp_max > 0 ? 0.18 * span / c.amp_max : 1.0;  // the tallest line: 18 % of the span
  return c;
}

// One cascade panel: per speed bin (at most ~60, evenly picked) a line of amplitude against
// signed order, its baseline at the bin's speed.
void CascadePanel(const DiagnosticSeries& d, const CascadeScale& c, bool first, ScriptBuilder* b) {
  auto& s = b->s();
  const PlotOptions& o = b->options();
  s << "set title " << Q(d.label) << "\n";
  s << "set xrange [" << Num(-c.max_order) << ":" << Num(c.max_order) << "]\n";
  s << "set yrange [" << Num(c.rpm_lo - 0.03 * (c.rpm_hi - c.rpm_lo) - 1) << ":"
    << Num(c.rpm_hi + c.per_um * c.amp_max * 1.05 + 1) << "]\n";
  s << "set xlabel 'order (X): reverse < 0 < forward'\nset ylabel 'speed (rpm)'\nset xtics 1\nunset key\n";
  int tag = 10;
  for (double q : {-1.0, -0.5, 0.5, 1.0, 2.0}) {
    s << "set arrow " << tag << " from " << Num(q) << ", graph 0 to " << Num(q)
      << ", graph 1 nohead dt 3 lc rgb '#aaaaaa'\n";
    ++tag;
  }
  if (first) {
    s << "set label 20 " << Q("height: " + FormatSignificant(c.amp_max, 3) + " µm pk-pk = " +
                              FormatSignificant(c.per_um * c.amp_max, 3) + " rpm")
      << " at graph 0.02, graph 0.97 left front font '," << o.font_pt - 2 << "'\n";
  }
  std::vector<std::string> items;
  if (d.spectrum && d.spectrum->rows() == d.speed_rpm.size() && d.spectrum->rows() > 0) {
    const FullSpectrumTable& t = *d.spectrum;
    const std::size_t K = t.order.size(), step = std::max<std::size_t>(1, (t.rows() + 59) / 60);
    std::vector<double> q, h;
    for (std::size_t r = 0; r < t.rows(); r += step) {
      for (std::size_t k = 0; k < K; ++k) {
        q.push_back(t.order[k]);
        h.push_back(d.speed_rpm[r] + c.per_um * t.At(r, k));
      }
    }
    items.push_back(Q(b->Data({q, h}, false, K)) + " using 1:2 with lines lw 1 lc rgb '" + Colour(d) + "' notitle");
  }
  Plot(s, items, "no full spectrum (a store written before it, or a CSV sweep)");
  s << "unset arrow\nunset label\nset autoscale\n";
}

void CascadeFigure(const DiagnosticGroup& g, const std::string& out, PlotFormat format, ScriptBuilder* b) {
  const PlotOptions& o = b->options();
  const std::size_t n = std::max<std::size_t>(1, g.series.size());
  const std::size_t cols = std::min<std::size_t>(2, n), rows = (n + 1) / 2;
  const int height = static_cast<int>(90 + rows * o.speed_height_px * 1.1);
  b->Terminal(o.speed_width_px, height, out, format);
  auto& s = b->s();
  // Margins in px of the canvas: the x label below each row, the panel title above it.
  s << "set multiplot layout " << rows << "," << cols << " margins 0.09,0.97," << Num(85.0 / height) << ","
    << Num(1 - 60.0 / height) << " spacing 0.09," << Num(120.0 / height) << " title "
    << Q("Full-spectrum cascade, " + g.title) << " font '," << o.font_pt + 2 << "'\n";
  const CascadeScale c = ScaleOf(g);
  if (g.series.empty()) Plot(s, {}, "no series");
  for (std::size_t i = 0; i < g.series.size(); ++i) CascadePanel(g.series[i], c, i == 0, b);
  s << "unset multiplot\nset output\n";
}

// Shaft centreline: the orbit centre's path (x-y, equal scales) and mean x, y against speed.
void CentrelineFigure(const DiagnosticGroup& g, const std::string& out, PlotFormat format, ScriptBuilder* b) {
  const PlotOptions& o = b->options();
  const int height = o.speed_height_px + 100;
  b->Terminal(static_cast<int>(o.speed_width_px * 1.2), height, out, format);
  auto& s = b->s();
  // Room below for the legend: one entry a row (the first panel's width holds one column).
  s << "set multiplot layout 1,3 margins 0.07,0.98," << Num(170.0 / height) << ",0.88 spacing 0.07,0 title "
    << Q("Shaft centreline, " + g.title) << " font '," << o.font_pt + 2 << "'\n";
  for (int panel = 0; panel < 3; ++panel) {
    std::vector<std::string> items;
    Key(s, panel == 0, o);
    if (panel == 0) {
      s << "set title 'centre path (x-y), equal scales'\nset xlabel 'mean x (µm)'\nset ylabel 'mean y (µm)'\nset size square\n";
      double xlo = 1e300, xhi = -1e300, ylo = 1e300, ymax = -1e300;
      for (const DiagnosticSeries& d : g.series) {
        if (!AnyFinite(d.mean_x_um, d.mean_y_um)) continue;
        items.push_back(Item(b, d, d.mean_x_um, d.mean_y_um, true));
        for (std::size_t i = 0; i < d.mean_x_um.size() && i < d.mean_y_um.size(); ++i) {
          if (!std::isfinite(d.mean_x_um[i]) || !std::isfinite(d.mean_y_um[i])) continue;
          xlo = std::min(xlo, d.mean_x_um[i]), xhi = std::max(xhi, d.mean_x_um[i]);
          ylo = std::min(ylo, d.mean_y_um[i]), ymax = std::max(ymax, d.mean_y_um[i]);
        }
      }
      // The stop, when it is within 50 um of the centres (the centre of a rubbing orbit sits an
      // orbit radius below it, so a far stop says nothing here).
      const double stop_um = g.clearance_m * 1e6;
      const bool stop = g.clearance_m > 0 && xhi >= xlo && stop_um < ymax + 50;
      if (stop) {
        ymax = std::max(ymax, stop_um);
        s << "set arrow 1 from graph 0, first " << Num(stop_um) << " to graph 1, first " << Num(stop_um)
          << " nohead lw 2 dt 2 lc rgb '#555555' front\nset label 1 " << Q("stop, d = " + FormatSignificant(stop_um, 3) + " µm")
          << " at graph 0.02, first " << Num(stop_um) << " offset 0,-0.8 tc rgb '#555555'\n";
      }
      if (xhi >= xlo) {  // one span on both axes of a square panel: equal scales
        const double half = 0.55 * std::max({xhi - xlo, ymax - ylo, 1.0});
        const double cx = 0.5 * (xlo + xhi), cy = 0.5 * (ylo + ymax);
        s << "set xrange [" << Num(cx - half) << ":" << Num(cx + half) << "]\nset yrange [" << Num(cy - half)
          << ":" << Num(cy + half) << "]\n";
      }
    } else {
      const bool x = panel == 1;
      s << "set title " << Q(x ? "mean x (horizontal)" : "mean y (toward the stop)") << "\n"
        << "set xlabel 'speed (rpm)'\nset ylabel " << Q(x ? "mean x (µm)" : "mean y (µm)") << "\n";
      for (const DiagnosticSeries& d : g.series) {
        const auto& m = x ? d.mean_x_um : d.mean_y_um;
        if (AnyFinite(d.speed_rpm, m)) items.push_back(Item(b, d, d.speed_rpm, m, false));
      }
    }
    Plot(s, items, "no orbit centre values");
    s << "unset arrow\nunset label\nset size nosquare\nset autoscale\n";
  }
  s << "unset multiplot\nset output\n";
}

const std::vector<double>* Column(const ReducedTable& t, const char* name) {
  const ReducedColumn* c = t.Find(name);
  return c ? &c->values : nullptr;
}

// pngcairo is an optional part of gnuplot (Debian's gnuplot-nox has it; a build without cairo
// does not): asked before drawing, so that the error says what is missing.
bool HasPngTerminal(const std::string& gnuplot, std::string* error) {
  report_internal::TempDir tmp;
  std::string why;
  if (!tmp.path().empty() &&
      report_internal::RunProgram(gnuplot, {"-e", "set terminal pngcairo"}, tmp.path() + "/log", &why) == 0)
    return true;
  if (error)
    *error = "PNG output: " + gnuplot + " has no pngcairo terminal (install gnuplot-nox, or draw SVG)" +
             (why.empty() ? "" : ": " + why);
  return false;
}

}  // namespace

std::string_view DiagnosticKindName(DiagnosticKind k) {
  switch (k) {
    case DiagnosticKind::kBode: return "bode";
    case DiagnosticKind::kPolar: return "polar";
    case DiagnosticKind::kCascade: return "cascade";
    case DiagnosticKind::kCentreline: return "centreline";
  }
  return "?";
}

bool ParseDiagnosticKind(std::string_view text, DiagnosticKind* k) {
  for (DiagnosticKind c : kAllDiagnosticKinds) {
    if (text == DiagnosticKindName(c)) {
      *k = c;
      return true;
    }
  }
  return false;
}

DiagnosticSeries SeriesFromSweep(const Sweep& sweep, bool fitted) {
  DiagnosticSeries d;
  d.label = sweep.info.name + " (" + std::string(DirectionName(sweep.info.direction)) + ")";
  d.fitted = fitted;
  d.down = sweep.info.direction == SweepDirection::kDown;
  const ReducedTable& t = sweep.reduced;
  auto take = [&](const char* name, std::vector<double>* v) {
    if (const std::vector<double>* c = Column(t, name)) *v = *c;
  };
  take("speed_rpm", &d.speed_rpm);
  take("amp_1x_x_um", &d.amp_1x_x_um);
  take("amp_1x_y_um", &d.amp_1x_y_um);
  take("phase_1x_x_deg", &d.phase_1x_x_deg);
  take("phase_1x_y_deg", &d.phase_1x_y_deg);
  take("mean_x_um", &d.mean_x_um);
  take("mean_y_um", &d.mean_y_um);
  if (sweep.full_spectrum && sweep.full_spectrum->rows() == d.speed_rpm.size()) d.spectrum = sweep.full_spectrum;
  return d;
}

namespace {

DiagnosticSeries SeriesFromCurves(const FitH5Curves& c, const std::string& label, bool fitted, bool down) {
  DiagnosticSeries d;
  d.label = label;
  d.fitted = fitted;
  d.down = down;
  d.speed_rpm = c.speed_rpm;
  d.amp_1x_x_um = c.amp_1x_x_um;
  d.amp_1x_y_um = c.amp_1x_y_um;
  d.phase_1x_x_deg = c.phase_1x_x_deg;
  d.phase_1x_y_deg = c.phase_1x_y_deg;
  d.mean_x_um = c.mean_x_um;
  d.mean_y_um = c.mean_y_um;
  if (!c.spectrum_order.empty()) {
    FullSpectrumTable t;
    t.order = c.spectrum_order;
    t.amp_pp_um = c.spectrum_amp_pp_um;
    d.spectrum = std::move(t);
  }
  return d;
}

}  // namespace

std::vector<DiagnosticGroup> DiagnosticGroupsFromFit(const FitSummary& result, const std::string& best_law,
                                                     const std::vector<FitH5Sweep>& curves) {
  std::vector<DiagnosticGroup> groups;
  std::vector<std::string> files;  // per group: the store it came from
  // The law's place in the file, for its colour (as the pk-pk figures colour it).
  const std::size_t law_index = static_cast<std::size_t>(
      std::find_if(result.laws.begin(), result.laws.end(), [&](const LawSummary& l) { return l.law == best_law; }) -
      result.laws.begin());
  for (const SweepSummary& s : result.sweeps) {
    const auto c = std::find_if(curves.begin(), curves.end(), [&](const FitH5Sweep& f) { return f.name == s.name; });
    if (c == curves.end()) continue;
    std::size_t gi = 0;
    while (gi < groups.size() && !(files[gi] == s.file && std::abs(groups[gi].clearance_m - s.clearance_m) < 1e-9)) ++gi;
    if (gi == groups.size()) {
      DiagnosticGroup g;
      g.id = std::to_string(groups.size() + 1);
      g.clearance_m = s.clearance_m;
      g.title = "clearance " + FormatSignificant(s.clearance_m * 1e6, 3) + " µm";
      groups.push_back(g);
      files.push_back(s.file);
    }
    DiagnosticGroup& g = groups[gi];
    g.title += std::string(g.series.empty() ? ": " : ", ") + s.name;
    const bool down = s.direction == "down";
    const std::string dir = " (" + s.direction + (s.heldout ? ", held out" : "") + ")";
    g.series.push_back(SeriesFromCurves(c->measured, s.name + " measured" + dir, false, down));
    for (const auto& [law, fc] : c->fitted) {
      if (law != best_law) continue;
      DiagnosticSeries d = SeriesFromCurves(fc, law + " fit" + dir, true, down);
      d.colour = report_internal::LawColour(law, law_index);
      g.series.push_back(std::move(d));
    }
  }
  // Series order: each sweep's measured, then its fit, so the cascade has them side by side.
  return groups;
}

bool MakeDiagnosticPlots(const std::vector<DiagnosticGroup>& groups,
                         const std::vector<DiagnosticKind>& kinds, const PlotOptions& options,
                         PlotFormat format, std::vector<PlotFile>* plots, std::string* error) {
  if (!options.IsValid(error)) return false;
  plots->clear();
  if (groups.empty() || kinds.empty()) return true;
  report_internal::GnuplotJob job;
  if (!job.Start(options, error)) return false;
  if (format == PlotFormat::kPng && !HasPngTerminal(job.gnuplot, error)) return false;
  ScriptBuilder b(job.tmp.path(), options);
  b.s() << "set encoding utf8\n";
  const std::string ext = format == PlotFormat::kPng ? ".png" : ".svg";
  std::vector<PlotFile> figures;
  for (const DiagnosticGroup& g : groups) {
    for (DiagnosticKind k : kinds) {
      PlotFile f;
      f.name = std::string(DiagnosticKindName(k)) + "-" + g.id + ext;
      switch (k) {
        case DiagnosticKind::kBode:
          f.kind = PlotKind::kBode;
          f.title = "Bode plot, " + g.title;
          f.caption = "1X amplitude (µm pk-pk) and phase lag (deg) against speed, x and y probes. "
                      "Phase lag φ: the probe's 1X peak comes φ of rotation after the keyphasor mark "
                      "(x = A cos(θ − φ)), unwrapped along each sweep.";
          BodeFigure(g, f.name, format, &b);
          break;
        case DiagnosticKind::kPolar:
          f.kind = PlotKind::kPolar;
          f.title = "Polar plot, " + g.title;
          f.caption = "1X vector per probe: radius the amplitude (µm pk-pk), angle the phase lag (deg) "
                      "from the top, increasing clockwise, against the rotation (which runs from +x "
                      "toward +y); grey numbers: speed (rpm) along the measured curve.";
          PolarFigure(g, f.name, format, &b);
          break;
        case DiagnosticKind::kCascade:
          f.kind = PlotKind::kCascade;
          f.title = "Full-spectrum cascade, " + g.title;
          f.caption = "Full spectrum of z = x + i y per speed bin (rectangular window over the bin's "
                      "last whole multiple of 6 revolutions; orders in 1/6X steps), one line per bin at "
                      "its speed, its height the amplitude (µm pk-pk, the diameter of the circular "
                      "component); reverse orders left, forward right. Rub: reverse 1/2X, 2X and "
                      "reverse 1X growing where the rotor touches.";
          CascadeFigure(g, f.name, format, &b);
          break;
        case DiagnosticKind::kCentreline:
          f.kind = PlotKind::kCentreline;
          f.title = "Shaft centreline, " + g.title;
          f.caption = "Orbit centre (mean position, µm) of each speed bin: its x-y path (equal scales; "
                      "dashed: the stop, when near) and mean x, mean y against speed. A rub pushes the "
                      "centre away from the stop.";
          CentrelineFigure(g, f.name, format, &b);
          break;
      }
      figures.push_back(std::move(f));
    }
  }
  if (!b.failed().empty()) {
    if (error) *error = "writing gnuplot data: " + b.failed();
    return false;
  }
  if (!report_internal::RunGnuplot(job.gnuplot, job.tmp.path(), b.s().str(), "the diagnostic plots", &figures, error))
    return false;
  *plots = std::move(figures);
  return true;
}

}  // namespace rubid
