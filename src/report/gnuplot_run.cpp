#include "gnuplot_run.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "rubid/report/plots.h"

extern char** environ;

namespace rubid {
namespace fs = std::filesystem;

bool FindGnuplot(const std::string& program, std::string* path, std::string* error) {
  const std::string hint =
      "the report's figures are drawn by gnuplot; install it (Debian: apt-get install "
      "gnuplot-nox) or name the program with --gnuplot PATH";
  if (program.find('/') != std::string::npos) {
    if (access(program.c_str(), X_OK) == 0 && fs::is_regular_file(program)) {
      *path = program;
      return true;
    }
    if (error) *error = "gnuplot program '" + program + "' does not exist or is not executable: " + hint;
    return false;
  }
  const char* env = std::getenv("PATH");
  std::stringstream dirs(env ? env : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const fs::path p = fs::path(dir.empty() ? "." : dir) / program;
    std::error_code ec;
    if (fs::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0) {
      *path = p.string();
      return true;
    }
  }
  if (error) *error = "gnuplot ('" + program + "') not found on PATH: " + hint;
  return false;
}

namespace report_internal {

TempDir::TempDir() {
  std::string tmpl = (fs::temp_directory_path() / "rubid-report-XXXXXX").string();
  if (mkdtemp(tmpl.data())) path_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  if (!path_.empty()) fs::remove_all(path_, ec);
}

int RunProgram(const std::string& program, const std::vector<std::string>& args,
               const std::string& log, std::string* error) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid;
  const int rc = posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    if (error) *error = "cannot start " + program + ": " + std::strerror(rc);
    return -1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      if (error) *error = "waiting for " + program + ": " + std::strerror(errno);
      return -1;
    }
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (error) *error = program + " was killed by signal " + std::to_string(WTERMSIG(status));
  return -1;
}

}  // namespace report_internal
}  // namespace rubid
