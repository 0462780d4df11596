#include "rubid/measurements/csv_reader.h"
#include "rubid/util/text.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

namespace rubid {
namespace {

// Whether the bytes are well-formed UTF-8 (then a message may show them as they are).
bool IsUtf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const int more = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    if (more < 0 || i + more > s.size() - 1) return false;
    for (int k = 1; k <= more; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 2) return false;
    i += more + 1;
  }
  return true;
}

// Text from the file as a message shows it: at most 60 bytes, control bytes (and any byte of
// text that is not UTF-8) as \xNN, so a binary file does not fill the terminal with garbage.
std::string Shown(std::string_view s) {
  std::size_t n = std::min<std::size_t>(s.size(), 60);
  while (n < s.size() && n > 0 && (static_cast<unsigned char>(s[n]) >> 6) == 2) --n;  // whole characters
  const bool utf8 = IsUtf8(s.substr(0, n));
  std::string out;
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if ((c >= 0x20 && c < 0x7f) || (utf8 && c >= 0x80)) {
      out.push_back(static_cast<char>(c));
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out.push_back(hex[c >> 4]);
      out.push_back(hex[c & 15]);
    }
  }
  if (s.size() > n) out += "... (" + std::to_string(s.size()) + " bytes)";
  return out;
}

// Splits a line on the separator into views (no quoting inside cells: these are numbers).
void Split(std::string_view line, char sep, std::vector<std::string_view>* cells) {
  cells->clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t pos = line.find(sep, start);
    if (pos == std::string_view::npos) {
      cells->push_back(line.substr(start));
      return;
    }
    cells->push_back(line.substr(start, pos - start));
    start = pos + 1;
  }
}

// Parses a numeric cell; on failure says why (without the location, which the caller adds).
bool ParseNumber(std::string_view cell, double* value, std::string* why) {
  std::string_view s = TrimField(cell);
  if (s.empty()) {
    *why = "empty cell";
    return false;
  }
  std::string_view digits = s;
  if (digits.front() == '+') digits.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), *value);
  if (ec == std::errc::result_out_of_range) {
    *why = "value '" + Shown(s) + "' is out of range";
    return false;
  }
  if (ec != std::errc() || ptr != digits.data() + digits.size()) {
    *why = "not a number: '" + Shown(s) + "'";
    return false;
  }
  if (!std::isfinite(*value)) {
    *why = std::string(std::isnan(*value) ? "NaN" : "Inf") + " value '" + Shown(s) + "'";
    return false;
  }
  return true;
}

}  // namespace

bool LengthUnitToMetres(std::string_view unit, double* scale) {
  if (unit == "m") *scale = 1.0;
  else if (unit == "mm") *scale = 1e-3;
  else if (unit == "um" || unit == "\xC2\xB5m" || unit == "\xCE\xBCm") *scale = 1e-6;
  else if (unit == "mil") *scale = 25.4e-6;
  else return false;
  return true;
}

bool CsvReadOptions::IsValid(std::string* why) const {
  if (chunk_bytes < 4096) {
    *why = "chunk_bytes must be at least 4096";
    return false;
  }
  if (block_rows < 1) {
    *why = "block_rows must be at least 1";
    return false;
  }
  if (!(max_speed_rpm > 0.0)) {
    *why = "max_speed_rpm must be > 0";
    return false;
  }
  return true;
}

CsvRecordReader::CsvRecordReader() = default;
CsvRecordReader::~CsvRecordReader() = default;

std::string CsvRecordReader::Where() const { return path_ + ":" + std::to_string(line_); }

bool CsvRecordReader::Open(const std::string& path, const CsvReadOptions& options,
                           std::string* error) {
  path_ = path;
  options_ = options;
  std::string why;
  if (!options.IsValid(&why)) {
    *error = path + ": " + why;
    return false;
  }
  // A pipe or a device is read as a stream (its size unknown); a folder is not a record.
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) {
    *error = path + ": no such file";
    return false;
  }
  if (std::filesystem::is_directory(status)) {
    *error = path + ": is a folder, not a CSV record";
    return false;
  }
  file_bytes_ = std::filesystem::is_regular_file(status) ? std::filesystem::file_size(path, ec) : 0;
  file_.reset(std::fopen(path.c_str(), "rb"));
  if (!file_) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  buffer_.resize(options.chunk_bytes);
  std::string_view line;
  bool eof = false;
  for (;;) {
    if (!ReadLine(&line, &eof, error)) return false;
    if (eof) {
      *error = path + ": empty file (no header row)";
      return false;
    }
    if (line_ == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);  // UTF-8 BOM
    const std::string_view t = TrimField(line);
    if (t.empty() || t.front() == '#') continue;
    return ParseHeader(line, error);
  }
}

