// The measurement store: one HDF5 file holding sweeps (metadata, reduced table, revolutions and
// optionally raw channels), self-describing and readable by h5dump and h5py. The layout is in
// docs/measurement-format.md. Written atomically: a temporary file in the same folder, renamed
// on success, so a failed write leaves no partial file and an existing file untouched.
//
// HDF5's own error printing is switched off; its messages end up in the error string instead.
#pragma once

#include <string>
#include <vector>

#include "rubid/measurements/sweep.h"

namespace rubid {

inline constexpr const char* kStoreFormat = "rubid-measurements";
inline constexpr int kStoreFormatVersion = 1;

struct StoreOptions {
  int deflate_level = 1;          // gzip level of the raw channels, 0-9 (0: none); noisy floats
                                  // gain ~1% from level 4 at 1/3 more time
  std::size_t chunk_rows = 1 << 16;  // raw channel chunk length, samples
  bool IsValid(std::string* why) const;
};

// How stores are read. The HDF5 library (1.10) can crash or loop forever on some damaged files,
// inside calls that cannot return an error; so by default each read runs first in a child
// process, and a read the child could not finish is an error ("the HDF5 library crashed reading
// it", "did not finish within N s") instead of a crash or a hang of the program. A read that
// the child finished is repeated here (on a file of 100 MB, ~0.1 s more).
struct StoreReadOptions {
  bool isolate = true;     // probe each read in a child process first
  double timeout_s = 0.0;  // the child's time limit, s; 0: 60 s + 1 s per 10 MB of file
  bool IsValid(std::string* why) const;
};

// Checks that the file is a rubid measurement store this version reads. The error says which
// case it is: missing, empty, not HDF5, truncated or damaged, another format, another version.
bool CheckStore(const std::string& path, std::string* error,
                const StoreReadOptions& read_options = {});

// Writes the sweeps as a new file (replacing any file at path). Names must be unique.
bool WriteStore(const std::string& path, const std::vector<Sweep>& sweeps,
                const StoreOptions& options, std::string* error);

// Adds a sweep to an existing store (or creates one), rewriting the file atomically.
// Fails if a sweep of that name exists. The existing file is probed as by ReadStore.
bool AppendSweep(const std::string& path, const Sweep& sweep, const StoreOptions& options,
                 std::string* error);

// Reads every sweep (in the order written): metadata, reduced table and revolutions, and the raw
// channels when with_raw is set.
bool ReadStore(const std::string& path, bool with_raw, std::vector<Sweep>* sweeps,
               std::string* error, const StoreReadOptions& read_options = {});

// Reads the raw channels of one sweep. Fails if the sweep has none (e.g. a simulated sweep).
bool ReadRaw(const std::string& path, const std::string& sweep_name, RawRecord* raw,
             std::string* error, const StoreReadOptions& read_options = {});

// Whether a sweep name can be an HDF5 group name here: not empty, no '/', not "." or "..".
bool IsValidSweepName(const std::string& name, std::string* why);

}  // namespace rubid
