// rubid branch: the periodic orbits over a speed range by continuation, with their stability
// and bifurcations, one row per point.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <tuple>

#include "cli_common.h"
#include "commands.h"
#include "rubid/bifurcation/branch_output.h"
#include "rubid/bifurcation/continuation.h"
#include "rubid/report/branch_plot.h"

namespace rubid::cli {
namespace {

struct BranchArgs {
  std::string law = "piecewise";
  std::vector<std::string> sets;
  double from = 1200, to = 2000;
  double sweep_step = 10;
  int settle = 300, sweep_settle = 100, spr = 128;
  double max_step = 25;
  double rtol = 1e-10;
  std::string switch_pd = "on";      // branch switching at period doublings
  int max_branches = 12;
  std::string seed_linear = "on";    // also seed from the Jeffcott steady state
  std::string param, param_from, param_to;  // parameter continuation at --rpm
  double rpm = 0;
  std::string svg;           // the bifurcation diagram too
  bool range_given = false;  // --from or --to on the command line
  std::string out;
};

// A parameter continuation's range in SI (values with units, as --set takes them).
std::pair<double, double> ParameterRange(const BranchArgs& a, const Model& model) {
  auto value = [&](const std::string& v, const std::string& option) {
    if (v.empty()) throw std::invalid_argument("--param " + a.param + ": " + option + " is required");
    Model m = model;
    ApplySetting(a.param + "=" + v, &m, option);
    std::string why;
    if (!m.IsValid(&why)) throw std::invalid_argument(option + " " + v + ": " + why);
    return *FindParameter(m, a.param);
  };
  const double from = value(a.param_from, "--param-from"), to = value(a.param_to, "--param-to");
  if (!(from != to))
    throw std::invalid_argument("--param-from " + a.param_from + " --param-to " + a.param_to +
                                ": the range is empty");
  return {from, to};
}

bool IsH5(const std::string& out) { return out.size() > 3 && out.substr(out.size() - 3) == ".h5"; }

ContinuationOptions MakeOptions(const BranchArgs& a) {
  ContinuationOptions o;
  o.sweep_step_rpm = a.sweep_step;
  o.settle_revs = a.settle;
  o.sweep_settle_revs = a.sweep_settle;
  o.samples_per_rev = a.spr;
  o.max_step = a.max_step;
  o.initial_step = std::min(o.initial_step, a.max_step);
  o.orbit.integrator.rtol = a.rtol;
  o.switch_period_doubling = a.switch_pd == "on";
  o.max_branches = a.max_branches;
  o.seed_from_linear = a.seed_linear == "on";
  return o;
}

// Every setting is checked before any simulation starts.
void CheckArgs(const BranchArgs& a) {
  auto refuse = [](const std::string& why) { throw std::invalid_argument(why); };
  if (!(std::isfinite(a.from) && a.from > 0)) refuse("--from " + Num(a.from) + ": must be a finite speed > 0 rpm");
  if (!(std::isfinite(a.to) && a.to > 0)) refuse("--to " + Num(a.to) + ": must be a finite speed > 0 rpm");
  if (!(std::abs(a.to - a.from) >= 1)) refuse("--from " + Num(a.from) + " --to " + Num(a.to) + ": the range must span at least 1 rpm");
  if (!(std::isfinite(a.sweep_step) && a.sweep_step > 0))
    refuse("--sweep-step " + Num(a.sweep_step) + ": must be > 0 rpm");
  if (std::abs(a.to - a.from) / a.sweep_step > 10000)
    refuse("--sweep-step " + Num(a.sweep_step) + ": more than 10000 seeding speeds");
  if (a.settle < 0) refuse("--settle-revs " + std::to_string(a.settle) + ": must be >= 0");
  if (a.sweep_settle < 0) refuse("--sweep-settle-revs " + std::to_string(a.sweep_settle) + ": must be >= 0");
  if (a.spr < 8 || a.spr > 4096) refuse("--samples-per-rev " + std::to_string(a.spr) + ": must be in [8, 4096]");
  const double speeds = std::floor(std::abs(a.to - a.from) / a.sweep_step) + 2;
  const double revs = 2.0 * (a.settle + speeds * (a.sweep_settle + 24.0));
  if (revs > 1e7)
    refuse("the seeding sweeps would simulate " + Num(revs) + " revolutions (more than 1e7, hours of "
           "work): fewer --settle-revs, --sweep-settle-revs or a larger --sweep-step");
  if (!(std::isfinite(a.max_step) && a.max_step >= 1e-3))
    refuse("--max-step " + Num(a.max_step) + ": must be >= 0.001");
  if (a.switch_pd != "on" && a.switch_pd != "off")
    refuse("--switch-period-doubling '" + a.switch_pd + "': must be on or off");
  if (a.seed_linear != "on" && a.seed_linear != "off")
    refuse("--seed-from-linear '" + a.seed_linear + "': must be on or off");
  // Each branch switched onto is traced across the range: a few hundred is hours of work.
  if (a.max_branches < 1 || a.max_branches > 1000)
    refuse("--max-branches " + std::to_string(a.max_branches) + ": must be in [1, 1000]");
  if (!a.param.empty()) {
    Model probe;
    if (!FindParameter(probe, a.param)) refuse("--param " + a.param + ": not a parameter (names: m c k e beta db d Rs Kc mu nu Kh hc_alpha Cc W W_angle)");
    if (!(std::isfinite(a.rpm) && a.rpm > 0)) refuse("--param " + a.param + ": give the fixed speed, --rpm > 0");
    if (a.range_given) refuse("--param " + a.param + ": --from/--to are a speed range; a parameter continuation runs at --rpm");
    for (const std::string& s : a.sets) {
      if (s.substr(0, s.find('=')) == a.param)
        refuse("--param " + a.param + ": also fixed by --set '" + s + "' (continue it or set it, not both)");
    }
  } else if (a.rpm != 0 || !a.param_from.empty() || !a.param_to.empty()) {
    refuse("--rpm, --param-from and --param-to belong to a parameter continuation: give --param NAME");
  }
  std::string why;
  if (!MakeOptions(a).IsValid(&why)) refuse("--rtol " + Num(a.rtol) + ": " + why);
}

// Where a point sits in a message: its speed, or the parameter's value in a parameter continuation.
std::string Where(const BranchArgs& a, const BranchPoint& p) {
  if (a.param.empty()) return Num(std::round(p.orbit.speed_rpm * 10) / 10) + " rpm";
  const std::string unit(ParameterUnit(a.param));
  return a.param + " = " + Num(p.parameter) + (unit == "-" ? "" : " " + unit);
}

void Summarise(const BranchArgs& a, const BranchSet& set, double seconds) {
  for (const std::string& n : set.notes) std::cerr << "rubid branch: note: " << n << "\n";
  for (const Branch& b : set.branches) {
    int unstable = 0;
    auto coord = [&a](const BranchPoint& p) { return a.param.empty() ? p.orbit.speed_rpm : p.parameter; };
    const BranchPoint* lo = &b.points.front();
    const BranchPoint* hi = lo;
    for (const BranchPoint& p : b.points) {
      unstable += !p.orbit.stable;
      if (coord(p) < coord(*lo)) lo = &p;
      if (coord(p) > coord(*hi)) hi = &p;
    }
    std::cerr << "rubid branch: branch " << b.id << " (period " << b.period_revs << "): "
              << b.points.size() << " points, " << Where(a, *lo) << " to " << Where(a, *hi)
              << ", " << unstable << " unstable";
    for (const BranchPoint& p : b.points) {
      if (p.bifurcation != BifurcationKind::kNone)
        std::cerr << "; " << BifurcationName(p.bifurcation) << " at " << Where(a, p);
    }
    std::cerr << "\n";
  }
  std::cerr << "rubid branch: " << set.branches.size() << " branches in " << Num(std::round(seconds * 100) / 100) << " s\n";
}

}  // namespace

void RegisterBranch(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "branch", "Periodic orbits over a speed range by continuation: every branch a stepped "
                "sweep from rest at either end lands on and the unstable branches joining them, "
                "with Floquet stability and bifurcations (fold, period-doubling, "
                "neimark-sacker, grazing); one CSV row per point");
  auto a = std::make_shared<BranchArgs>();
  cmd->add_option("--law", a->law, "Contact law: piecewise, rebound, hunt-crossley, kelvin-voigt")->capture_default_str();
  cmd->add_option("--set", a->sets, "Model parameter NAME=VALUE with units (d=0.5mm, Kc=2000k)")->take_all();
  cmd->add_option("--from", a->from, "Low end of the speed range, rpm")->capture_default_str()
      ->each([a](const std::string&) { a->range_given = true; });
  cmd->add_option("--to", a->to, "High end of the speed range, rpm")->capture_default_str()
      ->each([a](const std::string&) { a->range_given = true; });
  cmd->add_option("--param", a->param,
                  "Continue in this model parameter at the fixed speed --rpm instead of in speed "
                  "(Kc, d, e, mu, nu, db, ...)");
  cmd->add_option("--param-from", a->param_from, "Parameter continuation: one end, with units (100k, 0.3mm)");
  cmd->add_option("--param-to", a->param_to, "Parameter continuation: the other end");
  cmd->add_option("--rpm", a->rpm, "Parameter continuation: the fixed speed, rpm");
  cmd->add_option("--sweep-step", a->sweep_step,
                  "Speed step of the seeding stepped sweeps (up from rest at the low end, down "
                  "from rest at the high end), rpm")->capture_default_str();
  cmd->add_option("--settle-revs", a->settle, "Seeding sweeps: revolutions from rest at the first speed")->capture_default_str();
  cmd->add_option("--sweep-settle-revs", a->sweep_settle, "Seeding sweeps: revolutions at each further speed")->capture_default_str();
  cmd->add_option("--samples-per-rev", a->spr, "Samples per revolution of each point's sampled period (pk-pk, 1X)")->capture_default_str();
  cmd->add_option("--max-step", a->max_step, "Longest continuation step, in um of orbit and rpm of speed")->capture_default_str();
  cmd->add_option("--rtol", a->rtol, "Integrator relative tolerance")->capture_default_str();
  cmd->add_option("--switch-period-doubling", a->switch_pd,
                  "on or off: at every period doubling, find and trace the period-2n branch "
                  "born there (and at its doublings, a cascade)")->capture_default_str();
  cmd->add_option("--max-branches", a->max_branches,
                  "No branch switching once this many branches are traced (a note names the "
                  "doubling left out)")->capture_default_str();
  cmd->add_option("--seed-from-linear", a->seed_linear,
                  "on or off: also seed from stepped sweeps started on the Jeffcott steady state "
                  "at each end (the branch a record ramped from a steady run rides)")->capture_default_str();
  cmd->add_option("--svg", a->svg, "Also draw the bifurcation diagram (pk-pk x and y, stable solid, "
                                   "unstable dashed, bifurcations marked) to this SVG file (gnuplot)");
  cmd->add_option("-o,--output", a->out,
                  "Output: CSV (columns branch,speed_rpm,pp_x_um,...,bifurcation) or, ending in "
                  ".h5, HDF5 with the Floquet multipliers too")->required();
  cmd->callback([a]() {
    CheckArgs(*a);
    const Model model = ModelFromArgs(a->law, a->sets);
    PrepareOutput(a->out);
    if (!a->svg.empty()) {
      PrepareOutput(a->svg, "--svg");
      std::string gp, why;
      if (!FindGnuplot(PlotOptions{}.gnuplot, &gp, &why)) throw std::invalid_argument("--svg: " + why);
    }
    double lo = std::min(a->from, a->to), hi = std::max(a->from, a->to);
    if (!a->param.empty() && !LawHasParameter(model.law, a->param))
      throw std::invalid_argument("--param " + a->param + ": the " + std::string(LawName(model.law)) +
                                  " law has no " + a->param);
    if (!a->param.empty()) std::tie(lo, hi) = ParameterRange(*a, model);
    const auto t0 = std::chrono::steady_clock::now();
    const BranchSet set = a->param.empty()
                              ? TraceBranches(model, lo, hi, MakeOptions(*a))
                              : TraceParameterBranches(model, a->rpm, a->param, lo, hi, MakeOptions(*a));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!set.ok) throw std::runtime_error("no branch traced: " + set.message);
    Summarise(*a, set, s);
    if (IsH5(a->out)) {
      std::string error;
      if (!WriteBranchH5(a->out, set, model, std::min(lo, hi), std::max(lo, hi), &error, a->param))
        throw std::runtime_error(error);
    } else {
      AtomicWrite(a->out, [&](std::ostream& os) { WriteBranchCsv(os, set, a->param); });
    }
    if (!a->svg.empty()) {
      PlotFile fig;
      std::string error;
      if (!PlotBranches(set, a->param, PlotOptions{}, &fig, &error)) throw std::runtime_error("--svg: " + error);
      AtomicWrite(a->svg, [&](std::ostream& os) { os << fig.svg; });
      std::cerr << "rubid branch: diagram -> " << a->svg << "\n";
    }
    std::cerr << "rubid branch: -> " << a->out << "\n";
  });
}

}  // namespace rubid::cli
