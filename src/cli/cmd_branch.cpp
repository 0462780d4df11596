// rubid branch: the periodic orbits over a speed range by continuation, with their stability
// and bifurcations, one row per point.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <stdexcept>

#include "cli_common.h"
#include "commands.h"
#include "rubid/bifurcation/branch_output.h"
#include "rubid/bifurcation/continuation.h"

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
  std::string out;
};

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
  if (!(std::isfinite(a.max_step) && a.max_step >= 1e-3))
    refuse("--max-step " + Num(a.max_step) + ": must be >= 0.001");
  std::string why;
  if (!MakeOptions(a).IsValid(&why)) refuse("--rtol " + Num(a.rtol) + ": " + why);
}

void Summarise(const BranchSet& set, double seconds) {
  for (const std::string& n : set.notes) std::cerr << "rubid branch: note: " << n << "\n";
  for (const Branch& b : set.branches) {
    double lo = 1e300, hi = 0;
    int unstable = 0;
    for (const BranchPoint& p : b.points) {
      lo = std::min(lo, p.orbit.speed_rpm);
      hi = std::max(hi, p.orbit.speed_rpm);
      unstable += !p.orbit.stable;
    }
    std::cerr << "rubid branch: branch " << b.id << " (period " << b.period_revs << "): "
              << b.points.size() << " points, " << Num(std::round(lo * 10) / 10) << "-"
              << Num(std::round(hi * 10) / 10) << " rpm, " << unstable << " unstable";
    for (const BranchPoint& p : b.points) {
      if (p.bifurcation != BifurcationKind::kNone)
        std::cerr << "; " << BifurcationName(p.bifurcation) << " at "
                  << Num(std::round(p.orbit.speed_rpm * 10) / 10) << " rpm";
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
  cmd->add_option("--from", a->from, "Low end of the speed range, rpm")->capture_default_str();
  cmd->add_option("--to", a->to, "High end of the speed range, rpm")->capture_default_str();
  cmd->add_option("--sweep-step", a->sweep_step,
                  "Speed step of the seeding stepped sweeps (up from rest at the low end, down "
                  "from rest at the high end), rpm")->capture_default_str();
  cmd->add_option("--settle-revs", a->settle, "Seeding sweeps: revolutions from rest at the first speed")->capture_default_str();
  cmd->add_option("--sweep-settle-revs", a->sweep_settle, "Seeding sweeps: revolutions at each further speed")->capture_default_str();
  cmd->add_option("--samples-per-rev", a->spr, "Samples per revolution of each point's sampled period (pk-pk, 1X)")->capture_default_str();
  cmd->add_option("--max-step", a->max_step, "Longest continuation step, in um of orbit and rpm of speed")->capture_default_str();
  cmd->add_option("--rtol", a->rtol, "Integrator relative tolerance")->capture_default_str();
  cmd->add_option("-o,--output", a->out,
                  "Output: CSV (columns branch,speed_rpm,pp_x_um,...,bifurcation) or, ending in "
                  ".h5, HDF5 with the Floquet multipliers too")->required();
  cmd->callback([a]() {
    CheckArgs(*a);
    const Model model = ModelFromArgs(a->law, a->sets);
    PrepareOutput(a->out);
    const auto t0 = std::chrono::steady_clock::now();
    const BranchSet set = TraceBranches(model, a->from, a->to, MakeOptions(*a));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!set.ok) throw std::runtime_error("no branch traced: " + set.message);
    Summarise(set, s);
    if (IsH5(a->out)) {
      std::string error;
      if (!WriteBranchH5(a->out, set, model, std::min(a->from, a->to), std::max(a->from, a->to), &error))
        throw std::runtime_error(error);
    } else {
      AtomicWrite(a->out, [&](std::ostream& os) { WriteBranchCsv(os, set); });
    }
    std::cerr << "rubid branch: -> " << a->out << "\n";
  });
}

}  // namespace rubid::cli
