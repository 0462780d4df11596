// Whole-file writes that never leave partial output: a temporary file in the target's folder
// (same file system, so the rename is atomic), flushed to disk and renamed over the target on
// success. Every writer of rubid (CSV, stores, result.json, fit.h5, the report) goes through it.
// What the path names is resolved first (rubid/util/output_path.h): a symbolic link is followed
// and its target replaced; "-" (standard output), a character device, FIFO or socket is written
// in place, never renamed over; a folder is refused.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>

#include "rubid/util/output_path.h"

namespace rubid {

// The temporary ".~NAME.PID.N" next to a target (next to the file a link ends at), removed on
// destruction unless committed. A killed process leaves its temporary; the next successful
// commit to the same target removes those whose process is gone (the PID in the name). For a
// stream target ("-", a device, a FIFO: HDF5 needs a seekable file) the temporary is in the
// system's temporary folder and Commit copies its bytes to the target.
class TemporaryFile {
 public:
  // binary: refuse standard output when it is a terminal (an HDF5 file there helps nobody).
  explicit TemporaryFile(const std::string& target, bool binary = true);
  ~TemporaryFile();
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;

  const std::string& path() const { return path_; }
  // False, with error naming the target, when it cannot be written at all (a folder, a missing
  // folder, binary output to a terminal): check before the work of filling the temporary.
  bool Ready(std::string* error) const;
  // fsync, then rename onto the target (or copy to a stream target); false with error naming
  // the target when it fails.
  bool Commit(std::string* error);

 private:
  OutputTarget target_;
  std::string path_, error_;
  bool binary_ = true;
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
