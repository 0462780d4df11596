// The motion map of issue 18: 100 speeds (1200-1992 rpm by 8) x 50 clearances (0.05-0.5 mm),
// each cell an up and a down hold (150 settling + 48 measured revolutions, 128 samples each),
// classified by the section period and, where it does not repeat, a 200-revolution Lyapunov
// exponent through the events (Jet<double,4>). Baseline in the same binary: the same stepped
// sweeps alone (SteppedSweep up from rest and down from the top, one column after another), so
// the ratio is what classification and the threads add. Iterations(1): the full map runs once.
#include <benchmark/benchmark.h>

#include <string>

#include "bench_common.h"
#include "rubid/bifurcation/motion_map.h"

namespace rubid::bench {
namespace {

MotionMapOptions IssueMap(int speeds, int values) {
  MotionMapOptions o;
  o.from_rpm = 1200;
  o.step_rpm = 8;
  o.to_rpm = 1200 + 8.0 * (speeds - 1);
  o.parameter = "d";
  o.param_from = 0.05e-3;
  o.param_to = 0.5e-3;
  o.param_count = values;
  o.sweep.integrator.rtol = 1e-9;  // rubid map's default
  return o;
}

Model WithDeadband(double db) {
  Model m;
  m.db = db;
  return m;
}

void BM_MotionMap(benchmark::State& state, int speeds, int values, double db) {
  MotionMapOptions o = IssueMap(speeds, values);
  o.threads = static_cast<int>(state.range(0));
  const Model m = WithDeadband(db);
  MotionMap map;
  for (auto _ : state) {
    std::string why;
    if (!ComputeMotionMap(m, o, &map, &why)) {
      state.SkipWithError(why.c_str());
      return;
    }
  }
  long non_periodic = 0, failed = 0;
  for (const auto* cells : {&map.up, &map.down}) {
    for (const MotionCell& c : *cells) {
      non_periodic += c.period == 0;
      failed += c.motion == MotionType::kFailed;
    }
  }
  const double cells = 2.0 * speeds * values;
  state.counters["cells"] = cells;
  state.counters["non_periodic"] = static_cast<double>(non_periodic);
  state.counters["failed"] = static_cast<double>(failed);
  state.counters["cells_per_s"] = benchmark::Counter(cells * state.iterations(), benchmark::Counter::kIsRate);
}

// The same holds as plain stepped sweeps, one thread: the baseline of the ratio.
void BM_MapSweepsOnly(benchmark::State& state, int speeds, int values, double db) {
  const MotionMapOptions o = IssueMap(speeds, values);
  const std::vector<double> up = MapSweptValues(o);
  std::vector<double> both = up;
  both.insert(both.end(), up.rbegin(), up.rend());
  for (auto _ : state) {
    for (double d : MapValues(o)) {
      Model m = WithDeadband(db);
      m.d = d;
      Phase ph;
      std::vector<SweepPoint> pts;
      SimulationStatus st = Settle(m, both.front(), StartState::kRest, 0, o.sweep.integrator, &ph);
      if (st.ok) st = SteppedSweep(m, both, o.sweep, &ph, &pts);
      if (!st.ok) {
        state.SkipWithError(st.message.c_str());
        return;
      }
    }
  }
  state.counters["cells_per_s"] =
      benchmark::Counter(2.0 * speeds * values * state.iterations(), benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_MapSweepsOnly, full_100x50, 100, 50, 0.0)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_MotionMap, full_100x50, 100, 50, 0.0)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_MapSweepsOnly, deadband30um_100x10, 100, 10, 30e-6)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_MotionMap, deadband30um_100x10, 100, 10, 30e-6)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace rubid::bench