bool CsvRecordReader::ReadLine(std::string_view* line, bool* eof, std::string* error) {
  *eof = false;
  for (;;) {
    const char* data = buffer_.data();
    const void* nl = std::memchr(data + begin_, '\n', end_ - begin_);
    if (nl != nullptr) {
      const std::size_t pos = static_cast<const char*>(nl) - data;
      *line = std::string_view(data + begin_, pos - begin_);
      begin_ = pos + 1;
      break;
    }
    if (file_eof_) {
      if (begin_ == end_) {
        *eof = true;
        return true;
      }
      *line = std::string_view(data + begin_, end_ - begin_);  // last line without newline
      begin_ = end_;
      break;
    }
    // Keep the partial line, refill behind it.
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
    if (end_ == buffer_.size()) {
      *error = path_ + ":" + std::to_string(line_ + 1) + ": line longer than " +
               std::to_string(buffer_.size()) + " bytes (is this a CSV file?)";
      return false;
    }
    const std::size_t n = std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_.get());
    if (n == 0) {
      if (std::ferror(file_.get())) {
        *error = path_ + ": read error: " + std::strerror(errno);
        return false;
      }
      file_eof_ = true;
    }
    end_ += n;
    bytes_read_ += n;
  }
  ++line_;
  if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
  return true;
}

bool CsvRecordReader::ParseHeader(std::string_view line, std::string* error) {
  if (line.substr(0, 4) == "\x89HDF") {
    *error = Where() + ": an HDF5 file (a measurement store? see rubid info), not a CSV record";
    return false;
  }
  if (line.find('\0') != std::string_view::npos) {
    *error = Where() + ": binary data (a NUL byte in the header row), not a CSV record";
    return false;
  }
  // The separator is whichever of , ; tab the header uses most.
  const char seps[] = {',', ';', '\t'};
  layout_.separator = ',';
  long best = 0;
  for (char s : seps) {
    const long n = std::count(line.begin(), line.end(), s);
    if (n > best) best = n, layout_.separator = s;
  }
  Split(line, layout_.separator, &cells_);
  layout_.columns = static_cast<int>(cells_.size());
  int speed_column = -1, keyphasor_column = -1;
  const std::string where = Where() + ": header: ";
  for (int i = 0; i < layout_.columns; ++i) {
    const std::string name(TrimField(cells_[i]));
    layout_.names.push_back(name);
    const std::string low = Lower(name);
    const std::string col = "column " + std::to_string(i + 1) + " '" + Shown(name) + "'";
    const auto underscore = low.find('_');
    const std::string stem = low.substr(0, underscore);
    const std::string unit = underscore == std::string::npos ? "" : name.substr(underscore + 1);
    auto assign = [&](int* slot) {
      if (*slot >= 0) {
        *error = where + col + " repeats column " + std::to_string(*slot + 1) + " '" +
                 Shown(layout_.names[*slot]) + "'";
        return false;
      }
      *slot = i;
      return true;
    };
    if (stem == "time") {
      if (low != "time_s") {
        *error = where + col + ": time must be in seconds, in a column named time_s";
        return false;
      }
      if (!assign(&layout_.time)) return false;
    } else if (stem == "x" || stem == "y") {
      double scale = 0.0;
      if (unit.empty()) {
        *error = where + col + " has no unit: name it " + stem + "_um, " + stem + "_mm, " + stem +
                 "_m or " + stem + "_mil";
        return false;
      }
      if (!LengthUnitToMetres(Lower(unit), &scale)) {
        *error = where + col + ": unknown unit '" + unit + "' (use m, mm, um or mil)";
        return false;
      }
      if (!assign(stem == "x" ? &layout_.x : &layout_.y)) return false;
      (stem == "x" ? layout_.x_to_m : layout_.y_to_m) = scale;
    } else if (stem == "keyphasor") {
      if (low != "keyphasor_v") {
        *error = where + col + ": the keyphasor must be in volts, in a column named keyphasor_V";
        return false;
      }
      if (!assign(&keyphasor_column)) return false;
    } else if (stem == "speed") {
      if (low != "speed_rpm") {
        *error = where + col + ": speed must be in rpm, in a column named speed_rpm";
        return false;
      }
      if (!assign(&speed_column)) return false;
    } else {
      warnings_.push_back(path_ + ": ignoring " + col + " (not one of time_s, x_<unit>, " +
                          "y_<unit>, keyphasor_V, speed_rpm)");
    }
  }
  std::string header;
  for (const auto& n : layout_.names) header += (header.empty() ? "" : ",") + n;
  auto missing = [&](const std::string& what) {
    *error = where + "no " + what + " column (header is '" + Shown(header) + "')";
    return false;
  };
  if (layout_.time < 0) return missing("time_s");
  if (layout_.x < 0) return missing("x_<unit>");
  if (layout_.y < 0) return missing("y_<unit>");
  if (keyphasor_column < 0 && speed_column < 0) return missing("keyphasor_V or speed_rpm");
  if (keyphasor_column >= 0) {
    layout_.reference = keyphasor_column;
    layout_.reference_kind = SpeedReference::kKeyphasor;
    if (speed_column >= 0)
      warnings_.push_back(path_ + ": ignoring speed_rpm: keyphasor_V gives the shaft angle");
  } else {
    layout_.reference = speed_column;
    layout_.reference_kind = SpeedReference::kSpeedRpm;
    warnings_.push_back(path_ + ": no keyphasor: revolutions from the integrated speed_rpm; " +
                        "1X phases are relative to the record start, not to a shaft mark");
  }
  return true;
}

