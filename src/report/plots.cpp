#include "rubid/report/plots.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <sstream>

#include "gnuplot_run.h"
#include "sweep_groups.h"
#include "rubid/model/model.h"
#include "rubid/rank/rank.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/units.h"

namespace rubid {
namespace fs = std::filesystem;

bool PlotOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = "PlotOptions." + m;
    return false;
  };
  if (gnuplot.empty()) return fail("gnuplot is empty");
  if (speed_width_px < 200 || speed_width_px > 4000) return fail("speed_width_px must be in [200, 4000]");
  if (speed_height_px < 150 || speed_height_px > 4000) return fail("speed_height_px must be in [150, 4000]");
  if (orbit_px < 150 || orbit_px > 4000) return fail("orbit_px must be in [150, 4000]");
  if (font_pt < 6 || font_pt > 40) return fail("font_pt must be in [6, 40]");
  return true;
}

namespace {

using report_internal::Num;
using report_internal::Q;
using report_internal::LawColour;
using report_internal::ScriptBuilder;
using report_internal::Group;
using report_internal::GroupSweeps;
using report_internal::GroupTitle;

std::string UmText(double metres) { return FormatSignificant(metres * 1e6, 3) + " µm"; }

// Fitted value at the measured speed: the same bin when the speeds agree, else linear
// interpolation along the fitted curve (NaN outside it).
double FitAt(const SpeedCurve& fit, std::vector<double> SpeedCurve::*channel, double rpm) {
  const auto& s = fit.speed_rpm;
  const auto& v = fit.*channel;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (std::abs(s[i] - rpm) < 1e-6) return v[i];
  for (std::size_t i = 0; i + 1 < s.size(); ++i) {
    const double a = s[i], b = s[i + 1];
    if ((rpm - a) * (rpm - b) <= 0 && a != b) return v[i] + (v[i + 1] - v[i]) * (rpm - a) / (b - a);
  }
  return std::nan("");
}

// The linear critical speed from the first law's m and k (fixed or fitted), when present.
std::optional<double> CriticalRpm(const FitSummary& r) {
  for (const LawSummary& l : r.laws) {
    const ReportedParameter* m = l.Find("m");
    const ReportedParameter* k = l.Find("k");
    Model model;
    const double mm = m ? m->value : model.m, kk = k ? k->value : model.k;
    if (mm > 0 && kk > 0) return std::sqrt(kk / mm) * 60.0 / (2.0 * kPi);
  }
  return std::nullopt;
}


// Whether a series has a point gnuplot can draw (a series of NaN alone makes it fail).
bool AnyFinite(const std::vector<double>& x, const std::vector<double>& y) {
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) return true;
  return false;
}

// A panel with nothing to draw: fixed ranges and a note, so that gnuplot has a valid plot.
std::string EmptyPlot(const std::string& note) {
  return "set xrange [0:1]\nset yrange [0:1]\nset label 9 " + Q(note) +
         " at graph 0.5, graph 0.5 center\nplot NaN notitle\nunset label 9\nset autoscale\n";
}

