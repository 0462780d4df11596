// Runs a read once in a child process before it is done for real, so that a library that
// crashes or loops on a damaged file (HDF5 1.10 does, inside calls that cannot return an error)
// costs an error message instead of the program. Private to src/measurements.
#pragma once

#include <functional>
#include <mutex>
#include <string>

namespace rubid {

// Forks; the child runs body (an exception is a clean failure) and exits without running any
// exit handler (so that it cannot flush the parent's open files). True when the child finished,
// with or without an exception: the caller repeats the read itself, with the same result. False
// when it was killed by a signal, ended abnormally (a sanitizer report) or ran past timeout_s
// (then killed): *error says which. Without fork (it failed) the read is not probed: true.
// fork_lock, when given, is held across the fork only (so that no other thread is inside the
// library it guards at that moment), not while the child runs: other threads go on reading.
bool ProbeInChild(const std::function<void()>& body, double timeout_s, std::string* error,
                  std::recursive_mutex* fork_lock = nullptr);

}  // namespace rubid
