// libFuzzer target: the measurement-store reader. The input is written to a file and opened as
// `rubid info` and a fit would: CheckStore, ReadStore with the raw channels, ReadRaw, and the
// reduced table back to features. Every input must end in success or an error naming the file,
// and leave no HDF5 object open (a leaked handle would keep the file open across inputs).
#include <hdf5.h>

#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "rubid/measurements/store.h"

namespace rubid::fuzz {

int FuzzStore(const std::uint8_t* data, std::size_t size) {
  const std::string path = WriteScratch(".h5", data, size);
  std::string error;
  const bool checked = rubid::CheckStore(path, &error);
  Require(checked || error.rfind(path, 0) == 0, "a CheckStore error names the file first");
  std::vector<rubid::Sweep> sweeps;
  const bool read = rubid::ReadStore(path, true, &sweeps, &error);
  Require(read || error.rfind(path, 0) == 0, "a ReadStore error names the file first");
  Require(!read || checked, "ReadStore accepts only what CheckStore accepts");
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
        if (rubid::ReadRaw(path, s.info.name, &raw, &error)) {
          Require(raw.x_m.size() == raw.size() && raw.y_m.size() == raw.size(), "raw lengths");
        } else {
          Require(error.rfind(path, 0) == 0, "a ReadRaw error names the file first");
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
