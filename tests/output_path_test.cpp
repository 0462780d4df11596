// What an output path names survives the write: "-" is standard output, a link is
// followed (chains too) and its target replaced, a FIFO, socket or character device is written in
// place, a folder is refused, and a write cut short by a file-size limit keeps the old file.
#include "rubid/util/output_path.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <thread>

#include "cli_test_support.h"
#include "rubid/util/atomic_write.h"

namespace {

namespace fs = std::filesystem;

using rubid::test::Slurp;

fs::path TempDir(const std::string& name) { return rubid::test::TempDir("rubid_output_path_", name); }

// Everything a descriptor delivers until its writer closes it.
std::string ReadAll(int fd) {
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<size_t>(n));
  return out;
}

// Files in a folder whose name starts with ".~" or "rubid-" (temporaries).
int Temporaries(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().rfind(".~", 0) == 0;
  return n;
}

// A reader blocked in open() of a FIFO that the code under test failed to open: a writer's open
// lets it through (to EOF), so that a failing test fails instead of hanging.
void Unblock(const fs::path& fifo) {
  const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
  if (fd >= 0) ::close(fd);
}

std::string Content(size_t bytes) {
  std::string s(bytes, 'x');
  for (size_t i = 0; i < bytes; i += 61) s[i] = '\n';
  return s;
}

TEST(OutputPath, DashWritesStandardOutputAndMakesNoFile) {
  const fs::path d = TempDir("dash");
  const fs::path capture = d / "captured";
  const fs::path cwd = fs::current_path();
  fs::current_path(d);
  std::fflush(stdout);
  const int saved = ::dup(1);
  const int fd = ::open(capture.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  ::dup2(fd, 1);
  ::close(fd);
  std::string error;
  const bool ok = rubid::WriteFileAtomic("-", "time_s,x_um\n0,1\n", &error);
  ::dup2(saved, 1);
  ::close(saved);
  fs::current_path(cwd);
  ASSERT_TRUE(ok) << error;
  EXPECT_EQ(Slurp(capture), "time_s,x_um\n0,1\n");
  EXPECT_FALSE(fs::exists(d / "-")) << "a file named '-' was made";
}

TEST(OutputPath, ProcSelfFdWritesTheDescriptor) {
  // /dev/stdout is a link to /proc/self/fd/1: the descriptor is written, not what it points to.
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  rubid::OutputTarget t;
  std::string error;
  const std::string path = "/proc/self/fd/" + std::to_string(p[1]);
  ASSERT_TRUE(rubid::ResolveOutput(path, &t, &error)) << error;
  ASSERT_EQ(t.kind, rubid::OutputKind::kDescriptor);
  EXPECT_EQ(t.fd, p[1]);
  ASSERT_TRUE(rubid::WriteFileAtomic(path, "through the pipe\n", &error)) << error;
  ::close(p[1]);
  EXPECT_EQ(ReadAll(p[0]), "through the pipe\n");
  ::close(p[0]);
}

TEST(OutputPath, BinaryOutputToATerminalIsRefused) {
  // An HDF5 store on a terminal helps nobody: /proc/self/fd/N of a pseudo-terminal stands for a
  // standard output that is one. Text may go there.
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) GTEST_SKIP() << "no pty";
  const int slave = ::open(::ptsname(master), O_RDWR | O_NOCTTY);
  ASSERT_GE(slave, 0);
  const std::string path = "/proc/self/fd/" + std::to_string(slave);
  std::string error;
  {
    rubid::TemporaryFile binary(path);
    EXPECT_FALSE(binary.Ready(&error));
    EXPECT_NE(error.find("is a terminal"), std::string::npos) << error;
    rubid::TemporaryFile text(path, /*binary=*/false);
    EXPECT_TRUE(text.Ready(&error)) << error;
  }
  ::close(slave);
  ::close(master);
}

TEST(OutputPath, SymlinkIsFollowedAndStaysALink) {
  const fs::path d = TempDir("link");
  std::ofstream(d / "target.csv") << "old\n";
  fs::create_symlink("target.csv", d / "link.csv");
  std::string error;
  ASSERT_TRUE(rubid::WriteFileAtomic((d / "link.csv").string(), "new\n", &error)) << error;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(d / "link.csv")));
  EXPECT_EQ(fs::read_symlink(d / "link.csv"), "target.csv");
  EXPECT_EQ(Slurp(d / "target.csv"), "new\n");
  EXPECT_EQ(Temporaries(d), 0);
}

