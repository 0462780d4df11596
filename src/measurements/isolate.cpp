#include "isolate.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <sstream>
#include <thread>

namespace rubid {
namespace {
constexpr int kCleanFailure = 42;  // the child's exit code for a read that failed with an error
}

bool ProbeInChild(const std::function<void()>& body, double timeout_s, std::string* error) {
  const pid_t pid = ::fork();
  if (pid < 0) return true;
  if (pid == 0) {
    // Default actions, so that a crash in an uninstrumented library ends the child by its signal
    // rather than in a sanitizer's or fuzzer's handler.
    for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::signal(sig, SIG_DFL);
    int code = 0;
    try {
      body();
    } catch (...) {
      code = kCleanFailure;
    }
    ::_exit(code);
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto wait = std::chrono::microseconds(50);
  int status = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return true;  // reaped elsewhere: nothing to learn
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      std::ostringstream s;
      s << "reading it did not finish within " << timeout_s
        << " s (the HDF5 library loops on some damaged files): not read";
      *error = s.str();
      return false;
    }
    std::this_thread::sleep_for(wait);
    wait = std::min(wait * 2, std::chrono::microseconds(20000));
  }
  if (WIFEXITED(status) && (WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == kCleanFailure))
    return true;
  std::ostringstream s;
  if (WIFSIGNALED(status)) {
    s << "the HDF5 library crashed reading it (signal " << WTERMSIG(status) << ", "
      << ::strsignal(WTERMSIG(status)) << "): the file is damaged; not read";
  } else {
    s << "reading it ended abnormally (exit code " << WEXITSTATUS(status)
      << "): the file is damaged, or this is a bug in rubid; not read";
  }
  *error = s.str();
  return false;
}

}  // namespace rubid
