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

// Checks that the file is a rubid measurement store this version reads. The error says which
// case it is: missing, empty, not HDF5, truncated or damaged, another format, another version.
bool CheckStore(const std::string& path, std::string* error);

// Writes the sweeps as a new file (replacing any file at path). Names must be unique.
bool WriteStore(const std::string& path, const std::vector<Sweep>& sweeps,
                const StoreOptions& options, std::string* error);

// Adds a sweep to an existing store (or creates one), rewriting the file atomically.
// Fails if a sweep of that name exists.
bool AppendSweep(const std::string& path, const Sweep& sweep, const StoreOptions& options,
                 std::string* error);

// Reads every sweep (in the order written): metadata, reduced table and revolutions, and the raw
// channels when with_raw is set.
bool ReadStore(const std::string& path, bool with_raw, std::vector<Sweep>* sweeps,
               std::string* error);

// Reads the raw channels of one sweep. Fails if the sweep has none (e.g. a simulated sweep).
bool ReadRaw(const std::string& path, const std::string& sweep_name, RawRecord* raw,
             std::string* error);

// Whether a sweep name can be an HDF5 group name here: not empty, no '/', not "." or "..".
bool IsValidSweepName(const std::string& name, std::string* why);

}  // namespace rubid
