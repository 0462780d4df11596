// Whole-file writes that never leave partial output: a temporary file in the target's folder
// (same file system, so the rename is atomic), flushed to disk and renamed over the target on
// success. Every writer of rubid (CSV, stores, result.json, fit.h5, the report) goes through it.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>

namespace rubid {

// The temporary ".~NAME.PID.N" next to a target, removed on destruction unless committed. A
// killed process leaves its temporary; the next successful commit to the same target removes
// those whose process is gone (the PID in the name).
class TemporaryFile {
 public:
  explicit TemporaryFile(const std::string& target);
  ~TemporaryFile();
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;

  const std::string& path() const { return path_; }
  // fsync, then rename onto the target; false with error naming the target when it fails.
  bool Commit(std::string* error);

 private:
  std::string target_, path_;
  bool committed_ = false;
};

// Temporaries of target left by processes that no longer run.
void RemoveStaleTemporaries(const std::string& target);

// Writes content to path atomically. On failure the target is untouched, the temporary removed,
// and error names the path and the reason.
bool WriteFileAtomic(const std::string& path, std::string_view content, std::string* error);

// The same for a writer that streams: write(os) fills the temporary. An exception from write
// propagates, after the temporary is removed.
bool WriteFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write,
                     std::string* error);

// Reads a whole file; error names the path when it cannot be opened or read.
bool ReadWholeFile(const std::string& path, std::string* content, std::string* error);

}  // namespace rubid