// One figure of two panels (x, y) against speed. residuals: measured minus fitted.
void SpeedFigure(const FitSummary& r, const Group& g, bool residuals, const std::string& out,
                 std::optional<double> critical, const PlotOptions& o, ScriptBuilder* b) {
  b->Terminal(o.speed_width_px, o.speed_height_px, out);
  auto& s = b->s();
  s << "set multiplot layout 1,2 title " << Q((residuals ? "Residuals, " : "pk-pk, ") + GroupTitle(g))
    << " font '," << o.font_pt + 2 << "'\n";
  s << "set xlabel 'speed (rpm)'\nset bmargin 8\n";
  s << "set ylabel " << Q(residuals ? "measured − fitted pk-pk (µm)" : "pk-pk (µm)") << "\n";
  if (critical) {
    s << "set arrow 1 from " << Num(*critical) << ", graph 0 to " << Num(*critical)
      << ", graph 1 nohead dt 3 lw 1 lc rgb '#777777'\n"
      << "set label 1 'linear critical' at " << Num(*critical) << ", graph 1 offset 0.5,-0.8 left"
      << " tc rgb '#777777' font '," << o.font_pt - 2 << "'\n";
  }
  if (residuals) s << "set xzeroaxis lt -1 lw 1\n";
  // Per panel: the data column (2: x, 3: y).
  for (int panel = 0; panel < 2; ++panel) {
    const int col = panel == 0 ? 2 : 3;
    s << "set title " << Q(panel == 0 ? "x (horizontal)" : "y (vertical, toward the stop)") << "\n";
    // One legend for both panels, below them, so that it hides no data.
    if (panel == 0) {
      s << "set key at screen 0.5, screen 0.015 center bottom horizontal maxrows 2 Left reverse"
        << " samplen 3 width 2 font '," << o.font_pt - 1 << "'\n";
    }
    else s << "unset key\n";
    std::vector<std::string> items;
    for (const SweepSummary* sw : g.sweeps) {
      const bool up = sw->direction == "up";
      const std::string dir = g.sweeps.size() > 1 ? std::string(" ") + (up ? "up" : "down") : "";
      const auto& m = sw->measured;
      const auto& m_col = panel == 0 ? m.pp_x_um : m.pp_y_um;
      if (!residuals && AnyFinite(m.speed_rpm, m_col)) {
        const std::string f = b->Data({m.speed_rpm, m.pp_x_um, m.pp_y_um});
        items.push_back(Q(f) + " using 1:" + std::to_string(col) + " with points pt " +
                        (up ? "7" : "6") + " ps 0.55 lc rgb '#000000' title " + Q("measured" + dir));
      }
      for (std::size_t li = 0; li < r.laws.size(); ++li) {
        const LawSummary& law = r.laws[li];
        const SpeedCurve* fit = law.CurveFor(sw->name);
        if (!fit || !AnyFinite(fit->speed_rpm, panel == 0 ? fit->pp_x_um : fit->pp_y_um)) continue;
        const std::string style = std::string(" lw 2 dt ") + (up ? "1" : "2") + " lc rgb '" +
                                  LawColour(law.law, li) + "'";
        if (residuals) {
          if (m.speed_rpm.empty()) continue;
          std::vector<double> rx, ry;
          for (std::size_t i = 0; i < m.speed_rpm.size(); ++i) {
            rx.push_back(m.pp_x_um[i] - FitAt(*fit, &SpeedCurve::pp_x_um, m.speed_rpm[i]));
            ry.push_back(m.pp_y_um[i] - FitAt(*fit, &SpeedCurve::pp_y_um, m.speed_rpm[i]));
          }
          if (!AnyFinite(m.speed_rpm, panel == 0 ? rx : ry)) continue;
          const std::string f = b->Data({m.speed_rpm, rx, ry});
          items.push_back(Q(f) + " using 1:" + std::to_string(col) + " with linespoints pt " +
                          (up ? "7" : "6") + " ps 0.45" + style + " title " + Q(law.law + dir));
        } else {
          const std::string f = b->Data({fit->speed_rpm, fit->pp_x_um, fit->pp_y_um});
          items.push_back(Q(f) + " using 1:" + std::to_string(col) + " with lines" + style +
                          " title " + Q(law.law + " fit" + dir));
        }
      }
    }
    if (items.empty()) {
      s << EmptyPlot("no finite values to plot (did the replay fail?)");
      continue;
    }
    s << "plot ";
    for (std::size_t i = 0; i < items.size(); ++i) s << (i ? ", \\\n     " : "") << items[i];
    s << "\n";
  }
  s << "unset multiplot\nset output\n";
}


// Orbits of the same sweep and bin (or, without bins, the same speed to half an rpm).
bool SameOrbit(const OrbitSamples& a, const OrbitSamples& b) {
  if (a.sweep != b.sweep) return false;
  if (a.bin >= 0 && b.bin >= 0) return a.bin == b.bin;
  return std::abs(a.speed_rpm - b.speed_rpm) < 0.5;
}

