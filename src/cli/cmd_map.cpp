// rubid map: a speed x parameter grid of motion types (no contact, period n, quasi-periodic,
// chaotic) from stepped sweeps up from rest and down from the top, as CSV, HDF5 or a colour map.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "cli_common.h"
#include "commands.h"
#include "rubid/bifurcation/motion_map.h"
#include "rubid/bifurcation/motion_map_store.h"
#include "rubid/report/motion_map_plot.h"
#include "rubid/report/user_units.h"
#include "rubid/util/units.h"

namespace rubid::cli {
namespace {

struct MapArgs {
  std::string law = "piecewise";
  std::vector<std::string> sets;
  double from = 1200, to = 2000, step = 10;
  std::string param = "d", param_from = "0.05mm", param_to = "0.5mm";
  std::string sweep = "speed", sweep_from, sweep_to, sweep_step;  // a swept parameter instead of speed
  double speed = 1600;   // rpm, the fixed speed of a swept parameter
  bool speed_axis_given = false;  // --from, --to or --step on the command line
  int param_count = 20;
  int settle = 150, measure = 48, spr = 128;
  int lle_revs = 200;
  double chaotic = 0.02, quasi = 0.02;
  double rtol = 1e-9;
  int threads = 2;
  std::string gnuplot = "gnuplot";
  std::string out;
};

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// The parameter column as the user reads it: d_um, Kc_xk (multiples of k), mu_1.
std::string ColumnName(const std::string& name, const UserUnit& u) {
  std::string label = u.label == "µm" ? "um" : u.label == "× k" ? "xk" : u.label == "-" ? "1" : u.label;
  for (char& ch : label) {
    if (ch == '/' || ch == '.' || ch == '^' || ch == ' ') ch = '_';
  }
  return name + "_" + label;
}

// A CSV field: quoted when it holds a comma or a quote (messages do).
std::string Field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

void WriteCsv(std::ostream& os, const MotionMap& map, const UserUnit& swept_unit, const UserUnit& unit) {
  os << "speed_rpm," << (map.SweptIsSpeed() ? "" : ColumnName(map.swept, swept_unit) + ",")
     << ColumnName(map.parameter, unit)
     << ",direction,motion,period_revs,pp_x_um,pp_y_um,lle_per_rev,message\n";
  os.precision(10);
  for (size_t v = 0; v < map.values.size(); ++v) {
    for (const bool up : {true, false}) {
      for (size_t s = 0; s < map.swept_values.size(); ++s) {
        const MotionCell& c = up ? map.Up(v, s) : map.Down(v, s);
        os << c.speed_rpm << ',';
        if (!map.SweptIsSpeed()) os << map.swept_values[s] * swept_unit.per_si << ',';
        os << map.values[v] * unit.per_si << ',' << (up ? "up" : "down")
           << ',' << MotionName(c.motion, c.period) << ',' << c.period << ',' << c.pp_x * 1e6 << ','
           << c.pp_y * 1e6 << ',' << c.lle_per_rev << ',' << Field(c.message) << '\n';
      }
    }
  }
}

// Every setting is checked before any simulation starts, each with its own message.
MotionMapOptions MakeOptions(const MapArgs& a, const Model& model) {
  auto refuse = [](const std::string& why) { throw std::invalid_argument(why); };
  MotionMapOptions o;
  o.from_rpm = std::min(a.from, a.to);
  o.to_rpm = std::max(a.from, a.to);
  o.step_rpm = a.step;
  if (!(std::isfinite(a.from) && a.from > 0)) refuse("--from " + Num(a.from) + ": must be a finite speed > 0 rpm");
  if (!(std::isfinite(a.to) && a.to > 0)) refuse("--to " + Num(a.to) + ": must be a finite speed > 0 rpm");
  if (!(std::isfinite(a.step) && a.step > 0)) refuse("--step " + Num(a.step) + ": must be > 0 rpm");
  Model probe = model;  // FindParameter wants a model it may point into
  if (FindParameter(probe, a.param) == nullptr)
    refuse("--param " + a.param + ": not a model parameter (m, c, k, e, beta, db, d, Rs, Kc, mu, nu, Kh, hc_alpha, Cc, W, W_angle)");
  if (!LawHasParameter(model.law, a.param))
    refuse("--param " + a.param + ": the " + std::string(LawName(model.law)) + " law has no such parameter");
  for (const auto& s : a.sets) {
    if (s.substr(0, s.find('=')) == a.param)
      refuse("--param " + a.param + ": also fixed by --set '" + s + "' (map it or set it, not both)");
  }
  o.parameter = a.param;
  std::string why;
  if (a.sweep != "speed") {
    if (FindParameter(probe, a.sweep) == nullptr)
      refuse("--sweep " + a.sweep + ": neither speed nor a model parameter");
    if (!LawHasParameter(model.law, a.sweep))
      refuse("--sweep " + a.sweep + ": the " + std::string(LawName(model.law)) + " law has no such parameter");
    if (a.sweep == a.param) refuse("--sweep " + a.sweep + ": the same as --param (two different axes)");
    for (const auto& s : a.sets) {
      if (s.substr(0, s.find('=')) == a.sweep)
        refuse("--sweep " + a.sweep + ": also fixed by --set '" + s + "' (sweep it or set it, not both)");
    }
    if (a.speed_axis_given) refuse("--from/--to/--step: the speed is fixed (--speed) when --sweep is a parameter");
    if (!(std::isfinite(a.speed) && a.speed > 0)) refuse("--speed " + Num(a.speed) + ": must be a finite speed > 0 rpm");
    o.swept = a.sweep;
    o.fixed_rpm = a.speed;
    const std::pair<const std::string*, double*> fields[] = {
        {&a.sweep_from, &o.swept_from}, {&a.sweep_to, &o.swept_to}, {&a.sweep_step, &o.swept_step}};
    const char* names[] = {"--sweep-from", "--sweep-to", "--sweep-step"};
    for (int i = 0; i < 3; ++i) {
      if (fields[i].first->empty()) refuse(std::string(names[i]) + ": needed with --sweep " + a.sweep);
      if (!ParseParameterValue(a.sweep, *fields[i].first, model.k, fields[i].second, &why))
        refuse(std::string(names[i]) + ": " + why);
    }
    if (o.swept_from > o.swept_to) std::swap(o.swept_from, o.swept_to);
    if (!(o.swept_step > 0)) refuse("--sweep-step " + a.sweep_step + ": must be > 0");
  }
  if (!ParseParameterValue(a.param, a.param_from, model.k, &o.param_from, &why)) refuse("--param-from: " + why);
  if (!ParseParameterValue(a.param, a.param_to, model.k, &o.param_to, &why)) refuse("--param-to: " + why);
  if (a.param_count < 1 || a.param_count > 10000) refuse("--param-count " + std::to_string(a.param_count) + ": must be in [1, 10000]");
  o.param_count = a.param_count;
  if (a.settle < 0) refuse("--settle-revs " + std::to_string(a.settle) + ": must be >= 0");
  if (a.measure < 1) refuse("--measure-revs " + std::to_string(a.measure) + ": must be >= 1");
  if (a.spr < 8 || a.spr > 4096) refuse("--samples-per-rev " + std::to_string(a.spr) + ": must be in [8, 4096]");
  if (a.lle_revs < 21) refuse("--lle-revs " + std::to_string(a.lle_revs) + ": must be >= 21 (20 align the tangent vector)");
  if (!(a.chaotic > 0)) refuse("--chaotic-lle " + Num(a.chaotic) + ": must be > 0 per revolution");
  if (!(a.quasi > 0 && a.quasi <= a.chaotic)) refuse("--quasi-lle " + Num(a.quasi) + ": must be > 0 and <= --chaotic-lle");
  if (a.threads < 1) refuse("--threads " + std::to_string(a.threads) + ": must be >= 1");
  o.sweep.settle_revs = a.settle;
  o.sweep.measure_revs = a.measure;
  o.sweep.samples_per_rev = a.spr;
  o.sweep.integrator.rtol = a.rtol;
  o.lle_revs = a.lle_revs;
  o.chaotic_lle_per_rev = a.chaotic;
  o.quasi_lle_per_rev = a.quasi;
  o.threads = a.threads;
  const double rows = a.sweep == "speed" ? std::floor((o.to_rpm - o.from_rpm) / a.step + 1e-9) + 1
                                          : std::floor((o.swept_to - o.swept_from) / o.swept_step + 1e-9) + 1;
  const double revs = 2.0 * a.param_count * rows * (a.settle + a.measure);
  if (revs > 1e8) refuse("this map would simulate " + Num(revs) + " revolutions (more than 1e8): fewer speeds or values");
  if (!o.IsValid(&why)) refuse(why);
  return o;
}

}  // namespace

void RegisterMap(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "map", "Map the motion over speed x one parameter: each cell no contact, period n, "
             "quasi-periodic or chaotic, with pk-pk, from stepped sweeps up from rest and down "
             "from the top (coexisting attractors show as up/down differences)");
  auto a = std::make_shared<MapArgs>();
  cmd->add_option("--law", a->law, "Contact law: piecewise, rebound, hunt-crossley, kelvin-voigt")->capture_default_str();
  cmd->add_option("--set", a->sets, "Model parameter NAME=VALUE with units (e=60um, Kc=2000k)")->take_all();
  auto given = [a](const std::string&) { a->speed_axis_given = true; };
  cmd->add_option("--from", a->from, "Lowest speed, rpm")->capture_default_str()->each(given);
  cmd->add_option("--to", a->to, "Highest speed, rpm")->capture_default_str()->each(given);
  cmd->add_option("--step", a->step, "Speed step, rpm")->capture_default_str()->each(given);
  cmd->add_option("--sweep", a->sweep,
                  "The stepped axis: speed, or a parameter (a map of two parameters at --speed)")->capture_default_str();
  cmd->add_option("--sweep-from", a->sweep_from, "Swept parameter: first value, with units");
  cmd->add_option("--sweep-to", a->sweep_to, "Swept parameter: last value, with units");
  cmd->add_option("--sweep-step", a->sweep_step, "Swept parameter: step, with units");
  cmd->add_option("--speed", a->speed, "Swept parameter: the speed of every hold, rpm")->capture_default_str();
  cmd->add_option("--param", a->param, "Parameter of the other axis (d, Kc, e, mu, nu, db, ...)")->capture_default_str();
  cmd->add_option("--param-from", a->param_from, "Its first value, with units")->capture_default_str();
  cmd->add_option("--param-to", a->param_to, "Its last value, with units")->capture_default_str();
  cmd->add_option("--param-count", a->param_count, "Values, evenly spaced, ends included")->capture_default_str();
  cmd->add_option("--settle-revs", a->settle, "Revolutions before measuring at each speed")->capture_default_str();
  cmd->add_option("--measure-revs", a->measure, "Measured revolutions (section and pk-pk) per speed")->capture_default_str();
  cmd->add_option("--samples-per-rev", a->spr, "Shaft-synchronous samples per revolution")->capture_default_str();
  cmd->add_option("--lle-revs", a->lle_revs, "Revolutions of the Lyapunov exponent of a non-periodic cell")->capture_default_str();
  cmd->add_option("--chaotic-lle", a->chaotic, "Exponent above this (per revolution): chaotic")->capture_default_str();
  cmd->add_option("--quasi-lle", a->quasi, "|exponent| within this: quasi-periodic")->capture_default_str();
  cmd->add_option("--rtol", a->rtol, "Integrator relative tolerance")->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads over the parameter values")->capture_default_str();
  cmd->add_option("--gnuplot", a->gnuplot, "gnuplot program (draws -o FILE.svg/.png)")->capture_default_str();
  cmd->add_option("-o,--output", a->out,
                  "Output: CSV (speed_rpm,[<sweep>_<unit>,]<param>_<unit>,direction,motion,period_revs,"
                  "pp_x_um,pp_y_um,lle_per_rev,message), .h5 (2-D datasets), or .svg/.png (colour map)")->required();
  cmd->callback([a]() {
    const Model model = ModelFromArgs(a->law, a->sets);
    const MotionMapOptions o = MakeOptions(*a, model);
    const bool h5 = EndsWith(a->out, ".h5"), svg = EndsWith(a->out, ".svg"), png = EndsWith(a->out, ".png");
    PlotOptions plot;
    plot.gnuplot = a->gnuplot;
    if (svg || png) {
      std::string path, why;
      if (!FindGnuplot(a->gnuplot, &path, &why)) throw std::runtime_error(why);
    }
    PrepareOutput(a->out);
    const auto t0 = std::chrono::steady_clock::now();
    MotionMap map;
    std::string why;
    if (!ComputeMotionMap(model, o, &map, &why)) throw std::invalid_argument(why);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    size_t failed = 0;
    std::string first;
    for (const auto* cells : {&map.up, &map.down}) {
      for (const MotionCell& c : *cells) {
        if (c.motion != MotionType::kFailed) continue;
        if (failed++ == 0) first = c.message;
      }
    }
    std::cerr << "rubid map: " << map.values.size() << " x " << map.swept_values.size() << " cells, both directions, in "
              << s << " s\n";
    if (failed) std::cerr << "rubid map: " << failed << " failed cells; the first: " << first << "\n";
    const UserUnit unit = UserUnitFor(a->param, model.k, ParameterUnit(a->param));
    const UserUnit swept_unit = map.SweptIsSpeed() ? UserUnit{1.0, "", "rpm"}
                                                   : UserUnitFor(a->sweep, model.k, ParameterUnit(a->sweep));
    if (h5) {
      if (!WriteMotionMapH5(a->out, map, model, &why)) throw std::runtime_error(why);
    } else if (svg || png) {
      PlotFile fig;
      const std::string title = "Motion map, " + std::string(LawName(model.law)) + " law" +
                                (map.SweptIsSpeed() ? "" : ", " + Num(map.fixed_rpm) + " rpm");
      if (!DrawMotionMap(map, swept_unit, unit, title, plot, png ? PlotFormat::kPng : PlotFormat::kSvg, &fig, &why))
        throw std::runtime_error(why);
      AtomicWrite(a->out, [&](std::ostream& os) { os << fig.svg; });
    } else {
      AtomicWrite(a->out, [&](std::ostream& os) { WriteCsv(os, map, swept_unit, unit); });
    }
    std::cerr << "rubid map: -> " << a->out << "\n";
  });
}

}  // namespace rubid::cli
