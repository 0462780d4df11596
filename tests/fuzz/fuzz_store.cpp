// libFuzzer target: the measurement-store reader. The input is written to a file and opened as
// `rubid info` and a fit would: CheckStore, ReadStore with the raw channels, ReadRaw, and the
// reduced table back to features. Every input must end in success or an error naming the file,
// and leave no HDF5 object open (a leaked handle would keep the file open across inputs).
// Reads are isolated as in the program (a crash or loop inside HDF5 is an error message); a
// child that ended by a sanitizer report (a bug in rubid's own, instrumented code) is a finding.
#include <hdf5.h>

#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "rubid/measurements/store.h"

namespace rubid::fuzz {

int FuzzStore(const std::uint8_t* data, std::size_t size) {
  const std::string path = WriteScratch(".h5", data, size);
  rubid::StoreReadOptions isolated;
  isolated.timeout_s = 2.0;
  std::string error;
  auto clean = [&](const std::string& e) {
    Require(e.rfind(path, 0) == 0, "a store error names the file first");
    Require(e.find("ended abnormally") == std::string::npos, "no sanitizer report in the child");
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
