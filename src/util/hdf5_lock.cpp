#include "rubid/util/hdf5_lock.h"

namespace rubid {

std::recursive_mutex& Hdf5Lock() {
  static std::recursive_mutex lock;
  return lock;
}

}  // namespace rubid
