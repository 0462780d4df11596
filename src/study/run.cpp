// The threads engine: workers take the next task index from an atomic counter (dynamic
// scheduling: tasks differ in cost by 100x), the calling thread journals and reports.
#include <atomic>
#include <cstdlib>
#include <thread>

#include "collector.h"
#include "rubid/study/run.h"

namespace rubid {

bool StudyRunOptions::IsValid(std::string* why) const {
  if (threads < 0 || threads > 1024) {
    if (why) *why = "threads " + std::to_string(threads) + ": must be in [0, 1024]";
    return false;
  }
  if (!(progress_interval_s >= 0)) {
    if (why) *why = "progress_interval_s: must be >= 0";
    return false;
  }
  return true;
}

bool RunStudyThreads(const Study& study, const std::string& dir, const StudyRunOptions& options,
                     StudyOutcome* outcome, std::string* error) {
  if (!options.IsValid(error)) return false;
  study_internal::Collector collector(study, options);
  std::vector<int> todo;
  if (!collector.Open(dir, &todo, error)) return false;
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i; (i = next++) < todo.size();) collector.Push(RunStudyTask(study, todo[i]));
  };
  std::vector<std::thread> pool;
  const size_t n = std::min<size_t>(std::max(1, options.threads), std::max<size_t>(todo.size(), 1));
  for (size_t t = 0; t < n; ++t) pool.emplace_back(worker);
  bool ok = true;
  while (ok && !collector.Complete()) ok = collector.Drain(0.2, error);
  for (auto& t : pool) t.join();
  if (!ok) return false;
  outcome->ranks = 1;
  return collector.Finish(outcome, error);
}

bool LaunchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"}) {
    if (std::getenv(v)) return true;
  }
  // srun without --mpi gives SLURM_PROCID to every task; only a step of several tasks is MPI.
  const char* n = std::getenv("SLURM_NTASKS");
  return std::getenv("SLURM_STEP_ID") && n && std::atoi(n) > 1;
}

#ifndef RUBID_MPI_ENGINE
bool StudyMpiBuilt() { return false; }
bool RunStudyMpi(const Study&, const std::string&, const StudyRunOptions&, StudyOutcome*,
                 std::string* error) {
  *error = "this rubid was built without MPI (configure with -DRUBID_MPI=ON, Debian: libopenmpi-dev)";
  return false;
}
#endif

}  // namespace rubid
