// What both engines share on the writing side: the checkpoint journal (resume, durable appends),
// the results in task order, and the progress line. Compute threads Push results; the one
// writer thread (the main thread, rank 0's dispatcher) Drains them: one write and one fdatasync
// (the data and the file size on disk) for whatever has arrived, so no compute thread waits
// for the disk.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "rubid/study/run.h"

namespace rubid::study_internal {

class Collector {
 public:
  Collector(const Study& study, const StudyRunOptions& options) : study_(study), options_(options) {}
  ~Collector();
  // Creates DIR, reads DIR/checkpoint (refusing one of another task list), truncates a torn
  // last line, opens it for appending. Returns the indices still to run, in task order.
  bool Open(const std::string& dir, std::vector<int>* todo, std::string* error);
  int resumed() const { return resumed_; }

  void Push(TaskResult r);  // any thread
  // Writer thread: journals what has arrived (fsync), prints progress. Waits up to wait_s for
  // something to arrive first. False with error when the journal cannot be written.
  bool Drain(double wait_s, std::string* error);
  bool Complete() const;  // every task has a result (writer thread)
  // Writes results.h5 and results.csv and the final progress line.
  bool Finish(StudyOutcome* outcome, std::string* error);

 private:
  void Progress(bool last);

  const Study& study_;
  const StudyRunOptions& options_;
  std::string dir_, journal_;
  int fd_ = -1;
  std::vector<std::optional<TaskResult>> results_;
  int done_ = 0, failed_ = 0, resumed_ = 0;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<TaskResult> queue_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now(), last_print_ = t0_;
};

}  // namespace rubid::study_internal
