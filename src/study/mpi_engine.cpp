// The MPI engine (compiled only with RUBID_MPI). Rank 0 dispatches: its main thread answers
// each worker's request with the next task index (dynamic scheduling) and journals the results
// it receives; it polls (MPI_Iprobe, then a 1 ms sleep) instead of a blocking receive, which
// in Open MPI spins a core. Besides, rank 0 computes tasks in options.threads threads from the
// same counter, so that rank 0's core is not idle; only the main thread calls MPI (FUNNELED).
#include <mpi.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <thread>

#include "collector.h"
#include "rubid/study/run.h"

namespace rubid {
namespace {

constexpr int kResultTag = 1;  // worker -> 0: the last result (empty: the first request)
constexpr int kTaskTag = 2;    // 0 -> worker: the next task index, -1 = stop

// Waits for a request by MPI_Test and short sleeps: a blocking call in Open MPI spins its core,
// which on a shared or oversubscribed node takes it from the ranks that compute.
void WaitPolitely(MPI_Request* request) {
  for (int done = 0;;) {
    MPI_Test(request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
}

// Every rank read the same Study: the task index is all that travels out, the exact text of
// the result all that travels back. Each message to rank 0 (two empty ones to start, then one
// per result) gets one reply: the next index, or -1 when none is left. Two requests in flight
// keep the next index at hand while a task runs, so rank 0 may answer late (it polls every
// millisecond) without a worker waiting; a worker holds at most two tasks (dynamic scheduling).
void Worker(const Study& study) {
  int outstanding = 0;
  std::deque<int> ready;
  auto request = [&](const std::string& payload) {
    MPI_Request r;
    MPI_Isend(payload.data(), static_cast<int>(payload.size()), MPI_CHAR, 0, kResultTag, MPI_COMM_WORLD, &r);
    WaitPolitely(&r);
    ++outstanding;
  };
  auto receive = [&] {
    int index = -1;
    MPI_Request r;
    MPI_Irecv(&index, 1, MPI_INT, 0, kTaskTag, MPI_COMM_WORLD, &r);
    WaitPolitely(&r);
    --outstanding;
    if (index >= 0) ready.push_back(index);
  };
  request("");
  request("");
  for (;;) {
    if (ready.empty()) {
      if (outstanding == 0) return;
      receive();
      continue;
    }
    const int index = ready.front();
    ready.pop_front();
    request(SerializeTaskResult(RunStudyTask(study, index)));
  }
}

// Rank 0's dispatch loop, until every worker is done: both its first requests answered and
// every task it was given returned.
bool Dispatch(int size, const std::function<int()>& take, study_internal::Collector* c,
              std::string* error) {
  bool ok = true;
  std::vector<int> primes(size, 0), assigned(size, 0);
  for (int workers = size - 1; workers > 0;) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, kResultTag, MPI_COMM_WORLD, &flag, &st);
    if (!flag) {
      if (ok) ok = c->Drain(0, error);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    const int src = st.MPI_SOURCE;
    int n = 0;
    MPI_Get_count(&st, MPI_CHAR, &n);
    std::string buf(static_cast<size_t>(n), '\0');
    MPI_Recv(buf.data(), n, MPI_CHAR, src, kResultTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    // The next index goes out first: the worker computes while rank 0 journals.
    const int index = ok ? take() : -1;
    MPI_Send(&index, 1, MPI_INT, src, kTaskTag, MPI_COMM_WORLD);
    if (index >= 0) ++assigned[src];
    if (n == 0) {
      ++primes[src];
    } else {
      --assigned[src];
      TaskResult r;
      if (!ParseTaskResult(buf, &r)) {
        *error = "rank " + std::to_string(src) + " sent a damaged result";
        ok = false;
      } else {
        c->Push(std::move(r));
      }
    }
    if (primes[src] == 2 && assigned[src] == 0) --workers;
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
    ok = Dispatch(size, take, &collector, error);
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
