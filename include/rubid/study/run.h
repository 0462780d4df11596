// Running a study: on threads, or over MPI ranks (built with RUBID_MPI), with a checkpoint
// journal in the output folder so that a killed study resumes, and the results written once,
// in task order, by one writer (docs/studies.md).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "rubid/study/study.h"
#include "rubid/study/task.h"

namespace rubid {

struct StudyRunOptions {
  // Threads engine: worker threads. MPI engine: compute threads of rank 0 besides its
  // dispatcher (0 = rank 0 only dispatches; forced to 1 when there is a single rank).
  int threads = 2;
  std::ostream* progress = nullptr;  // done/total, failures, rate, time left; nullptr: silent
  double progress_interval_s = 1.0;  // s between progress lines
  bool IsValid(std::string* why) const;
};

struct StudyOutcome {
  int total = 0;
  int resumed = 0;  // tasks read back from the checkpoint (not run again)
  int failed = 0;
  int ranks = 1;    // MPI ranks that took part (1 for threads)
  std::string results_h5, results_csv;
};

// DIR/checkpoint, DIR/results.h5, DIR/results.csv. False with error on a problem with the
// folder or the checkpoint (one of another task list is refused); failed tasks are not errors
// (outcome->failed counts them).
bool RunStudyThreads(const Study& study, const std::string& dir, const StudyRunOptions& options,
                     StudyOutcome* outcome, std::string* error);

// Whether this rubid was built with the MPI engine, and whether the process was started by an
// MPI launcher (mpirun, mpiexec, srun: their environment variables).
bool StudyMpiBuilt();
bool LaunchedByMpi();
// Every rank calls it (MPI_Init to MPI_Finalize inside); rank 0 hands out task indices on
// request and writes the files, the others compute. On ranks other than 0, outcome->total is
// set and the files are not written. False where built without MPI.
bool RunStudyMpi(const Study& study, const std::string& dir, const StudyRunOptions& options,
                 StudyOutcome* outcome, std::string* error);

// The results as written: one row per task in task order; columns are the union of the tasks'
// names in order of first appearance (a failed task's are empty).
bool WriteStudyResults(const Study& study, const std::vector<TaskResult>& results,
                       const std::string& dir, StudyOutcome* outcome, std::string* error);

}  // namespace rubid
