// libFuzzer target: the raw-record CSV reader, then the import pipeline behind it (keyphasor,
// order tracking, reduction) on whatever it accepts. Every input must end in success or an error
// naming the file; a success must hold equal-length channels, increasing times, finite values.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "rubid/measurements/csv_reader.h"
#include "rubid/features/import.h"

namespace rubid::fuzz {

int FuzzCsv(const std::uint8_t* data, std::size_t size) {
  const std::string path = WriteScratch(".csv", data, size);
  // The smallest chunk, so that refills and the line-length limit are reached by small inputs;
  // block length from the input size, so that block boundaries fall everywhere.
  rubid::CsvReadOptions options;
  options.chunk_bytes = 4096;
  options.block_rows = 1 + size % 7;

  rubid::RawRecord raw;
  std::vector<std::string> warnings;
  std::string error;
  if (!rubid::ReadRawCsv(path, options, &raw, &warnings, &error)) {
    Require(error.rfind(path, 0) == 0, "a CSV error names the file first");
    return 0;
  }
  const std::size_t n = raw.size();
  const auto& ref = raw.reference == rubid::SpeedReference::kKeyphasor ? raw.keyphasor_V
                                                                        : raw.speed_rpm;
  Require(n > 0, "an accepted record has rows");
  Require(raw.x_m.size() == n && raw.y_m.size() == n && ref.size() == n, "equal channel lengths");
  for (std::size_t i = 0; i < n; ++i) {
    Require(std::isfinite(raw.time_s[i]) && std::isfinite(raw.x_m[i]) &&
                std::isfinite(raw.y_m[i]) && std::isfinite(ref[i]),
            "finite values");
    Require(i == 0 || raw.time_s[i] > raw.time_s[i - 1], "strictly increasing time");
  }

  // What `rubid import` does with it (without the store).
  rubid::ImportOptions import;
  import.clearance_m = 1e-4;
  import.csv = options;
  import.keep_raw = false;
  import.reduce.samples_per_rev = 16;
  rubid::Sweep sweep;
  if (!rubid::ImportCsv(path, import, &sweep, &error)) {
    Require(error.rfind(path, 0) == 0, "an import error names the file first");
    return 0;
  }
  const std::size_t rows = sweep.reduced.rows();
  for (const auto& c : sweep.reduced.columns) Require(c.values.size() == rows, "reduced rows");
  return 0;
}

}  // namespace rubid::fuzz

#ifndef RUBID_FUZZ_NO_ENTRY
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rubid::fuzz::FuzzCsv(data, size);
}
#endif
