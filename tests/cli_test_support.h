// Helpers shared by the tests that run the rubid program or write real files: a file's bytes,
// temporary folders removed when the test program ends, and a shell command run in a folder
// with its stdout and stderr kept apart.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace rubid::test {

inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

// A fresh folder PREFIX NAME _PID under the system's temporary folder, removed at exit.
inline std::filesystem::path TempDir(const std::string& prefix, const std::string& name) {
  struct Folders {
    std::vector<std::filesystem::path> made;
    ~Folders() {
      std::error_code ec;
      for (const auto& d : made) std::filesystem::remove_all(d, ec);
    }
  };
  static Folders folders;
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / (prefix + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  folders.made.push_back(d);
  return d;
}

struct ShellRun {
  int code;
  std::string out, err;
};

// sh: cd DIR && COMMAND, its stdout and stderr into DIR/.out and DIR/.err, read back.
inline ShellRun RunIn(const std::filesystem::path& dir, const std::string& command) {
  const std::string cmd = "cd '" + dir.string() + "' && " + command + " > .out 2> .err";
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, Slurp(dir / ".out"), Slurp(dir / ".err")};
}

}  // namespace rubid::test
