#include "collector.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <ostream>
#include <sstream>

#include "rubid/util/atomic_write.h"

namespace rubid::study_internal {
namespace {

std::string Header(const Study& s) {
  return "rubid-study-checkpoint 1 " + HashHex(s.hash) + " " + std::to_string(s.tasks.size()) + "\n";
}

bool WriteAll(int fd, const std::string& s) {
  size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::write(fd, s.data() + off, s.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    off += static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

Collector::~Collector() {
  if (fd_ >= 0) ::close(fd_);
}

bool Collector::Open(const std::string& dir, std::vector<int>* todo, std::string* error) {
  namespace fs = std::filesystem;
  dir_ = dir;
  journal_ = (fs::path(dir) / "checkpoint").string();
  results_.assign(study_.tasks.size(), std::nullopt);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) {
    *error = "-o " + dir + ": cannot create the output folder" + (ec ? ": " + ec.message() : "");
    return false;
  }
  std::string text, why;
  size_t good = 0;  // bytes of the journal up to its last complete line
  if (fs::exists(journal_, ec)) {
    if (!ReadWholeFile(journal_, &text, &why)) {
      *error = why;
      return false;
    }
    const std::string head = Header(study_);
    if (text.size() >= head.size() || text.find('\n') != std::string::npos) {
      const std::string got = text.substr(0, text.find('\n') + 1);
      if (got != head) {
        *error = journal_ + ": a checkpoint of another task list (" + got.substr(0, got.size() - 1) +
                 "; this study: " + head.substr(0, head.size() - 1) + "): " + study_.source +
                 " changed since it was written; give another -o folder, or remove " + journal_ +
                 " to start again";
        return false;
      }
      good = head.size();
      for (size_t at = good, nl; (nl = text.find('\n', at)) != std::string::npos; at = nl + 1) {
        TaskResult r;
        if (!ParseTaskResult(text.substr(at, nl - at), &r) || r.index < 0 ||
            r.index >= static_cast<int>(results_.size()))
          break;  // a torn write: what follows was never acknowledged
        if (!results_[r.index]) {
          ++done_;
          failed_ += r.ok ? 0 : 1;
          results_[r.index] = std::move(r);
        }
        good = nl + 1;
      }
    }
  }
  resumed_ = done_;
  fd_ = ::open(journal_.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0 || ::ftruncate(fd_, static_cast<off_t>(good)) != 0 ||
      ::lseek(fd_, 0, SEEK_END) < 0 || (good == 0 && !WriteAll(fd_, Header(study_))) ||
      ::fsync(fd_) != 0) {
    *error = journal_ + ": cannot write the checkpoint: " + std::strerror(errno);
    return false;
  }
  todo->clear();
  for (size_t i = 0; i < results_.size(); ++i) {
    if (!results_[i]) todo->push_back(static_cast<int>(i));
  }
  return true;
}

void Collector::Push(TaskResult r) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(std::move(r));
  }
  cv_.notify_one();
}

bool Collector::Drain(double wait_s, std::string* error) {
  std::vector<TaskResult> got;
  {
    std::unique_lock<std::mutex> lock(mu_);
    if (queue_.empty() && wait_s > 0)
      cv_.wait_for(lock, std::chrono::duration<double>(wait_s), [this] { return !queue_.empty(); });
    got.swap(queue_);
  }
  if (!got.empty()) {
    std::string lines;
    for (const auto& r : got) lines += SerializeTaskResult(r) + "\n";
    if (!WriteAll(fd_, lines) || ::fdatasync(fd_) != 0) {
      *error = journal_ + ": cannot append to the checkpoint: " + std::strerror(errno);
      return false;
    }
    for (auto& r : got) {
      if (results_[r.index]) continue;
      ++done_;
      failed_ += r.ok ? 0 : 1;
      results_[r.index] = std::move(r);
    }
  }
  Progress(false);
  return true;
}

bool Collector::Complete() const { return done_ == static_cast<int>(results_.size()); }

void Collector::Progress(bool last) {
  if (!options_.progress) return;
  const auto now = std::chrono::steady_clock::now();
  if (!last && std::chrono::duration<double>(now - last_print_).count() < options_.progress_interval_s) return;
  last_print_ = now;
  const double s = std::chrono::duration<double>(now - t0_).count();
  const int ran = done_ - resumed_, total = static_cast<int>(results_.size());
  std::ostringstream line;
  line.precision(3);
  line << "rubid study: " << done_ << "/" << total << " done, " << failed_ << " failed";
  if (ran > 0 && s > 0) {
    const double rate = ran / s;
    line << ", " << rate << " tasks/s";
    if (!last) line << ", " << static_cast<long>(std::ceil((total - done_) / rate)) << " s left";
  }
  line << ", " << static_cast<long>(s) << " s\n";
  *options_.progress << line.str() << std::flush;
}

bool Collector::Finish(StudyOutcome* outcome, std::string* error) {
  Progress(true);
  std::vector<TaskResult> rows;
  for (auto& r : results_) rows.push_back(*r);
  outcome->total = static_cast<int>(rows.size());
  outcome->resumed = resumed_;
  outcome->failed = failed_;
  return WriteStudyResults(study_, rows, dir_, outcome, error);
}

}  // namespace rubid::study_internal