bool CsvRecordReader::ParseRow(std::string_view line, RawBlock* block, std::string* error) {
  Split(line, layout_.separator, &cells_);
  if (static_cast<int>(cells_.size()) != layout_.columns) {
    *error = Where() + ": " + std::to_string(cells_.size()) + " cells, the header has " +
             std::to_string(layout_.columns) + " (ragged row)";
    return false;
  }
  double v[4];
  const int cols[4] = {layout_.time, layout_.x, layout_.y, layout_.reference};
  std::string why;
  for (int k = 0; k < 4; ++k) {
    if (!ParseNumber(cells_[cols[k]], &v[k], &why)) {
      *error = Where() + ": column " + std::to_string(cols[k] + 1) + " (" +
               Shown(layout_.names[cols[k]]) + "): " + why;
      return false;
    }
  }
  if (rows_ > 0 && !(v[0] > last_time_)) {
    std::ostringstream s;
    s.precision(12);
    s << Where() << ": column " << layout_.time + 1 << " (time_s): time " << v[0]
      << " s does not increase (previous row: " << last_time_ << " s)";
    *error = s.str();
    return false;
  }
  if (layout_.reference_kind == SpeedReference::kSpeedRpm &&
      (v[3] < 0.0 || v[3] > options_.max_speed_rpm)) {
    std::ostringstream s;
    s << Where() << ": column " << layout_.reference + 1 << " (speed_rpm): speed " << v[3]
      << " rpm is out of range [0, " << options_.max_speed_rpm << "] rpm";
    *error = s.str();
    return false;
  }
  const float x = static_cast<float>(v[1] * layout_.x_to_m);
  const float y = static_cast<float>(v[2] * layout_.y_to_m);
  const float r = static_cast<float>(v[3]);
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(r)) {
    *error = Where() + ": value too large for a gap-sensor record";
    return false;
  }
  last_time_ = v[0];
  block->time_s.push_back(v[0]);
  block->x_m.push_back(x);
  block->y_m.push_back(y);
  block->reference.push_back(r);
  ++rows_;
  return true;
}

bool CsvRecordReader::Next(RawBlock* block, bool* done, std::string* error) {
  block->clear();
  *done = false;
  std::string_view line;
  bool eof = false;
  while (block->size() < options_.block_rows) {
    if (!ReadLine(&line, &eof, error)) return false;
    if (eof) {
      *done = true;
      if (rows_ == 0) {
        *error = path_ + ": no data rows after the header";
        return false;
      }
      return true;
    }
    const std::string_view t = TrimField(line);
    if (t.empty() || t.front() == '#') continue;
    if (!ParseRow(line, block, error)) return false;
  }
  return true;
}

bool ReadRawCsv(const std::string& path, const CsvReadOptions& options, RawRecord* record,
                std::vector<std::string>* warnings, std::string* error) {
  CsvRecordReader reader;
  if (!reader.Open(path, options, error)) return false;
  *record = RawRecord();
  record->source = path;
  record->reference = reader.layout().reference_kind;
  std::vector<float>& ref = record->reference == SpeedReference::kKeyphasor
                                ? record->keyphasor_V
                                : record->speed_rpm;
  RawBlock block;
  bool done = false;
  while (!done) {
    if (!reader.Next(&block, &done, error)) return false;
    record->time_s.insert(record->time_s.end(), block.time_s.begin(), block.time_s.end());
    record->x_m.insert(record->x_m.end(), block.x_m.begin(), block.x_m.end());
    record->y_m.insert(record->y_m.end(), block.y_m.begin(), block.y_m.end());
    ref.insert(ref.end(), block.reference.begin(), block.reference.end());
    if (record->time_s.size() == block.size() && !done && reader.bytes_consumed() > 0 &&
        reader.file_bytes() > 0) {
      // After the first block, reserve for the whole file (bytes per row so far, +5%) so that
      // growth does not double the memory of a large record.
      const double per_row = static_cast<double>(reader.bytes_consumed()) / reader.rows();
      const auto rows = static_cast<std::size_t>(1.05 * reader.file_bytes() / per_row) + 16;
      record->time_s.reserve(rows);
      record->x_m.reserve(rows);
      record->y_m.reserve(rows);
      ref.reserve(rows);
    }
  }
  if (warnings) *warnings = reader.warnings();
  return true;
}

}  // namespace rubid
