#include "rubid/util/output_path.h"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <ostream>

namespace rubid {
namespace fs = std::filesystem;

namespace {

constexpr int kMaxLinks = 40;  // as Linux's own limit on links followed in one lookup

std::string Via(const OutputTarget& t) {
  return t.path == t.given ? t.given : t.given + " (-> " + t.path + ")";
}

// A Unix socket cannot be open()ed (ENXIO): a stream socket listening there is connected to.
int ConnectSocket(const std::string& path) {
  sockaddr_un addr{};
  if (path.size() >= sizeof(addr.sun_path)) {
    errno = ENAMETOOLONG;
    return -1;
  }
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const int e = errno;
    ::close(fd);
    errno = e;
    return -1;
  }
  return fd;
}

// N for /dev/fd/N, /proc/self/fd/N or /proc/PID/fd/N of this process; else -1.
int DescriptorOf(const std::string& p) {
  std::string rest;
  for (const std::string& prefix : {std::string("/dev/fd/"), std::string("/proc/self/fd/"),
                                   "/proc/" + std::to_string(::getpid()) + "/fd/"}) {
    if (p.size() > prefix.size() && p.compare(0, prefix.size(), prefix) == 0) {
      rest = p.substr(prefix.size());
    }
  }
  if (rest.empty() || rest.size() > 6 || rest.find_first_not_of("0123456789") != std::string::npos)
    return -1;
  return std::stoi(rest);
}

}  // namespace

bool ResolveOutput(const std::string& path, OutputTarget* t, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  *t = OutputTarget{};
  t->given = path;
  if (path.empty()) return fail("empty output path");
  if (path == "-") {
    t->kind = OutputKind::kDescriptor;
    t->path = "-";
    t->fd = 1;
    return true;
  }
  if (path.back() == '/') return fail(path + " names a folder; give a file name");
  // Follow the links one by one (a relative one is relative to its own folder), so that the
  // file replaced is the one the chain ends at, even when it does not exist yet.
  fs::path p(path);
  std::error_code ec;
  for (int n = 0; fs::is_symlink(fs::symlink_status(p, ec)); ++n) {
    // /dev/stdout ends at /proc/self/fd/1, whose "target" is the pipe or the file the shell
    // opened: the descriptor itself is written (at its offset, as `>>` asks).
    if (const int fd = DescriptorOf(p.string()); fd >= 0) {
      t->kind = OutputKind::kDescriptor;
      t->path = p.string();
      t->fd = fd;
      return true;
    }
    if (n == kMaxLinks) {
      return fail(path + ": more than " + std::to_string(kMaxLinks) +
                  " symbolic links in a row (a loop?)");
    }
    const fs::path next = fs::read_symlink(p, ec);
    if (ec) return fail(path + ": cannot read the symbolic link " + p.string() + ": " + ec.message());
    p = next.is_absolute() ? next : p.parent_path() / next;
  }
  t->path = p.string();
  struct stat st {};
  if (::stat(t->path.c_str(), &st) != 0) {
    if (errno == ENOENT) return true;  // a new file (its folder is checked when it is made)
    if (errno == ENOTDIR) {
      return fail("cannot write " + Via(*t) + ": " + p.parent_path().string() + " is not a folder");
    }
    return fail("cannot write " + Via(*t) + ": " + std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) return fail(Via(*t) + " is a folder; give a file name");
  if (S_ISBLK(st.st_mode)) {
    return fail(Via(*t) + " is a block device (a disk); rubid does not write to disks directly");
  }
  if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode)) {
    t->kind = OutputKind::kStream;
    return true;
  }
  t->exists = true;
  return true;
}

