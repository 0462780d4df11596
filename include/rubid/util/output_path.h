// What an output path names, decided once for every writer of rubid (CSV, stores, result.json,
// fit.h5, the report), so that no write destroys it: "-" is standard output, and /dev/stdout,
// /dev/fd/N, /proc/self/fd/N the descriptor they name; a symbolic link is followed (chains too)
// and its target is what gets replaced; a character device, FIFO or socket is opened and
// written, never renamed over; a folder or a block device is refused.
#pragma once

#include <functional>
#include <iosfwd>
#include <streambuf>
#include <string>

namespace rubid {

enum class OutputKind {
  kFile,    // a regular file, or none yet: replaced through a temporary and a rename
  kDescriptor,  // "-" (1), /dev/stdout (1), /dev/fd/N: an open descriptor, written as it is
  kStream,  // a character device (/dev/null), FIFO or socket: opened and written in place
};

struct OutputTarget {
  OutputKind kind = OutputKind::kFile;
  std::string given;  // the path as the user gave it (for messages)
  std::string path;   // kFile, kStream: the path with every symbolic link resolved
  int fd = -1;        // kDescriptor: the descriptor
  bool exists = false;  // kFile: a file is there already (it keeps its permissions)
};

// Resolves path. False, with error naming it and the reason, for an empty path, a folder (also
// through a link), a block device, a chain of links that loops or is over 40 long.
bool ResolveOutput(const std::string& path, OutputTarget* target, std::string* error);

// Checks an output path before any work starts: creates its folder when missing and relative
// (out/sweep.csv), refuses a missing absolute folder, a folder given as the file, a folder that
// cannot be written and an empty path (false, error starting with the path). "-" (standard
// output), a device, FIFO or socket is accepted (written in place); a link is checked where it
// ends.
bool PrepareOutputPath(const std::string& path, std::string* error);

// A descriptor open for writing a stream target (kDescriptor: its own, not to be closed; a
// socket is connected to). -1 with error naming the path when it cannot be opened.
int OpenStreamOutput(const OutputTarget& target, std::string* error);

// Writes write(os) straight to a stream target (no temporary: a reader of a FIFO gets the bytes
// as they come). False with error naming the path and the system's reason on a failed write.
bool WriteStreamOutput(const OutputTarget& target, const std::function<void(std::ostream&)>& write,
                       std::string* error);

// Copies a finished file's bytes to a stream target: how an HDF5 file, which needs a seekable
// file while it is written, reaches standard output, a FIFO or a device.
bool CopyToStreamOutput(const std::string& from, const OutputTarget& target, std::string* error);

// An output stream buffer over a file descriptor that keeps the errno of the first failed write
// (EFBIG at a file-size limit, ENOSPC on a full disk), for messages that say what happened.
class FdOutputBuffer : public std::streambuf {
 public:
  explicit FdOutputBuffer(int fd) : fd_(fd) { setp(buffer_, buffer_ + sizeof(buffer_)); }
  ~FdOutputBuffer() override { sync(); }
  int error() const { return errno_; }  // 0 while every write succeeded

 protected:
  int_type overflow(int_type c) override;
  std::streamsize xsputn(const char* s, std::streamsize n) override;
  int sync() override;

 private:
  bool WriteAll(const char* s, size_t n);
  int fd_;
  int errno_ = 0;
  char buffer_[1 << 16];
};

}  // namespace rubid
