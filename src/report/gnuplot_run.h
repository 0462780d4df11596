// Running gnuplot: a private temporary folder for its script and data, and a child process
// whose output goes to a log file (read back for the error message when it fails).
#pragma once

#include <string>
#include <vector>

namespace rubid::report_internal {

// A private temporary folder, removed with everything in it when it goes out of scope.
// path() is empty when it could not be created (errno says why).
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Runs program (a path) with args, stdin from /dev/null, stdout and stderr into log; returns
// its exit status, or -1 (error says why) when it could not start or was killed.
int RunProgram(const std::string& program, const std::vector<std::string>& args,
               const std::string& log, std::string* error);

}  // namespace rubid::report_internal
