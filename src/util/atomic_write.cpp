#include "rubid/util/atomic_write.h"

#include <fcntl.h>
#include <sys/stat.h>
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

// What a failed write leaves: the previous file, or nothing.
std::string Kept(const OutputTarget& t) {
  return t.exists ? "; " + t.given + " is unchanged" : "; nothing was written";
}

// The old file's permissions for its replacement (a script stays executable, a private file
// private), as the file itself would have kept them had it been rewritten in place.
void KeepMode(const OutputTarget& t, const std::string& temporary) {
  struct stat st {};
  if (t.exists && ::stat(t.path.c_str(), &st) == 0) ::chmod(temporary.c_str(), st.st_mode & 07777);
}
}  // namespace

TemporaryFile::TemporaryFile(const std::string& target, bool binary) : binary_(binary) {
  // pid and a counter keep concurrent writers (threads, processes) off each other's temporary.
  static std::atomic<unsigned> counter{0};
  const std::string unique = std::to_string(getpid()) + "." + std::to_string(counter++);
  if (!ResolveOutput(target, &target_, &error_)) target_.path = target;
  if (target_.kind == OutputKind::kFile) {
    const fs::path t(target_.path);
    path_ = (t.parent_path() / (Prefix(t) + unique)).string();
  } else {
    std::error_code ec;
    const fs::path dir = fs::temp_directory_path(ec);
    const std::string name = target_.kind == OutputKind::kDescriptor
                                 ? "fd" + std::to_string(target_.fd)
                                 : fs::path(target_.path).filename().string();
    path_ = ((ec ? fs::path("/tmp") : dir) / ("rubid-" + name + "." + unique)).string();
  }
}

TemporaryFile::~TemporaryFile() {
  if (committed_) return;
  std::error_code ec;
  fs::remove(path_, ec);
}

bool TemporaryFile::Ready(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!error_.empty()) return fail(error_);
  if (binary_ && target_.kind == OutputKind::kDescriptor && ::isatty(target_.fd)) {
    return fail((target_.given == "-" ? "-: standard output" : target_.given) +
                " is a terminal, and this output is binary (HDF5): redirect it (> FILE, | CMD) "
                "or give a file name");
  }
  if (target_.kind != OutputKind::kFile) return true;
  const fs::path folder = fs::path(target_.path).parent_path();
  std::error_code ec;
  if (!folder.empty() && !fs::is_directory(folder, ec)) {
    return fail("cannot write " + target_.given + ": the folder " + folder.string() +
                " does not exist");
  }
  return true;
}

bool TemporaryFile::Commit(std::string* error) {
  if (!Ready(error)) return false;
  if (target_.kind != OutputKind::kFile) {
    // A stream is never renamed over: the finished file's bytes are copied into it.
    if (!CopyToStreamOutput(path_, target_, error)) return false;
    std::error_code ec;
    fs::remove(path_, ec);
    committed_ = true;
    return true;
  }
  KeepMode(target_, path_);
  // On disk before the rename, so that a crash of the machine cannot leave an empty target.
  if (const int fd = ::open(path_.c_str(), O_RDONLY); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  std::error_code ec;
  fs::rename(path_, target_.path, ec);
  if (ec) {
    if (error) *error = "cannot replace " + target_.given + " (temporary " + path_ + "): " +
                        ec.message() + Kept(target_);
    return false;
  }
  committed_ = true;
  RemoveStaleTemporaries(target_.path);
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
  OutputTarget target;
  if (!ResolveOutput(path, &target, error)) return false;
  if (target.kind != OutputKind::kFile) return WriteStreamOutput(target, write, error);
  TemporaryFile tmp(path);
  if (!tmp.Ready(error)) return false;
  const int fd = ::open(tmp.path().c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    if (error) *error = "cannot write " + path + " (temporary " + tmp.path() + "): " +
                        std::strerror(errno) + Kept(target);
    return false;
  }
  int failure = 0;
  {
    // Closed after the buffer's last flush, also when write throws.
    struct Closer {
      int fd, *failure;
      ~Closer() { if (::close(fd) != 0 && *failure == 0) *failure = errno; }
    } closer{fd, &failure};
    FdOutputBuffer buffer(fd);
    std::ostream os(&buffer);
    write(os);
    os.flush();
    failure = buffer.error() ? buffer.error() : (os ? 0 : EIO);
  }
  if (failure != 0) {
    if (error) *error = "write to " + path + " failed: " + std::strerror(failure) + Kept(target);
    return false;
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