// Measured (markers) against fitted (closed lines) orbit at one speed, equal scales, with the
// stop drawn when it is near the orbit. The canvas follows the orbit's aspect (orbits under a
// rub are flat ellipses), within [0.55, 1.1] of the width.
void OrbitFigure(const FitSummary& r, const SweepSummary* sweep, const OrbitSamples& at,
                 const std::string& out, const PlotOptions& o, ScriptBuilder* b, std::string* caption) {
  std::vector<std::string> items;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  auto extent = [&](const OrbitSamples& orbit) {
    for (std::size_t i = 0; i < orbit.x_um.size(); ++i) {
      if (!std::isfinite(orbit.x_um[i]) || !std::isfinite(orbit.y_um[i])) continue;
      xmin = std::min(xmin, orbit.x_um[i]), xmax = std::max(xmax, orbit.x_um[i]);
      ymin = std::min(ymin, orbit.y_um[i]), ymax = std::max(ymax, orbit.y_um[i]);
    }
  };
  const OrbitSamples* measured = nullptr;
  if (sweep) {
    for (const OrbitSamples& m : sweep->orbits)
      if (SameOrbit(m, at)) measured = &m;
  }
  // Keyphasor marks (Bently's dots: sample 0 of each revolution) as open circles, so that the
  // phase of measured and fitted orbits can be compared.
  bool any_mark = false;
  auto marks = [&](const OrbitSamples& orbit, const std::string& colour) {
    if (orbit.revolutions <= 0) return;
    const std::size_t per = orbit.x_um.size() / orbit.revolutions;
    std::vector<double> mx, my;
    for (std::size_t i = 0; i < orbit.x_um.size(); i += per) mx.push_back(orbit.x_um[i]), my.push_back(orbit.y_um[i]);
    items.push_back(Q(b->Data({mx, my})) + " using 1:2 with points pt 6 ps 1.6 lw 1.5 lc rgb '" + colour +
                    "' " + (any_mark ? "notitle" : "title 'keyphasor mark'"));
    any_mark = true;
  };
  if (measured && !AnyFinite(measured->x_um, measured->y_um)) measured = nullptr;
  if (measured) {
    extent(*measured);
    items.push_back(Q(b->Data({measured->x_um, measured->y_um})) +
                    " using 1:2 with points pt 7 ps 0.4 lc rgb '#000000' title 'measured'");
    marks(*measured, "#000000");
  }
  for (std::size_t li = 0; li < r.laws.size(); ++li) {
    const LawSummary& law = r.laws[li];
    for (const OrbitSamples& f : law.orbits) {
      if (!SameOrbit(f, at) || !AnyFinite(f.x_um, f.y_um)) continue;
      extent(f);
      items.push_back(Q(b->Data({f.x_um, f.y_um}, true)) + " using 1:2 with lines lw 2 lc rgb '" +
                      LawColour(law.law, li) + "' title " + Q(law.law + " fit"));
      marks(f, LawColour(law.law, li));
      break;
    }
  }
  *caption = std::string(measured ? "Measured orbit (dots)" : "No measured orbit at this speed;") +
             " against the fitted orbits (lines), equal scales on x and y; open circles: the "
             "keyphasor mark of each revolution.";
  // The stop, when it is within half an orbit height of the orbit: it shows where contact is.
  std::string stop;
  const double yspan0 = ymax - ymin;
  if (sweep && sweep->clearance_m > 0 && yspan0 > 0) {
    const double d = sweep->clearance_m * 1e6;
    if (d < ymax + 0.5 * yspan0) {
      const double lo = std::min(ymin, d) - 0.08 * yspan0, hi = std::max(ymax, d) + 0.22 * yspan0;
      ymin = lo, ymax = hi;
      std::ostringstream t;
      t << "set yrange [" << Num(lo) << ":" << Num(hi) << "]\n"
        << "set arrow 1 from graph 0, first " << Num(d) << " to graph 1, first " << Num(d)
        << " nohead lw 2 dt 2 lc rgb '#555555'\n"
        << "set label 1 " << Q("stop, d = " + UmText(sweep->clearance_m)) << " at graph 0.02, first "
        << Num(d) << " offset 0,0.7 tc rgb '#555555'\n";
      stop = t.str();
      *caption += " Dashed: the stop at the clearance d = " + UmText(sweep->clearance_m) + ".";
    }
  }
  const double aspect = xmax > xmin && ymax > ymin ? (ymax - ymin) / (xmax - xmin) : 1.0;
  const double plot_w = o.orbit_px - 120.0;  // the margins, roughly
  const int height = static_cast<int>(std::clamp(plot_w * aspect + 160.0, 0.55 * o.orbit_px, 1.1 * o.orbit_px));
  b->Terminal(o.orbit_px, height, out);
  auto& s = b->s();
  s << "set size ratio -1\n";
  s << "set title " << Q(at.sweep + " at " + FormatSignificant(at.speed_rpm, 4) + " rpm") << "\n";
  s << "set xlabel 'x (µm)'\nset ylabel 'y (µm)'\n";
  s << "set key below horizontal Left reverse samplen 3 width 1 font '," << o.font_pt - 1 << "'\n";
  s << stop;
  if (items.empty()) {
    s << EmptyPlot("no finite orbit samples") << "set output\n";
    return;
  }
  s << "plot ";
  for (std::size_t i = 0; i < items.size(); ++i) s << (i ? ", \\\n     " : "") << items[i];
  s << "\nset output\n";
}

