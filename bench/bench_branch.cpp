// Issue 18's speed goals: one branch 1200-2000 rpm with stability (continuation from the
// 1200 rpm orbit: Floquet multipliers and features at every point), and the whole `rubid branch`
// picture (seeding sweeps, every branch, bifurcations located), at d = 0.5 mm with db = 0 and
// db = 20 um. Baseline in the same binary: the stepped sweep up and down over the same range at
// 10 rpm (SweepOptions defaults), the picture a user gets without continuation.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "bench_common.h"
#include "rubid/bifurcation/continuation.h"

namespace rubid::bench {
namespace {

constexpr double kLo = 1200, kHi = 2000;

Model BranchModel(double db) {
  Model m;
  m.d = 5e-4;
  m.db = db;
  return m;
}

void BM_ContinueOneBranch(benchmark::State& state, double db) {
  const Model m = BranchModel(db);
  const ContinuationOptions o;
  Phase ph;
  if (!Settle(m, kLo, StartState::kRest, o.settle_revs, o.orbit.integrator, &ph).ok) {
    state.SkipWithError("settling failed");
    return;
  }
  const PeriodicOrbit start = FindPeriodicOrbit(m, kLo, ph.s, o.orbit);
  if (!start.converged) {
    state.SkipWithError(start.message.c_str());
    return;
  }
  Branch b;
  for (auto _ : state) b = ContinueBranch(m, start, +1, kLo, kHi, o);
  int unstable = 0;
  for (const BranchPoint& p : b.points) unstable += !p.orbit.stable;
  state.counters["points"] = static_cast<double>(b.points.size());
  state.counters["unstable"] = unstable;
  state.counters["last_rpm"] = b.points.empty() ? 0 : b.points.back().orbit.speed_rpm;
}

void BM_TraceBranches(benchmark::State& state, double db) {
  const Model m = BranchModel(db);
  BranchSet set;
  for (auto _ : state) set = TraceBranches(m, kLo, kHi, ContinuationOptions{});
  if (!set.ok) {
    state.SkipWithError(set.message.c_str());
    return;
  }
  int points = 0, bifurcations = 0;
  for (const Branch& b : set.branches) {
    points += static_cast<int>(b.points.size());
    for (const BranchPoint& p : b.points) bifurcations += p.bifurcation != BifurcationKind::kNone;
  }
  state.counters["branches"] = static_cast<double>(set.branches.size());
  state.counters["points"] = points;
  state.counters["bifurcations"] = bifurcations;
}

void BM_SweepBoth(benchmark::State& state, double db) {
  const Model m = BranchModel(db);
  std::vector<double> speeds;
  for (double s = kLo; s <= kHi + 1e-9; s += 10) speeds.push_back(s);
  for (double s = kHi - 10; s >= kLo - 1e-9; s -= 10) speeds.push_back(s);
  const SweepOptions o;
  for (auto _ : state) {
    Phase ph;
    std::vector<SweepPoint> pts;
    if (!Settle(m, kLo, StartState::kRest, 0, o.integrator, &ph).ok ||
        !SteppedSweep(m, speeds, o, &ph, &pts).ok) {
      state.SkipWithError("sweep failed");
      return;
    }
  }
  state.counters["speeds"] = static_cast<double>(speeds.size());
}

}  // namespace

void RegisterBranchBenchmarks() {
  for (double db : {0.0, 20e-6}) {
    const std::string tag = db == 0 ? "d0.5mm_db0" : "d0.5mm_db20um";
    const int iters = db == 0 ? 5 : 1;
    benchmark::RegisterBenchmark(("Branch/" + tag + "/continue").c_str(), BM_ContinueOneBranch, db)
        ->Unit(benchmark::kMillisecond)->Iterations(iters);
    benchmark::RegisterBenchmark(("Branch/" + tag + "/trace").c_str(), BM_TraceBranches, db)
        ->Unit(benchmark::kMillisecond)->Iterations(iters);
    benchmark::RegisterBenchmark(("Branch/" + tag + "/sweep_both").c_str(), BM_SweepBoth, db)
        ->Unit(benchmark::kMillisecond)->Iterations(iters);
  }
}

void PrintBranchTable(const std::vector<benchmark::BenchmarkReporter::Run>& runs) {
  std::map<std::string, std::map<std::string, double>> cpu;  // case -> what -> s
  for (const auto& r : runs) {
    const std::string name = r.run_name.function_name;
    if (name.rfind("Branch/", 0) != 0 || r.error_occurred) continue;
    const size_t a = name.find('/') + 1, b = name.find('/', a);
    cpu[name.substr(a, b - a)][name.substr(b + 1)] =
        r.cpu_accumulated_time / static_cast<double>(r.iterations);
  }
  if (cpu.empty()) return;
  std::printf("\nContinuation (CPU s): one branch from the 1200 rpm orbit, the whole rubid branch\n"
              "picture 1200-2000 rpm, the stepped sweep up and down at 10 rpm; goal for the picture:\n"
              "< 1 s at db = 0, < 5 s with a dead band.\n\n");
  std::printf("%-16s %10s %10s %12s %14s %6s\n", "case", "continue", "trace", "sweep_both",
              "sweep/trace", "goal");
  for (const auto& [c, t] : cpu) {
    auto get = [&t](const char* k) { auto it = t.find(k); return it == t.end() ? NAN : it->second; };
    const double goal = c.find("db0") != std::string::npos ? 1.0 : 5.0;
    std::printf("%-16s %10.4f %10.4f %12.4f %14.2f %6s\n", c.c_str(), get("continue"), get("trace"),
                get("sweep_both"), get("sweep_both") / get("trace"), get("trace") < goal ? "met" : "missed");
  }
}

}  // namespace rubid::bench
