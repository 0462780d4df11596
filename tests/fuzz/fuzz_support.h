// Shared by the libFuzzer targets: a per-process scratch file for inputs the code reads by
// path, and a check that aborts (so that libFuzzer records the input) when an invariant fails.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>

namespace rubid::fuzz {

// A file under the temporary folder, unique to this process and suffix, rewritten for each
// input; removed at exit (a crash leaves it behind, next to libFuzzer's own crash file).
inline std::string ScratchPath(const char* suffix) {
  static std::set<std::string> made;
  static const bool registered = [] {
    std::atexit([] {
      for (const std::string& p : made) std::remove(p.c_str());
    });
    return true;
  }();
  (void)registered;
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("rubid-fuzz-" + std::to_string(getpid()) + suffix))
                               .string();
  made.insert(path);
  return path;
}

// Replaces the scratch file by the input (unlinked first: a reader must never see an old inode).
inline std::string WriteScratch(const char* suffix, const std::uint8_t* data, std::size_t size) {
  const std::string path = ScratchPath(suffix);
  std::remove(path.c_str());
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

// Aborts with a message when an invariant of a successful (or failed) call does not hold (so
// that libFuzzer keeps the input); in the corpus replay of the normal suite, throws instead.
inline void Require(bool ok, const char* what) {
  if (ok) return;
#ifdef RUBID_FUZZ_NO_ENTRY
  throw std::logic_error(std::string("fuzz invariant violated: ") + what);
#else
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
#endif
}

}  // namespace rubid::fuzz