bool PrepareOutputPath(const std::string& path, std::string* error) {
  OutputTarget out;
  if (!ResolveOutput(path, &out, error)) return false;
  if (out.kind == OutputKind::kDescriptor) return true;
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  if (out.kind == OutputKind::kStream) {
    if (::access(out.path.c_str(), W_OK) != 0) return fail(std::string("cannot write: ") + std::strerror(errno));
    return true;
  }
  // The folder of the file a link ends at is the one written in.
  const fs::path target(out.path);
  std::error_code ec;
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  if (!fs::exists(folder, ec)) {
    // A relative folder is made (as `-o out/sweep.csv`); a missing absolute one is more likely a
    // typo or a disk that is not mounted, and writing there could fill the wrong file system.
    if (folder.is_absolute()) return fail("the folder " + folder.string() + " does not exist (create it first)");
    fs::create_directories(folder, ec);
    if (ec) return fail("cannot create the folder " + folder.string() + ": " + ec.message());
  }
  if (!fs::is_directory(folder, ec)) return fail(folder.string() + " is not a folder");
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    return fail("cannot write in the folder " + folder.string() + ": " + std::strerror(errno));
  }
  return true;
}

int OpenStreamOutput(const OutputTarget& t, std::string* error) {
  if (t.kind == OutputKind::kDescriptor) {
    std::cout.flush();  // whatever the program printed before comes first
    std::fflush(stdout);
    if (::fcntl(t.fd, F_GETFL) < 0) {
      if (error) *error = "cannot write " + t.given + ": descriptor " + std::to_string(t.fd) +
                          " is not open";
      return -1;
    }
    return t.fd;
  }
  // No O_CREAT, no O_TRUNC: a device or FIFO is written as it is.
  int fd = ::open(t.path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0 && errno == ENXIO) fd = ConnectSocket(t.path);
  if (fd < 0 && error) *error = "cannot open " + Via(t) + " for writing: " + std::strerror(errno);
  return fd;
}

bool WriteStreamOutput(const OutputTarget& t, const std::function<void(std::ostream&)>& write,
                       std::string* error) {
  const int fd = OpenStreamOutput(t, error);
  if (fd < 0) return false;
  struct Close {
    int fd;
    bool own;
    ~Close() { if (own) ::close(fd); }
  } closer{fd, t.kind != OutputKind::kDescriptor};
  FdOutputBuffer buffer(fd);
  std::ostream os(&buffer);
  write(os);
  os.flush();
  if (!os || buffer.error() != 0) {
    if (error) {
      *error = "write to " + Via(t) + " failed: " +
               (buffer.error() ? std::strerror(buffer.error()) : "the writer stopped");
    }
    return false;
  }
  return true;
}

bool CopyToStreamOutput(const std::string& from, const OutputTarget& t, std::string* error) {
  const int in = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) {
    if (error) *error = "cannot read " + from + ": " + std::strerror(errno);
    return false;
  }
  bool read_failed = false;
  const bool ok = WriteStreamOutput(t, [&](std::ostream& os) {
    char chunk[1 << 16];
    for (ssize_t n; (n = ::read(in, chunk, sizeof(chunk))) != 0;) {
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        read_failed = true;
        break;
      }
      os.write(chunk, n);
      if (!os) break;
    }
  }, error);
  ::close(in);
  if (ok && read_failed) {
    if (error) *error = "cannot read " + from + " (for " + t.given + ")";
    return false;
  }
  return ok;
}

bool FdOutputBuffer::WriteAll(const char* s, size_t n) {
  if (errno_ != 0) return false;
  while (n > 0) {
    const ssize_t w = ::write(fd_, s, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      errno_ = w < 0 ? errno : EIO;
      return false;
    }
    s += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

int FdOutputBuffer::sync() {
  const bool ok = WriteAll(pbase(), static_cast<size_t>(pptr() - pbase()));
  setp(buffer_, buffer_ + sizeof(buffer_));
  return ok ? 0 : -1;
}

FdOutputBuffer::int_type FdOutputBuffer::overflow(int_type c) {
  if (sync() != 0) return traits_type::eof();
  if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
  *pptr() = traits_type::to_char_type(c);
  pbump(1);
  return c;
}

std::streamsize FdOutputBuffer::xsputn(const char* s, std::streamsize n) {
  if (n <= epptr() - pptr()) {
    std::memcpy(pptr(), s, static_cast<size_t>(n));
    pbump(static_cast<int>(n));
    return n;
  }
  if (sync() != 0 || !WriteAll(s, static_cast<size_t>(n))) return 0;
  return n;
}

}  // namespace rubid
