#include "rubid/util/atomic_write.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace rubid {

bool WriteFileAtomic(const std::string& path, std::string_view content, std::string* error) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  // pid and a counter keep concurrent writers (threads, processes) off each other's temporary.
  static std::atomic<unsigned> counter{0};
  const fs::path tmp = target.parent_path() / (".~" + target.filename().string() + "." +
                                               std::to_string(getpid()) + "." +
                                               std::to_string(counter++));
  {
    std::ofstream os(tmp, std::ios::binary);
    if (!os) {
      if (error) *error = "cannot write " + tmp.string() + ": " + std::strerror(errno);
      return false;
    }
    os.write(content.data(), static_cast<std::streamsize>(content.size()));
    os.flush();
    if (!os) {
      os.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      if (error) *error = "write to " + path + " failed (disk full?)";
      return false;
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    if (error) *error = "cannot rename the temporary onto " + path + ": " + ec.message();
    return false;
  }
  return true;
}

bool ReadWholeFile(const std::string& path, std::string* content, std::string* error) {
  std::ifstream is(path, std::ios::binary);
  if (!is) {
    if (error) *error = "cannot open " + path + ": " + std::strerror(errno);
    return false;
  }
  std::ostringstream ss;
  ss << is.rdbuf();
  if (is.bad()) {
    if (error) *error = "cannot read " + path;
    return false;
  }
  *content = ss.str();
  return true;
}

}  // namespace rubid
