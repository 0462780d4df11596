// The MPI engine (compiled only with RUBID_MPI). Rank 0 dispatches: its main thread answers
// each worker's request with the next task index (dynamic scheduling) and journals the results
// it receives; it polls (MPI_Iprobe, then a 100 us sleep) instead of a blocking receive, which
// in Open MPI spins a core. Besides, rank 0 computes tasks in options.threads threads from the
// same counter, so that rank 0's core is not idle; only the main thread calls MPI (FUNNELED).
#include <mpi.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>

#include "collector.h"
#include "rubid/study/run.h"

namespace rubid {
namespace {

constexpr int kResultTag = 1;  // worker -> 0: the last result (empty: the first request)
constexpr int kTaskTag = 2;    // 0 -> worker: the next task index, -1 = stop

// Every rank read the same Study: the task index is all that travels out, the exact text of
// the result all that travels back.
void Worker(const Study& study) {
  std::string out;
  for (;;) {
    MPI_Send(out.data(), static_cast<int>(out.size()), MPI_CHAR, 0, kResultTag, MPI_COMM_WORLD);
    int index = -1;
    MPI_Recv(&index, 1, MPI_INT, 0, kTaskTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (index < 0) return;
    out = SerializeTaskResult(RunStudyTask(study, index));
  }
}

// Rank 0's dispatch loop, until every worker was told to stop.
bool Dispatch(int workers, const std::function<int()>& take, study_internal::Collector* c,
              std::string* error) {
  bool ok = true;
  while (workers > 0) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, kResultTag, MPI_COMM_WORLD, &flag, &st);
    if (!flag) {
      if (ok) ok = c->Drain(0, error);
      std::this_thread::sleep_for(std::chrono::microseconds(100));
      continue;
    }
    int n = 0;
    MPI_Get_count(&st, MPI_CHAR, &n);
    std::string buf(static_cast<size_t>(n), '\0');
    MPI_Recv(buf.data(), n, MPI_CHAR, st.MPI_SOURCE, kResultTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    // The next index goes out first: the worker computes while rank 0 journals.
    int index = ok ? take() : -1;
    MPI_Send(&index, 1, MPI_INT, st.MPI_SOURCE, kTaskTag, MPI_COMM_WORLD);
    if (index < 0) --workers;
    if (n > 0) {
      TaskResult r;
      if (!ParseTaskResult(buf, &r)) {
        *error = "rank " + std::to_string(st.MPI_SOURCE) + " sent a damaged result";
        ok = false;
      } else {
        c->Push(std::move(r));
      }
    }
  }
  return ok;
}

}  // namespace

bool StudyMpiBuilt() { return true; }

bool RunStudyMpi(const Study& study, const std::string& dir, const StudyRunOptions& options,
                 StudyOutcome* outcome, std::string* error) {
  if (!options.IsValid(error)) return false;
  int provided = 0, rank = 0, size = 1;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  outcome->ranks = size;
  outcome->total = static_cast<int>(study.tasks.size());
  // Every rank read the study file itself: all must have the same task list.
  unsigned long long hash = study.hash, hash0 = hash;
  MPI_Bcast(&hash0, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  int mine = hash0 == hash ? 1 : 0, all = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (!all) {
    *error = "rank " + std::to_string(rank) + ": the ranks read different task lists (is " +
             study.source + " the same file on every node?)";
    MPI_Finalize();
    return false;
  }
  study_internal::Collector collector(study, options);
  std::vector<int> todo;
  int opened = 1;
  if (rank == 0) opened = collector.Open(dir, &todo, error) ? 1 : 0;
  MPI_Bcast(&opened, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (!opened) {
    if (rank != 0) *error = "rank 0 could not open the study's folder";
    MPI_Finalize();
    return false;
  }
  bool ok = true;
  if (rank != 0) {
    Worker(study);
  } else {
    std::atomic<size_t> next{0};
    auto take = [&]() -> int {
      const size_t i = next++;
      return i < todo.size() ? todo[i] : -1;
    };
    std::vector<std::thread> local;
    const int threads = size == 1 ? std::max(1, options.threads) : options.threads;
    for (int t = 0; t < threads; ++t) {
      local.emplace_back([&] {
        for (int i; (i = take()) >= 0;) collector.Push(RunStudyTask(study, i));
      });
    }
    ok = Dispatch(size - 1, take, &collector, error);
    while (ok && !collector.Complete()) ok = collector.Drain(0.2, error);
    for (auto& t : local) t.join();
    if (ok) ok = collector.Finish(outcome, error);
  }
  int good = ok ? 1 : 0;
  MPI_Bcast(&good, 1, MPI_INT, 0, MPI_COMM_WORLD);
  int failed = outcome->failed;
  MPI_Bcast(&failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
  outcome->failed = failed;
  MPI_Finalize();
  if (!good && rank != 0) *error = "rank 0 failed";
  return good != 0;
}

}  // namespace rubid
