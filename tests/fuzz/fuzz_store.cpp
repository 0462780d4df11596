// libFuzzer target: the measurement-store reader. The input is written to a file and opened as
// `rubid info` and a fit would: CheckStore, ReadStore with the raw channels, ReadRaw, and the
// reduced table back to features. Every input must end in success or an error naming the file,
// and leave no HDF5 object open (a leaked handle would keep the file open across inputs).
// Reads are isolated as in the program: a crash or loop inside HDF5 is an error message (so this
// mode checks the containment, not who crashed: under ASan an HDF5 overrun caught by a memcpy
// interceptor ends the child like a report on rubid's own code would).
// RUBID_FUZZ_STORE_DIRECT=1 reads in-process instead: ~100x the executions per second, for a
// run with -fork=1 -ignore_crashes=1 whose crashes are then sorted into HDF5's and rubid's by
// their stacks (docs/reliability.md).
#include <hdf5.h>

#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_support.h"
#include "rubid/measurements/store.h"
#include "rubid/features/feature_table.h"

namespace rubid::fuzz {

int FuzzStore(const std::uint8_t* data, std::size_t size) {
  const std::string path = WriteScratch(".h5", data, size);
  static const bool direct = std::getenv("RUBID_FUZZ_STORE_DIRECT") != nullptr;
  rubid::StoreReadOptions isolated;
  isolated.timeout_s = 2.0;
  isolated.isolate = !direct;
  std::string error;
  auto clean = [&](const std::string& e) {
    Require(e.rfind(path, 0) == 0, "a store error names the file first");
  };
  const bool checked = rubid::CheckStore(path, &error, isolated);
  if (!checked) {  // ReadStore would fail the same way (it opens through the same check)
    clean(error);
    Require(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0, "no HDF5 object left open");
    return 0;
  }
  std::vector<rubid::Sweep> sweeps;
  const bool read = rubid::ReadStore(path, true, &sweeps, &error, isolated);
  if (!read) clean(error);
  if (read) {
    for (const rubid::Sweep& s : sweeps) {
      const std::size_t rows = s.reduced.rows();
      for (const auto& c : s.reduced.columns) Require(c.values.size() == rows, "reduced rows");
      std::vector<rubid::Features> bins;
      std::string why;
      if (rubid::FeaturesFromTable(s.reduced, &bins, &why)) {
        Require(bins.size() == rows, "one feature set per row");
      }
      if (s.raw_samples > 0) {
        rubid::RawRecord raw;
        if (rubid::ReadRaw(path, s.info.name, &raw, &error, isolated)) {
          Require(raw.x_m.size() == raw.size() && raw.y_m.size() == raw.size(), "raw lengths");
        } else {
          clean(error);
        }
      }
    }
  }
  Require(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0, "no HDF5 object left open");
  return 0;
}

}  // namespace rubid::fuzz

#ifndef RUBID_FUZZ_NO_ENTRY
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rubid::fuzz::FuzzStore(data, size);
}
#endif
