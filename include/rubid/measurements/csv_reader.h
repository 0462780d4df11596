// Streaming reader for raw gap-sensor records in CSV, as acquisition systems export them.
//
// The header row names each column with its unit: `time_s`; `x_<unit>` and `y_<unit>` with unit
// m, mm, um or mil; and `keyphasor_V` or `speed_rpm`. Columns come in any order; other columns are
// ignored with a note. Separator: comma, semicolon or tab (taken from the header row). Lines
// starting with '#' and blank lines are skipped. The file is read in fixed-size chunks and handed
// on in blocks of rows, so memory is bounded by the block, not the file.
//
// Every error names the file, the line (and the column where there is one) and the problem.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "rubid/measurements/raw_record.h"

namespace rubid {

struct CsvReadOptions {
  std::size_t chunk_bytes = 1 << 20;  // bytes read from disk at a time; also the longest line
  std::size_t block_rows = 1 << 16;   // rows handed on per block
  double max_speed_rpm = 60000.0;     // speed_rpm cells outside [0, this] rpm are errors
  bool IsValid(std::string* why) const;
};

// What the header row said: which column holds what, and the scale of each probe to metres.
struct CsvLayout {
  int columns = 0;     // cells per row
  int time = -1;       // column index (0-based) of time_s
  int x = -1, y = -1;  // probe columns
  int reference = -1;  // keyphasor_V or speed_rpm column
  SpeedReference reference_kind = SpeedReference::kKeyphasor;
  std::vector<std::string> names;  // header names as written
  double x_to_m = 1.0, y_to_m = 1.0;
  char separator = ',';
};

// A block of consecutive rows, converted to SI.
struct RawBlock {
  std::vector<double> time_s;
  std::vector<float> x_m, y_m;
  std::vector<float> reference;  // keyphasor V or speed rpm
  void clear() { time_s.clear(); x_m.clear(); y_m.clear(); reference.clear(); }
  std::size_t size() const { return time_s.size(); }
};

class CsvRecordReader {
 public:
  CsvRecordReader();
  ~CsvRecordReader();
  CsvRecordReader(const CsvRecordReader&) = delete;
  CsvRecordReader& operator=(const CsvRecordReader&) = delete;

  // Opens the file and parses the header row. Notes (ignored columns, ...) go to warnings().
  bool Open(const std::string& path, const CsvReadOptions& options, std::string* error);
  // Fills the block with up to block_rows rows (cleared first). Sets *done once the file is
  // exhausted (the block may still hold the last rows). Fails if the file has no data rows.
  bool Next(RawBlock* block, bool* done, std::string* error);

  const CsvLayout& layout() const { return layout_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  std::uint64_t file_bytes() const { return file_bytes_; }
  std::uint64_t rows() const { return rows_; }
  // Bytes of the file parsed so far.
  std::uint64_t bytes_consumed() const { return bytes_read_ - (end_ - begin_); }

 private:
  bool ReadLine(std::string_view* line, bool* eof, std::string* error);
  bool ParseHeader(std::string_view line, std::string* error);
  bool ParseRow(std::string_view line, RawBlock* block, std::string* error);
  std::string Where() const;  // "file:line"

  struct FileCloser { void operator()(std::FILE* f) const { if (f) std::fclose(f); } };
  std::unique_ptr<std::FILE, FileCloser> file_;
  CsvReadOptions options_;
  CsvLayout layout_;
  std::vector<std::string> warnings_;
  std::string path_;
  std::vector<char> buffer_;
  std::size_t begin_ = 0, end_ = 0;  // unread bytes of buffer_
  bool file_eof_ = false;
  long line_ = 0;
  std::uint64_t rows_ = 0, file_bytes_ = 0, bytes_read_ = 0;
  double last_time_ = 0.0;
  std::vector<std::string_view> cells_;
};

// Reads a whole record (column vectors). Memory: 8 bytes (time) + 12 bytes (3 float channels) per
// row. Notes go to *warnings when given.
bool ReadRawCsv(const std::string& path, const CsvReadOptions& options, RawRecord* record,
                std::vector<std::string>* warnings, std::string* error);

// The scale of a length unit to metres: m, mm, um (or µm), mil. False for anything else.
bool LengthUnitToMetres(std::string_view unit, double* scale);

}  // namespace rubid
