// One revolution with contact (rubid against each baseline), a run-up, and how rubid's cost grows
// with revolutions, speeds and sweeps. Every benchmark reports revs_per_s and, where it has a
// reference, its pk-pk error (relative, against rubid's Advance at rtol 1e-12).
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <thread>

#include "bench_common.h"

namespace rubid::bench {
namespace {

constexpr double kOneRevRpm = 1600;
constexpr int kSpr = 128;

void SetCounters(benchmark::State& state, double revs_per_iteration, long steps, long rhs,
                 long events) {
  const double iters = static_cast<double>(state.iterations());
  const double revs = revs_per_iteration * iters;
  state.counters["revs_per_s"] = benchmark::Counter(revs, benchmark::Counter::kIsRate);
  state.counters["steps_per_rev"] = steps / revs;
  state.counters["rhs_per_rev"] = rhs / revs;
  state.counters["events_per_rev"] = events / revs;
}

// One settled revolution at 1600 rpm sampled kSpr times, by rubid at the given rtol.
SimulationStatus RubidOneRev(const Model& m, Phase* phase, double rtol, Features* f,
                             SimulationStats* stats) {
  IntegratorOptions o;
  o.rtol = rtol;
  SynchronousRecord rec;
  const SimulationStatus st = SampleRevolutions(m, SpeedProfile::Constant(kOneRevRpm), o, phase, 0,
                                                1, kSpr, &rec, stats);
  if (st.ok) *f = ExtractFeatures(rec, FeatureOptions{});
  return st;
}

const Features& OneRevReference(double db) {
  static std::map<double, Features> cache;
  auto it = cache.find(db);
  if (it != cache.end()) return it->second;
  const Model m = SweepModel(db);
  Phase phase = SettledPhase(m, kOneRevRpm);
  Features f;
  const SimulationStatus st = RubidOneRev(m, &phase, kReferenceRtol, &f, nullptr);
  if (!st.ok) throw std::runtime_error("one-revolution reference: " + st.message);
  return cache.emplace(db, f).first->second;
}

void BM_OneRevRubid(benchmark::State& state, double db) {
  const Model m = SweepModel(db);
  Phase start = SettledPhase(m, kOneRevRpm);
  const Features& ref = OneRevReference(db);
  Features f;
  SimulationStats stats;
  for (auto _ : state) {
    Phase phase = start;
    const SimulationStatus st = RubidOneRev(m, &phase, kRubidRtol, &f, &stats);
    if (!st.ok) {
      state.SkipWithError(st.message.c_str());
      return;
    }
    start.h = phase.h;  // the step carries from revolution to revolution, as in a sweep
    benchmark::DoNotOptimize(f);
  }
  SetCounters(state, 1.0, stats.steps, stats.rhs, stats.events);
  state.counters["pp_err"] = RelPkPkDiff(f, ref);
  state.counters["pp_err_med"] = state.counters["pp_err"];  // one revolution: one point
}

void BM_OneRevBaseline(benchmark::State& state, std::string name, double db) {
  if (const std::string& why = AgreementError(name, db); !why.empty()) {
    state.SkipWithError(why.c_str());
    return;
  }
  const Model m = SweepModel(db);
  const Phase start = SettledPhase(m, kOneRevRpm);
  const Features& ref = OneRevReference(db);
  auto baseline = FindBaseline(name)->make();
  SynchronousRecord rec;
  HoldStats stats;
  Features f;
  for (auto _ : state) {
    double u[4] = {start.s.x, start.s.y, start.s.vx, start.s.vy};
    const HoldStatus st = baseline->Hold(m, kOneRevRpm, 0, 1, kSpr, u, &rec, &stats);
    if (!st.ok) {
      state.SkipWithError(st.message.c_str());
      return;
    }
    f = ExtractFeatures(rec, FeatureOptions{});
    benchmark::DoNotOptimize(f);
  }
  SetCounters(state, 1.0, stats.steps, stats.rhs, stats.events);
  state.counters["pp_err"] = RelPkPkDiff(f, ref);
  state.counters["pp_err_med"] = state.counters["pp_err"];  // one revolution: one point
}

// Run-up 1000 -> 2200 rpm at 20 rpm/s from the linear steady state, 100 settling revolutions.
constexpr double kRunUpRate = 20, kRunUpFrom = 1000, kRunUpTo = 2200;

SimulationStatus RubidRunUp(double db, double rtol, std::vector<Features>* out,
                            SimulationStats* stats) {
  const Model m = SweepModel(db);
  const double duration = (kRunUpTo - kRunUpFrom) / kRunUpRate;
  const SpeedProfile ramp = SpeedProfile::Ramp(kRunUpFrom, kRunUpRate, duration);
  SweepOptions o;
  o.integrator.rtol = rtol;
  o.samples_per_rev = kSpr;
  std::vector<SweepPoint> pts;
  const SimulationStatus st =
      ContinuousSweep(m, ramp, duration, StartState::kLinear, 100, o, &pts, stats);
  out->clear();
  for (const auto& p : pts) out->push_back(p.features);
  return st;
}

void BM_RunUpRubid(benchmark::State& state, double db) {
  static std::map<double, Reference> refs;
  if (!refs.count(db)) {
    std::vector<Features> tight, tighter;
    SimulationStatus st = RubidRunUp(db, kReferenceRtol, &tight, nullptr);
    if (st.ok) st = RubidRunUp(db, kReferenceRtol / 10, &tighter, nullptr);
    if (!st.ok) {
      state.SkipWithError(st.message.c_str());
      return;
    }
    refs[db] = MakeReference(std::move(tight), tighter);
  }
  std::vector<Features> got;
  SimulationStats stats;
  for (auto _ : state) {
    const SimulationStatus st = RubidRunUp(db, kRubidRtol, &got, &stats);
    if (!st.ok) {
      state.SkipWithError(st.message.c_str());
      return;
    }
  }
  // Revolutions: 100 settling + the ramp's (1000 + 2200) / 2 rpm over 60 s.
  const double revs = 100 + 0.5 * (kRunUpFrom + kRunUpTo) / 60.0 * (kRunUpTo - kRunUpFrom) / kRunUpRate;
  SetCounters(state, revs, stats.steps, stats.rhs, stats.events);
  const PkPkError e = ComparePkPk(got, refs[db]);
  state.counters["pp_err"] = e.max_rel;
  state.counters["pp_err_med"] = e.median_rel;
  state.counters["flips"] = e.flips;
  state.counters["untrusted"] = e.untrusted;
}

// Scaling: N revolutions at a speed (db = 0), unsampled: 1600 rpm rubs once a revolution,
// 1000 rpm runs free (the cost of a revolution depends on the regime).
void BM_ScaleRevs(benchmark::State& state) {
  const int revs = static_cast<int>(state.range(0));
  const double rpm = static_cast<double>(state.range(1));
  const Model m = SweepModel(0.0);
  const Phase start = SettledPhase(m, rpm);
  IntegratorOptions o;
  o.rtol = kRubidRtol;
  SimulationStats stats;
  std::vector<Sample>* no_samples = nullptr;
  for (auto _ : state) {
    Phase phase = start;
    const SimulationStatus st = Advance(m, SpeedProfile::Constant(rpm), o, &phase,
                                        revs * 60.0 / rpm, {}, no_samples, &stats);
    if (!st.ok) {
      state.SkipWithError(st.message.c_str());
      return;
    }
    benchmark::DoNotOptimize(phase);
  }
  SetCounters(state, revs, stats.steps, stats.rhs, stats.events);
}

// Scaling: an up-sweep 1000 -> 2200 rpm with N speeds (the step shrinks), db = 0.
void BM_ScaleSpeeds(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Scenario s = SweepScenario(0.0, false);
  s.speeds_rpm.clear();
  for (int i = 0; i < n; ++i) s.speeds_rpm.push_back(1000 + 1200.0 * i / (n - 1));
  std::vector<Features> got;
  SimulationStats stats;
  for (auto _ : state) {
    const SimulationStatus st = RubidSweep(s, kRubidRtol, &got, &stats);
    if (!st.ok) {
      state.SkipWithError(st.message.c_str());
      return;
    }
  }
  SetCounters(state, s.revolutions(), stats.steps, stats.rhs, stats.events);
  state.counters["s_per_speed"] = benchmark::Counter(
      static_cast<double>(n) * state.iterations(),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Scaling: N quick up/down sweeps (db = 0), in `threads` threads (wall time).
void BM_ScaleSweeps(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  const Scenario s = SweepScenario(0.0, false);
  for (auto _ : state) {
    std::vector<std::thread> pool;
    bool ok = true;
    for (int w = 0; w < threads; ++w) {
      pool.emplace_back([&, w] {
        for (int i = w; i < n; i += threads) {
          std::vector<Features> got;
          if (!RubidSweep(s, kRubidRtol, &got).ok) ok = false;
        }
      });
    }
    for (auto& t : pool) t.join();
    if (!ok) {
      state.SkipWithError("a sweep failed");
      return;
    }
  }
  state.counters["revs_per_s"] = benchmark::Counter(
      static_cast<double>(s.revolutions()) * n * state.iterations(), benchmark::Counter::kIsRate);
}

}  // namespace

void RegisterSimulateBenchmarks() {
  for (double db : {0.0, 30e-6}) {
    const std::string tag = db > 0 ? "db=30um" : "db=0";
    benchmark::RegisterBenchmark(("OneRev/" + tag + "/rubid").c_str(), BM_OneRevRubid, db)
        ->Unit(benchmark::kMicrosecond);
    for (const auto& b : Baselines()) {
      benchmark::RegisterBenchmark(("OneRev/" + tag + "/" + b.name).c_str(), BM_OneRevBaseline,
                                   b.name, db)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  for (double db : {0.0, 30e-6}) {
    const std::string tag = db > 0 ? "db=30um" : "db=0";
    benchmark::RegisterBenchmark(("RunUp/" + tag + "/rubid").c_str(), BM_RunUpRubid, db)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("Scale/revs/rubid", BM_ScaleRevs)
      ->Args({10, 1600})->Args({100, 1600})->Args({1000, 1600})->Args({100, 1000})
      ->ArgNames({"revs", "rpm"})->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Scale/speeds/rubid", BM_ScaleSpeeds)
      ->Arg(13)->Arg(25)->Arg(61)->Arg(121)->Unit(benchmark::kMillisecond);
  // Wall time: the work runs in worker threads.
  benchmark::RegisterBenchmark("Scale/sweeps/rubid", BM_ScaleSweeps)
      ->Args({1, 1})->Args({2, 1})->Args({4, 1})->Args({2, 2})->Args({4, 2})
      ->ArgNames({"sweeps", "threads"})->UseRealTime()->Unit(benchmark::kMillisecond);
  // A full fit (e, beta, db, Kc, mu to the four bundled sweeps, 8 starts) is measured by the
  // fit's own benchmark once the fit stage exists (issue 7: fits per second).
}

}  // namespace rubid::bench