TEST(OutputPath, ChainOfLinksAcrossFoldersReplacesTheLastTarget) {
  // a/l2 -> l1 (relative to a/), a/l1 -> ../b/real.csv (relative), b/real.csv a file.
  const fs::path d = TempDir("chain");
  fs::create_directories(d / "a");
  fs::create_directories(d / "b");
  std::ofstream(d / "b" / "real.csv") << "old\n";
  fs::permissions(d / "b" / "real.csv", fs::perms(0640));
  fs::create_symlink("../b/real.csv", d / "a" / "l1");
  fs::create_symlink("l1", d / "a" / "l2");
  rubid::OutputTarget t;
  std::string error;
  ASSERT_TRUE(rubid::ResolveOutput((d / "a" / "l2").string(), &t, &error)) << error;
  EXPECT_EQ(t.kind, rubid::OutputKind::kFile);
  EXPECT_TRUE(fs::equivalent(t.path, d / "b" / "real.csv")) << t.path;
  ASSERT_TRUE(rubid::WriteFileAtomic((d / "a" / "l2").string(), "new\n", &error)) << error;
  EXPECT_EQ(fs::read_symlink(d / "a" / "l2"), "l1");
  EXPECT_EQ(fs::read_symlink(d / "a" / "l1"), "../b/real.csv");
  EXPECT_EQ(Slurp(d / "b" / "real.csv"), "new\n");
  EXPECT_EQ(static_cast<int>(fs::status(d / "b" / "real.csv").permissions()), 0640)
      << "the replaced file keeps its permissions";
  EXPECT_EQ(Temporaries(d / "a") + Temporaries(d / "b"), 0);
}

TEST(OutputPath, DanglingLinkCreatesItsTarget) {
  const fs::path d = TempDir("dangling");
  fs::create_symlink("made.csv", d / "link.csv");
  std::string error;
  ASSERT_TRUE(rubid::WriteFileAtomic((d / "link.csv").string(), "made\n", &error)) << error;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(d / "link.csv")));
  EXPECT_EQ(Slurp(d / "made.csv"), "made\n");
}

TEST(OutputPath, LoopOfLinksIsRefused) {
  const fs::path d = TempDir("loop");
  fs::create_symlink("b", d / "a");
  fs::create_symlink("a", d / "b");
  std::string error;
  EXPECT_FALSE(rubid::WriteFileAtomic((d / "a").string(), "x", &error));
  EXPECT_NE(error.find("symbolic links"), std::string::npos) << error;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(d / "a")));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(d / "b")));
}

TEST(OutputPath, FifoIsWrittenInPlace) {
  const fs::path d = TempDir("fifo");
  const fs::path fifo = d / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] {
    const int fd = ::open(fifo.c_str(), O_RDONLY);
    if (fd >= 0) received = ReadAll(fd), ::close(fd);
  });
  const std::string content = Content(300000);  // more than a pipe holds: the reader drains it
  std::string error;
  const bool ok = rubid::WriteFileAtomic(fifo.string(), content, &error);
  if (!ok) Unblock(fifo);
  reader.join();
  ASSERT_TRUE(ok) << error;
  EXPECT_EQ(received.size(), content.size());
  EXPECT_TRUE(received == content);
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo))) << "the FIFO was replaced";
  EXPECT_EQ(Temporaries(d), 0);
}

TEST(OutputPath, BinaryThroughTemporaryReachesTheFifo) {
  // How the HDF5 writers reach a stream: the temporary is elsewhere, Commit copies its bytes.
  const fs::path d = TempDir("fifo_h5");
  const fs::path fifo = d / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] {
    const int fd = ::open(fifo.c_str(), O_RDONLY);
    if (fd >= 0) received = ReadAll(fd), ::close(fd);
  });
  std::string temporary, error;
  bool ok = false;
  {
    rubid::TemporaryFile tmp(fifo.string());
    temporary = tmp.path();
    EXPECT_NE(fs::path(temporary).parent_path(), d) << "a temporary beside a FIFO";
    std::ofstream(temporary, std::ios::binary) << "\x89HDF\r\n\x1a\n";
    ok = tmp.Commit(&error);
  }
  if (!ok) Unblock(fifo);
  reader.join();
  ASSERT_TRUE(ok) << error;
  EXPECT_EQ(received, "\x89HDF\r\n\x1a\n");
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  EXPECT_FALSE(fs::exists(temporary));
}

