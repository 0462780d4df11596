#include "rubid/util/atomic_write.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace rubid {
namespace fs = std::filesystem;

namespace {
std::string Prefix(const fs::path& target) { return ".~" + target.filename().string() + "."; }
}  // namespace

TemporaryFile::TemporaryFile(const std::string& target) : target_(target) {
  // pid and a counter keep concurrent writers (threads, processes) off each other's temporary.
  static std::atomic<unsigned> counter{0};
  const fs::path t(target);
  path_ = (t.parent_path() / (Prefix(t) + std::to_string(getpid()) + "." +
                              std::to_string(counter++))).string();
}

TemporaryFile::~TemporaryFile() {
  if (committed_) return;
  std::error_code ec;
  fs::remove(path_, ec);
}

bool TemporaryFile::Commit(std::string* error) {
  // On disk before the rename, so that a crash of the machine cannot leave an empty target.
  if (const int fd = ::open(path_.c_str(), O_RDONLY); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  std::error_code ec;
  fs::rename(path_, target_, ec);
  if (ec) {
    if (error) *error = "cannot replace " + target_ + " (temporary " + path_ + "): " + ec.message();
    return false;
  }
  committed_ = true;
  RemoveStaleTemporaries(target_);
  return true;
}

void RemoveStaleTemporaries(const std::string& target) {
  const fs::path t(target);
  const std::string prefix = Prefix(t);
  const fs::path folder = t.parent_path().empty() ? fs::path(".") : t.parent_path();
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string pid = name.substr(prefix.size(), name.find('.', prefix.size()) - prefix.size());
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos)
      continue;
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) {
      std::error_code rm;
      fs::remove(entry.path(), rm);
    }
  }
}

bool WriteFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write,
                     std::string* error) {
  TemporaryFile tmp(path);
  {
    std::ofstream os(tmp.path(), std::ios::binary);
    if (!os) {
      if (error) *error = "cannot write " + path + " (temporary " + tmp.path() + "): " +
                          std::strerror(errno);
      return false;
    }
    write(os);
    os.flush();
    os.close();
    if (!os) {
      if (error) *error = "write to " + path + " failed (disk full?)";
      return false;
    }
  }
  return tmp.Commit(error);
}

bool WriteFileAtomic(const std::string& path, std::string_view content, std::string* error) {
  return WriteFileAtomic(
      path,
      [&](std::ostream& os) { os.write(content.data(), static_cast<std::streamsize>(content.size())); },
      error);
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
