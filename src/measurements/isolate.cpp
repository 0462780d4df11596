#include "isolate.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <sstream>

namespace rubid {
namespace {
constexpr int kCleanFailure = 42;  // the child's exit code for a read that failed with an error

// Forks under fork_lock with a pipe whose write end only the child keeps: the pipe's hang-up
// says the child has ended, without polling waitpid. -1 when fork failed.
pid_t ForkWithExitPipe(std::recursive_mutex* fork_lock, int* read_end) {
  std::unique_lock<std::recursive_mutex> lock;
  if (fork_lock) lock = std::unique_lock<std::recursive_mutex>(*fork_lock);
  int fds[2] = {-1, -1};
  if (::pipe2(fds, O_CLOEXEC) != 0) fds[0] = fds[1] = -1;
  const pid_t pid = ::fork();
  if (pid == 0 && lock.owns_lock()) lock.release();  // the child's copy stays as it was forked
  if (pid != 0 && fds[1] >= 0) ::close(fds[1]);  // parent (or fork failed)
  if (pid < 0 && fds[0] >= 0) ::close(fds[0]);
  *read_end = pid < 0 ? -1 : fds[0];
  return pid;
}

// Waits for the child's end (its pipe's hang-up) or the deadline. True when it ended in time.
bool WaitForExitPipe(int read_end, double timeout_s) {
  if (read_end < 0) return true;  // no pipe: waitpid below waits
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    const double left =
        timeout_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (left <= 0) return false;
    pollfd p{read_end, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min(left * 1e3 + 1, 6e5)));
    if (r > 0) return true;  // hang-up: every write end closed, the child has exited
    if (r < 0 && errno != EINTR) return true;
  }
}

std::string DescribeAbnormalEnd(int status) {
  std::ostringstream s;
  if (WIFSIGNALED(status)) {
    s << "the HDF5 library crashed reading it (signal " << WTERMSIG(status) << ", "
      << ::strsignal(WTERMSIG(status)) << "): the file is damaged; not read";
  } else {
    s << "reading it ended abnormally (exit code " << WEXITSTATUS(status)
      << "): the file is damaged, or this is a bug in rubid; not read";
  }
  return s.str();
}
}  // namespace

bool ProbeInChild(const std::function<void()>& body, double timeout_s, std::string* error,
                  std::recursive_mutex* fork_lock) {
  int read_end = -1;
  const pid_t pid = ForkWithExitPipe(fork_lock, &read_end);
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
  const bool in_time = WaitForExitPipe(read_end, timeout_s);
  if (read_end >= 0) ::close(read_end);
  int status = 0;
  if (!in_time) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    std::ostringstream s;
    s << "reading it did not finish within " << timeout_s
      << " s (the HDF5 library loops on some damaged files): not read";
    *error = s.str();
    return false;
  }
  pid_t r;
  while ((r = ::waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
  }
  if (r < 0) return true;  // reaped elsewhere: nothing to learn
  if (WIFEXITED(status) && (WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == kCleanFailure))
    return true;
  *error = DescribeAbnormalEnd(status);
  return false;
}

}  // namespace rubid