TEST(OutputPath, SocketIsConnectedTo) {
  const fs::path d = TempDir("socket");
  const fs::path sock = d / "s";
  const int listener = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(listener, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  ASSERT_LT(sock.string().size(), sizeof(addr.sun_path));
  std::strcpy(addr.sun_path, sock.c_str());
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(listener, 1), 0);
  std::string received;
  std::thread server([&] {
    const int c = ::accept(listener, nullptr, nullptr);
    if (c >= 0) received = ReadAll(c), ::close(c);
  });
  std::string error;
  const bool ok = rubid::WriteFileAtomic(sock.string(), "over the socket\n", &error);
  if (!ok) ::shutdown(listener, SHUT_RDWR);
  server.join();
  ::close(listener);
  ASSERT_TRUE(ok) << error;
  EXPECT_EQ(received, "over the socket\n");
  EXPECT_TRUE(fs::is_socket(fs::symlink_status(sock)));
}

TEST(OutputPath, CharacterDeviceIsWrittenNeverReplaced) {
  // /dev/full takes the open and fails every write (ENOSPC). Written only once the resolver says
  // it is a stream: a stream is never renamed over, so the device cannot be harmed.
  rubid::OutputTarget t;
  std::string error;
  if (!fs::is_character_file("/dev/full")) GTEST_SKIP() << "no /dev/full here";
  ASSERT_TRUE(rubid::ResolveOutput("/dev/full", &t, &error)) << error;
  ASSERT_EQ(t.kind, rubid::OutputKind::kStream);
  EXPECT_FALSE(rubid::WriteFileAtomic("/dev/full", Content(100000), &error));
  EXPECT_NE(error.find("/dev/full"), std::string::npos) << error;
  EXPECT_NE(error.find("No space left"), std::string::npos) << error;
  EXPECT_TRUE(fs::is_character_file(fs::symlink_status("/dev/full")));
}

TEST(OutputPath, FolderIsRefusedByName) {
  const fs::path d = TempDir("folder");
  fs::create_directories(d / "out");
  fs::create_symlink("out", d / "outlink");
  for (const fs::path& p : {d / "out", d / "outlink"}) {
    std::string error;
    EXPECT_FALSE(rubid::WriteFileAtomic(p.string(), "x", &error));
    EXPECT_NE(error.find(p.string()), std::string::npos) << error;
    EXPECT_NE(error.find("is a folder"), std::string::npos) << error;
    rubid::TemporaryFile tmp(p.string());
    EXPECT_FALSE(tmp.Ready(&error));
    EXPECT_NE(error.find("is a folder"), std::string::npos) << error;
  }
  EXPECT_TRUE(fs::is_directory(fs::symlink_status(d / "out")));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(d / "outlink")));
}

TEST(OutputPath, FileSizeLimitKeepsTheOldFileAndSaysSo) {
  // A child process under RLIMIT_FSIZE (as `ulimit -f`), SIGXFSZ ignored so that the write fails
  // with EFBIG instead of killing it; it reports its error message through a pipe.
  const fs::path d = TempDir("fsize");
  const fs::path target = d / "result.csv";
  std::ofstream(target) << "the previous result\n";
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(p[0]);
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{64 * 1024, 64 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    std::string error;
    const bool ok = rubid::WriteFileAtomic(target.string(), Content(1 << 20), &error);
    (void)!::write(p[1], error.data(), error.size());
    ::_exit(ok ? 0 : 3);
  }
  ::close(p[1]);
  const std::string error = ReadAll(p[0]);
  ::close(p[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 3) << "the write past the limit succeeded";
  EXPECT_NE(error.find(target.string()), std::string::npos) << error;
  EXPECT_NE(error.find("File too large"), std::string::npos) << error;
  EXPECT_NE(error.find("is unchanged"), std::string::npos) << error;
  EXPECT_EQ(Slurp(target), "the previous result\n");
  EXPECT_EQ(Temporaries(d), 0) << "the cut-short temporary was left";
}

}  // namespace
