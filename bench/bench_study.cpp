// The cost of running sweeps as study tasks: a Hunt-Crossley stepped sweep of ~0.05 s (up and
// down, 1300-2000 rpm by 50 rpm, 20 settling + 12 measured revolutions a speed) called directly
// (Settle + SteppedSweep), as RunStudyTask (plus the result's columns), and through the threads
// engine on one thread over 64 tasks (plus the journal's write and fsync, the dispatch and the final
// results.h5/csv), per task, in process CPU time (all threads) with the wall time as a counter.
// Rows Study/...; the table prints the overhead against the direct call.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <algorithm>
#include <ctime>
#include <filesystem>
#include <memory>

#include "bench_common.h"
#include "rubid/study/run.h"
#include "study/collector.h"

namespace rubid::bench {
namespace {

constexpr int kEngineTasks = 64;

// The process's CPU time (every thread's), s: the engine's work runs in its worker thread, and
// on a loaded machine wall time measures the neighbours.
double ProcessCpu() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

// Manual time = process CPU per task; the wall time per task as a counter.
struct Timer {
  explicit Timer(benchmark::State& s, int tasks = 1) : state(s), n(tasks) {}
  void Start() {
    cpu0 = ProcessCpu();
    wall0 = std::chrono::steady_clock::now();
  }
  void Stop() {
    state.SetIterationTime((ProcessCpu() - cpu0) / n);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() / n;
  }
  ~Timer() { state.counters["wall_ms"] = 1e3 * wall / std::max<double>(1, state.iterations()); }
  benchmark::State& state;
  int n;
  double cpu0 = 0, wall = 0;
  std::chrono::steady_clock::time_point wall0;
};

Study ShortSweepStudy(int tasks) {
  std::string values;
  for (int i = 0; i < tasks; ++i) values += std::string(i ? ", " : "") + "0.1";
  const std::string text = R"(kind = "sweep"
law = "hunt-crossley"
[speeds]
from_rpm = 1300
to_rpm = 2000
step_rpm = 50
direction = "both"
settle_revs = 20
measure_revs = 12
samples_per_rev = 32
[[grid]]
name = "mu"
values = [)" + values + "]\n";
  Study s;
  std::string why;
  if (!ParseStudy(text, "bench", ".", &s, &why)) std::abort();
  return s;
}

void BM_StudyDirectSweep(benchmark::State& state) {
  const Study s = ShortSweepStudy(1);
  Model m = s.base;
  m.mu = 0.1;
  const std::vector<double> up = s.speeds.Up(), down(up.rbegin(), up.rend());
  Timer timer(state);
  for (auto _ : state) {
    timer.Start();
    Phase phase;
    std::vector<SweepPoint> a, b;
    Settle(m, up.front(), StartState::kRest, 0, s.sweep.integrator, &phase);
    SteppedSweep(m, up, s.sweep, &phase, &a);
    SteppedSweep(m, down, s.sweep, &phase, &b);
    benchmark::DoNotOptimize(b.data());
    timer.Stop();
  }
}

void BM_StudyTaskCall(benchmark::State& state) {
  const Study s = ShortSweepStudy(1);
  Timer timer(state);
  for (auto _ : state) {
    timer.Start();
    TaskResult r = RunStudyTask(s, 0);
    if (!r.ok) state.SkipWithError(r.error.c_str());
    benchmark::DoNotOptimize(r.numbers.data());
    timer.Stop();
  }
}

// One iteration = one task: the whole study of kEngineTasks, divided (SetIterationTime).
void BM_StudyEngineOneThread(benchmark::State& state) {
  const Study s = ShortSweepStudy(kEngineTasks);
  const auto dir = std::filesystem::temp_directory_path() / ("rubid_bench_study_" + std::to_string(getpid()));
  StudyRunOptions o;
  o.threads = 1;
  Timer timer(state, kEngineTasks);
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    timer.Start();
    StudyOutcome out;
    std::string why;
    if (!RunStudyThreads(s, dir.string(), o, &out, &why)) state.SkipWithError(why.c_str());
    timer.Stop();
  }
  std::filesystem::remove_all(dir);
}

// The writer's share per task: one result journaled (its line, write, fsync) ...
void BM_StudyJournalAppend(benchmark::State& state) {
  const Study s = ShortSweepStudy(kEngineTasks);
  const TaskResult r = RunStudyTask(s, 0);
  const auto dir = std::filesystem::temp_directory_path() / ("rubid_bench_journal_" + std::to_string(getpid()));
  Timer timer(state);
  StudyRunOptions o;
  int i = 0;
  std::unique_ptr<study_internal::Collector> c;
  std::vector<int> todo;
  std::string why;
  for (auto _ : state) {
    if (i % kEngineTasks == 0) {
      std::filesystem::remove_all(dir);
      c = std::make_unique<study_internal::Collector>(s, o);
      if (!c->Open(dir.string(), &todo, &why)) state.SkipWithError(why.c_str());
    }
    TaskResult copy = r;
    copy.index = i++ % kEngineTasks;
    timer.Start();
    c->Push(std::move(copy));
    if (!c->Drain(0, &why)) state.SkipWithError(why.c_str());
    timer.Stop();
  }
  c.reset();
  std::filesystem::remove_all(dir);
}

// ... and its row of results.h5 and results.csv (a study of 64 written, divided by 64).
void BM_StudyWriteResults(benchmark::State& state) {
  const Study s = ShortSweepStudy(kEngineTasks);
  std::vector<TaskResult> rows;
  for (int i = 0; i < kEngineTasks; ++i) {
    rows.push_back(RunStudyTask(s, 0));
    rows.back().index = i;
  }
  const auto dir = std::filesystem::temp_directory_path() / ("rubid_bench_results_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  Timer timer(state, kEngineTasks);
  for (auto _ : state) {
    timer.Start();
    StudyOutcome out;
    std::string why;
    if (!WriteStudyResults(s, rows, dir.string(), &out, &why)) state.SkipWithError(why.c_str());
    timer.Stop();
  }
  std::filesystem::remove_all(dir);
}

// What rank 0 does with each result that arrives: parse its line (the journal then writes it).
void BM_StudyParseResult(benchmark::State& state) {
  const std::string line = SerializeTaskResult(RunStudyTask(ShortSweepStudy(1), 0));
  Timer timer(state);
  for (auto _ : state) {
    timer.Start();
    TaskResult r;
    if (!ParseTaskResult(line, &r)) state.SkipWithError("parse");
    benchmark::DoNotOptimize(r.numbers.data());
    timer.Stop();
  }
  state.counters["line_bytes"] = static_cast<double>(line.size());
}

}  // namespace

void RegisterStudyBenchmarks() {
  benchmark::RegisterBenchmark("Study/parse_result", BM_StudyParseResult)
      ->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(2000);
  benchmark::RegisterBenchmark("Study/journal_append", BM_StudyJournalAppend)
      ->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(256);
  benchmark::RegisterBenchmark("Study/write_results", BM_StudyWriteResults)
      ->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(8);
  benchmark::RegisterBenchmark("Study/direct_sweep", BM_StudyDirectSweep)->Unit(benchmark::kMillisecond)
      ->UseManualTime()->Iterations(64);
  benchmark::RegisterBenchmark("Study/task_call", BM_StudyTaskCall)->Unit(benchmark::kMillisecond)
      ->UseManualTime()->Iterations(64);
  benchmark::RegisterBenchmark("Study/engine_per_task", BM_StudyEngineOneThread)
      ->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(2);
}

}  // namespace rubid::bench
