// Issue 7's stepped sweep (1000 -> 2200 -> 1000 rpm, 100 settling + 50 measured revolutions a
// speed), db = 0 and db = 30 um: rubid's SteppedSweep against each baseline. The full sweep
// (10 rpm, 242 speeds, 36,300 revolutions) runs once (Iterations(1)); the quick one by 100 rpm.
#include <benchmark/benchmark.h>

#include "bench_common.h"

namespace rubid::bench {
namespace {

void ErrorCounters(benchmark::State& state, const std::vector<Features>& got,
                   const Reference& ref) {
  const PkPkError e = ComparePkPk(got, ref);
  state.counters["pp_err"] = e.max_rel;
  state.counters["pp_err_med"] = e.median_rel;
  state.counters["flips"] = e.flips;
  state.counters["untrusted"] = e.untrusted;
  if (e.worst_index >= 0) state.counters["worst_rpm"] = ref.features[e.worst_index].speed_rpm;
}

void SetCounters(benchmark::State& state, const Scenario& s, long steps, long rhs, long events) {
  const double revs = static_cast<double>(s.revolutions()) * state.iterations();
  state.counters["revs_per_s"] = benchmark::Counter(revs, benchmark::Counter::kIsRate);
  state.counters["steps_per_rev"] = steps / revs;
  state.counters["rhs_per_rev"] = rhs / revs;
  state.counters["events_per_rev"] = events / revs;
}

// exact_peaks: the same sweep with pk-pk from the trajectory's extremes (its cost; pp_err then
// compares it with the sampled reference, so it is the sampling's own error).
void BM_SweepRubid(benchmark::State& state, Scenario s, bool exact_peaks,
                   double rtol) {
  const Reference& ref = ReferenceSweep(s);
  std::vector<Features> got;
  SimulationStats stats;
  for (auto _ : state) {
    const SimulationStatus st = RubidSweep(s, rtol, &got, &stats, true, exact_peaks);
    if (!st.ok) {
      state.SkipWithError(st.message.c_str());
      return;
    }
  }
  SetCounters(state, s, stats.steps, stats.rhs, stats.events);
  ErrorCounters(state, got, ref);
}

void BM_SweepBaseline(benchmark::State& state, Scenario s, std::string name) {
  if (const std::string& why = AgreementError(name, s.model.db); !why.empty()) {
    state.SkipWithError(why.c_str());
    return;
  }
  const Reference& ref = ReferenceSweep(s);
  auto baseline = FindBaseline(name)->make();
  std::vector<Features> got;
  HoldStats stats;
  const State s0 = StartOf(s);
  const FeatureOptions features = SweepOptions{}.features;
  for (auto _ : state) {
    double u[4] = {s0.x, s0.y, s0.vx, s0.vy};
    got.clear();
    const HoldStatus st = BaselineSweep(*baseline, s.model, s.speeds_rpm, s.settle_revs,
                                        s.measure_revs, s.samples_per_rev, features, u, &got,
                                        &stats);
    if (!st.ok) {
      state.SkipWithError(st.message.c_str());
      return;
    }
  }
  SetCounters(state, s, stats.steps, stats.rhs, stats.events);
  ErrorCounters(state, got, ref);
}

}  // namespace

void RegisterSweepBenchmarks(bool full) {
  for (bool f : {false, true}) {
    if (f && !full) continue;
    for (double db : {0.0, 30e-6}) {
      const Scenario s = SweepScenario(db, f);
      for (bool exact : {false, true}) {
        auto* b = benchmark::RegisterBenchmark(
            ("Sweep/" + s.name + (exact ? "/rubid_exact_peaks" : "/rubid")).c_str(),
            BM_SweepRubid, s, exact, kRubidRtol);
        b->Unit(benchmark::kMillisecond);
        if (f) b->Iterations(1)->Repetitions(1);
      }
      for (const auto& cfg : Baselines()) {
        auto* bb = benchmark::RegisterBenchmark(("Sweep/" + s.name + "/" + cfg.name).c_str(),
                                                BM_SweepBaseline, s, cfg.name);
        bb->Unit(benchmark::kMillisecond);
        if (f) bb->Iterations(1)->Repetitions(1);
      }
    }
  }
  // Issue 17's dead band: piecewise against the baselines (they know that law only), rebound
  // against its reference.
  for (ContactLaw law : {ContactLaw::kPiecewiseLinear, ContactLaw::kRebound}) {
    for (double db : {20e-6, 50e-6}) {
      const Scenario s = DeadBandScenario(law, db);
      auto* b = benchmark::RegisterBenchmark((s.name + "/rubid").c_str(), BM_SweepRubid, s,
                                             false, kRubidRtol);
      b->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1);
      // One decade tighter: whether a speed near a basin boundary keeps its attractor.
      auto* t = benchmark::RegisterBenchmark((s.name + "/rubid_rtol1e-10").c_str(),
                                             BM_SweepRubid, s, false, 1e-10);
      t->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1);
      if (law != ContactLaw::kPiecewiseLinear) continue;
      for (const char* name : {"gsl_rk8pd", "cvode_adams", "cvode_adams_newton"}) {
        auto* bb = benchmark::RegisterBenchmark((s.name + "/" + name).c_str(), BM_SweepBaseline,
                                                s, std::string(name));
        bb->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1);
      }
    }
  }
}

}  // namespace rubid::bench
