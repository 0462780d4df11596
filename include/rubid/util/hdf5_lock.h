// One lock for every HDF5 call of the process. Debian's HDF5 is built thread-safe: a global
// lock inside the library. The store reader forks a child to probe a file (isolate.h); a fork
// while another thread holds HDF5's lock leaves the child waiting for it forever (only the
// forking thread exists in the child). rubid holds this lock around its HDF5 work and around
// the fork, so no other thread is inside HDF5 then. Code that calls HDF5 itself in threads of
// a process that reads stores should hold it too.
#pragma once

#include <mutex>

namespace rubid {

std::recursive_mutex& Hdf5Lock();

}  // namespace rubid