// Orbit speeds to draw: every speed a law or a sweep carries an orbit at, in sweep order.
std::vector<OrbitSamples> OrbitSpeeds(const FitSummary& r) {
  std::vector<OrbitSamples> keys;
  auto add = [&](const OrbitSamples& o) {
    for (const auto& k : keys)
      if (SameOrbit(k, o)) return;
    OrbitSamples key;  // which orbit, without its samples
    key.sweep = o.sweep;
    key.bin = o.bin;
    key.speed_rpm = o.speed_rpm;
    keys.push_back(key);
  };
  for (const SweepSummary& s : r.sweeps)
    for (const OrbitSamples& o : s.orbits) add(o);
  for (const LawSummary& l : r.laws)
    for (const OrbitSamples& o : l.orbits) add(o);
  return keys;
}

bool HasCurves(const Group& g, const FitSummary& r) {
  for (const SweepSummary* s : g.sweeps) {
    if (!s->measured.speed_rpm.empty()) return true;
    for (const LawSummary& l : r.laws)
      if (l.CurveFor(s->name)) return true;
  }
  return false;
}

std::string LawsText(const FitSummary& r) {
  std::string t;
  for (std::size_t i = 0; i < r.laws.size(); ++i) t += (i ? ", " : "") + r.laws[i].law;
  return t;
}

}  // namespace

bool MakePlots(const FitSummary& result, const PlotOptions& options, std::vector<PlotFile>* plots,
               std::string* error) {
  if (!options.IsValid(error)) return false;
  plots->clear();
  std::vector<PlotFile> figures;
  const std::vector<Group> groups = GroupSweeps(result);
  const std::vector<OrbitSamples> orbit_keys = OrbitSpeeds(result);
  bool any = !orbit_keys.empty();
  for (const Group& g : groups) any = any || HasCurves(g, result);
  if (!any) return true;  // nothing to draw; the report says so

  report_internal::GnuplotJob job;
  if (!job.Start(options, error)) return false;
  ScriptBuilder b(job.tmp.path(), options);
  b.s() << "set encoding utf8\n";
  const std::optional<double> critical = CriticalRpm(result);
  const bool both = std::any_of(groups.begin(), groups.end(), [](const Group& g) { return g.sweeps.size() > 1; });
  const std::string dashed =
      both ? " Up sweeps: filled dots, solid lines; down sweeps: open circles, dashed lines." : "";
  const std::string crit_text =
      critical ? " Dotted vertical: the linear critical speed, " + FormatSignificant(*critical, 4) + " rpm." : "";
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const Group& g = groups[gi];
    if (!HasCurves(g, result)) continue;
    const std::string id = std::to_string(gi + 1);
    PlotFile pk{PlotKind::kPkPk, "pkpk-" + id + ".svg", "pk-pk against speed, " + GroupTitle(g),
                "Measured pk-pk (markers) against the fits of " + LawsText(result) +
                    " (lines), horizontal x and vertical y." + dashed + crit_text, ""};
    SpeedFigure(result, g, false, pk.name, critical, options, &b);
    figures.push_back(pk);
    PlotFile res{PlotKind::kResiduals, "residuals-" + id + ".svg", "Residuals against speed, " + GroupTitle(g),
                 "Measured minus fitted pk-pk per speed bin, per law; zero is a perfect fit." + dashed, ""};
    SpeedFigure(result, g, true, res.name, critical, options, &b);
    figures.push_back(res);
  }
  for (std::size_t oi = 0; oi < orbit_keys.size(); ++oi) {
    const OrbitSamples& k = orbit_keys[oi];
    const SweepSummary* sweep = nullptr;
    for (const SweepSummary& s : result.sweeps)
      if (s.name == k.sweep) sweep = &s;
    PlotFile orb{PlotKind::kOrbit, "orbit-" + std::to_string(oi + 1) + ".svg",
                 "Orbit, " + k.sweep + " at " + FormatSignificant(k.speed_rpm, 4) + " rpm", "", ""};
    OrbitFigure(result, sweep, k, orb.name, options, &b, &orb.caption);
    figures.push_back(orb);
  }
  if (!b.failed().empty()) {
    if (error) *error = "writing gnuplot data: " + b.failed();
    return false;
  }
  if (!report_internal::RunGnuplot(job.gnuplot, job.tmp.path(), b.s().str(), "the report's figures", &figures, error))
    return false;
  *plots = std::move(figures);
  return true;
}

}  // namespace rubid
