#include "rubid/features/system1.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "rubid/measurements/csv_reader.h"
#include "rubid/features/reduce.h"
#include "rubid/measurements/store.h"
#include "rubid/util/format.h"
#include "rubid/util/units.h"
#include "rubid/features/feature_table.h"
#include "rubid/util/text.h"

namespace rubid {
namespace {

// A unit as written, micro sign in any encoding (UTF-8 U+00B5 or U+03BC, Latin-1 0xB5) as 'u'.
std::string NormalUnit(std::string_view s) {
  const std::string low = Lower(TrimField(s));
  std::string out;
  for (std::size_t i = 0; i < low.size(); ++i) {
    const auto c = static_cast<unsigned char>(low[i]);
    const auto next = i + 1 < low.size() ? static_cast<unsigned char>(low[i + 1]) : 0;
    if ((c == 0xC2 && next == 0xB5) || (c == 0xCE && next == 0xBC)) {
      out.push_back('u');
      ++i;
    } else {
      out.push_back(c == 0xB5 ? 'u' : static_cast<char>(c));
    }
  }
  return out;
}

// Text of the file for a message: at most 60 bytes, bytes outside printable ASCII as \xNN.
std::string Shown(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < 60; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out.push_back(static_cast<char>(c));
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out.push_back(hex[c >> 4]);
      out.push_back(hex[c & 15]);
    }
  }
  if (s.size() > 60) out += "...";
  return out;
}

bool Number(std::string_view s, double* v) {
  s = TrimField(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *v);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(*v);
}

// The file's lines: BOM dropped, CR of CRLF dropped.
bool ReadLines(const std::string& path, std::vector<std::string>* lines, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open the file";
    return false;
  }
  lines->clear();
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines->push_back(std::move(line));
  }
  if (!lines->empty() && lines->front().rfind("\xEF\xBB\xBF", 0) == 0) lines->front().erase(0, 3);
  return true;
}

// "key,value" -> key and value (trimmed, unquoted); no comma: the whole line is the key.
std::pair<std::string, std::string> KeyValue(std::string_view line) {
  const auto comma = line.find(',');
  if (comma == std::string_view::npos) return {Lower(TrimField(line)), ""};
  return {Lower(TrimField(line.substr(0, comma))), std::string(TrimField(line.substr(comma + 1)))};
}

bool IsBlank(std::string_view s) { return TrimField(s).empty(); }

struct Header {  // a record's key lines, with their line numbers for messages
  std::string value;
  long line = 0;
};

// Checks a record's header and samples, fills the SI fields.
bool FinishRecord(const std::string& where_file, const std::vector<std::pair<std::string, Header>>& keys,
                  const std::vector<double>& xs, const std::vector<double>& ys, System1Record* r,
                  std::string* error) {
  auto find = [&](const char* k) -> const Header* {
    for (const auto& [key, h] : keys)
      if (key == k) return &h;
    return nullptr;
  };
  auto fail = [&](long line, const std::string& m) {
    *error = where_file + ":" + std::to_string(line) + ": " + m;
    return false;
  };
  for (const auto& [key, field] : {std::pair{"point name", &r->point},
                                   {"variable", &r->variable}, {"timestamp", &r->timestamp}}) {
    if (const Header* h = find(key)) *field = h->value;
  }
  const Header* var = find("variable");
  if (!var) return fail(r->first_line, "the record has no Variable line (it says the samples per revolution, e.g. Disp Wf(128X/16revs))");
  static const std::regex kSpr(R"((\d+)\s*[Xx]\s*/\s*(\d+)\s*[Rr]ev)");
  std::smatch m;
  if (!std::regex_search(var->value, m, kSpr))
    return fail(var->line, "Variable '" + Shown(var->value) + "' has no '(<S>X/<N>revs)': the samples per revolution and revolutions of the waveform");
  r->samples_per_rev = std::stoi(m[1].str());
  r->revs = std::stoi(m[2].str());
  const std::string spr = m[1].str() + "X/" + m[2].str() + "revs";
  if (r->samples_per_rev < 8 || r->samples_per_rev > 4096 || r->revs < 1 || r->revs > 100000)
    return fail(var->line, "Variable '" + Shown(var->value) + "': " + spr + " is outside 8-4096 samples per revolution, 1-100000 revolutions");
  const Header* xu = find("x-axis unit");
  const Header* yu = find("y-axis unit");
  if (!xu) return fail(r->first_line, "the record has no X-Axis Unit line (ms or s)");
  if (!yu) return fail(r->first_line, "the record has no Y-Axis Unit line (um, mil, mm or m)");
  const std::string xunit = NormalUnit(xu->value), yunit = NormalUnit(yu->value);
  double x_scale = 0.0, y_scale = 0.0;
  if (xunit == "ms" || xunit == "msec") x_scale = 1e-3;
  else if (xunit == "s" || xunit == "sec") x_scale = 1.0;
  else return fail(xu->line, "X-Axis Unit '" + Shown(xu->value) + "': a waveform's X axis is time here, in ms or s");
  const std::string yu_base = yunit == "mils" ? "mil" : yunit == "microns" ? "um" : yunit;
  if (!LengthUnitToMetres(yu_base, &y_scale))
    return fail(yu->line, "Y-Axis Unit '" + Shown(yu->value) + "': a displacement waveform in um (µm), mil, mm or m");
  const std::size_t want = static_cast<std::size_t>(r->samples_per_rev) * r->revs;
  if (xs.size() != want)
    return fail(r->data_line, std::to_string(xs.size()) + " samples, but Variable says " + spr +
                              " = " + std::to_string(want));
  r->time_s.resize(want);
  r->value_m.resize(want);
  for (std::size_t i = 0; i < want; ++i) r->time_s[i] = xs[i] * x_scale, r->value_m[i] = ys[i] * y_scale;
  const double dt = (r->time_s.back() - r->time_s.front()) / (want - 1.0);
  for (std::size_t i = 1; i < want; ++i) {
    const double step = r->time_s[i] - r->time_s[i - 1];
    if (!(step > 0.0) || std::fabs(step - dt) > 0.05 * dt)
      return fail(r->data_line + static_cast<long>(i),
                  "X-Axis Value steps by " + FormatG(step / x_scale, 4) + " " + xunit + " where the record's mean step is " +
                      FormatG(dt / x_scale, 4) + " (a synchronous waveform is evenly sampled, increasing)");
  }
  r->rpm = 60.0 / (dt * r->samples_per_rev);
  if (const Header* sp = find("sample speed")) {
    std::string v = sp->value;
    const std::string low = Lower(v);
    const auto unit = low.find("rpm");
    if (unit != std::string::npos) v = v.substr(0, unit);
    if (!Number(v, &r->sample_speed_rpm) || r->sample_speed_rpm <= 0.0)
      return fail(sp->line, "Sample Speed '" + Shown(sp->value) + "' is not a speed in rpm");
    if (std::fabs(r->sample_speed_rpm - r->rpm) > 0.02 * r->rpm)
      return fail(sp->line, "Sample Speed " + FormatG(r->sample_speed_rpm, 6) + " rpm, but the X axis (" +
                                spr + " over " + FormatG((r->time_s.back() - r->time_s.front() + dt) * 1e3, 6) +
                                " ms) gives " + FormatG(r->rpm, 6) + " rpm");
  }
  return true;
}

}  // namespace

bool IsSystem1Csv(const std::string& path, std::string* why) {
  std::vector<std::string> lines;
  if (!ReadLines(path, &lines, why)) return false;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (IsBlank(lines[i])) continue;
    if (KeyValue(lines[i]).first == "machine name") return true;
    *why = path + ":" + std::to_string(i + 1) + ": not a System 1 / ADRE export: the first line is '" +
           Shown(lines[i]) + "', a System 1 record starts with 'Machine Name,...'" +
           (lines[i].find("time_s") != std::string::npos
                ? " (this is a rubid CSV record: import it with --format rubid or auto)"
                : "");
    return false;
  }
  *why = path + ": the file is empty";
  return false;
}

bool ReadSystem1Csv(const std::string& path, std::vector<System1Record>* records,
                    std::string* error) {
  records->clear();
  std::vector<std::string> lines;
  if (!ReadLines(path, &lines, error)) return false;
  std::vector<std::pair<std::string, Header>> keys;
  std::vector<double> xs, ys;
  System1Record rec;
  bool in_record = false, in_data = false;
  auto finish = [&]() {
    if (!in_record) return true;
    if (!in_data) {
      *error = path + ":" + std::to_string(rec.first_line) +
               ": the record has no 'X-Axis Value,Y-Axis Value' row before its end";
      return false;
    }
    if (!FinishRecord(path, keys, xs, ys, &rec, error)) return false;
    records->push_back(std::move(rec));
    return true;
  };
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const long ln = static_cast<long>(i) + 1;
    const std::string_view line = lines[i];
    if (IsBlank(line)) continue;
    const auto [key, value] = KeyValue(line);
    if (key == "machine name") {
      if (!finish()) return false;
      rec = System1Record{};
      rec.file = path;
      rec.first_line = ln;
      rec.machine = value;
      keys.clear(), xs.clear(), ys.clear();
      in_record = true, in_data = false;
    } else if (!in_record) {
      const bool rubid_csv = line.find("time_s") != std::string_view::npos;
      *error = path + ":" + std::to_string(ln) + ": not a System 1 / ADRE export: the first line is '" +
               Shown(line) + "', a System 1 record starts with 'Machine Name,...'" +
               (rubid_csv ? " (this is a rubid CSV record: import it with --format rubid or auto)" : "");
      return false;
    } else if (!in_data && key == "x-axis value") {
      in_data = true;
      rec.data_line = ln + 1;
    } else if (!in_data) {
      keys.push_back({key, Header{value, ln}});
    } else {
      const auto comma = line.find(',');
      double x = 0.0, y = 0.0;
      if (comma == std::string_view::npos || !Number(line.substr(0, comma), &x) ||
          !Number(line.substr(comma + 1), &y)) {
        *error = path + ":" + std::to_string(ln) + ": '" + Shown(line) +
                 "' is not an 'X-Axis Value,Y-Axis Value' pair of numbers";
        return false;
      }
      xs.push_back(x), ys.push_back(y);
    }
  }
  if (!finish()) return false;
  if (records->empty()) {
    *error = path + ": no record (a System 1 record starts with 'Machine Name,...')";
    return false;
  }
  return true;
}

namespace {

std::string At(const System1Record& r) {
  return r.file + ":" + std::to_string(r.first_line);
}

// Checks that the x and y records pair up and step in the sweep's direction; the hold speeds.
bool PairRecords(const std::vector<System1Record>& xr, const std::vector<System1Record>& yr,
                 SweepDirection direction, std::vector<double>* rpm, std::string* error) {
  if (xr.size() != yr.size()) {
    *error = xr.front().file + " has " + std::to_string(xr.size()) + " records but " +
             yr.front().file + " has " + std::to_string(yr.size()) +
             " (the x and y probes' records pair in file order)";
    return false;
  }
  rpm->clear();
  for (std::size_t k = 0; k < xr.size(); ++k) {
    const System1Record &x = xr[k], &y = yr[k];
    const std::string pair = "record " + std::to_string(k + 1) + " (" + At(x) + " and " + At(y) + ")";
    if (x.samples_per_rev != y.samples_per_rev || x.revs != y.revs ||
        x.samples_per_rev != xr.front().samples_per_rev) {
      *error = pair + ": " + std::to_string(x.samples_per_rev) + "X/" + std::to_string(x.revs) +
               "revs and " + std::to_string(y.samples_per_rev) + "X/" + std::to_string(y.revs) +
               "revs (every record needs the first one's " +
               std::to_string(xr.front().samples_per_rev) + " samples per revolution, each pair one "
               "revolution count)";
      return false;
    }
    if (std::fabs(x.rpm - y.rpm) > 0.005 * x.rpm) {
      *error = pair + ": the x record is at " + FormatG(x.rpm, 6) + " rpm, the y record at " +
               FormatG(y.rpm, 6) + " rpm (a pair is one hold: within 0.5 %)";
      return false;
    }
    rpm->push_back(0.5 * (x.rpm + y.rpm));
    if (k == 0) continue;
    const double prev = (*rpm)[k - 1], now = rpm->back();
    const bool up = direction == SweepDirection::kUp;
    if (up ? !(now > prev) : !(now < prev)) {
      *error = pair + ": " + FormatG(now, 6) + " rpm after " + FormatG(prev, 6) + " rpm, but the sweep " +
               "direction is '" + std::string(DirectionName(direction)) + "' (the holds of a sweep " +
               (up ? "rise" : "fall") + " in file order; import each leg as its own sweep)";
      return false;
    }
  }
  return true;
}

// One order-tracked record of all holds on the constructed timeline: hold k is `settle`
// unmeasured revolutions then its record's, at its speed. The samples are synchronous already:
// only the rotation from the probe axes into the contact frame (as OrderTrack does).
TrackedRecord HoldsRecord(const std::vector<System1Record>& xr, const std::vector<System1Record>& yr,
                          const std::vector<double>& rpm, int settle, const ReduceOptions& ro,
                          std::vector<double>* start_s, std::vector<std::uint8_t>* used) {
  const int S = ro.samples_per_rev;
  const double ax = ro.probe_angle_x_deg * kPi / 180.0, ay = ro.probe_angle_y_deg * kPi / 180.0;
  const double cx = std::cos(ax), sx = std::sin(ax), cy = std::cos(ay), sy = std::sin(ay);
  const double det = cx * sy - sx * cy;
  TrackedRecord tracked;
  tracked.record.samples_per_rev = S;
  *start_s = {0.0};
  used->clear();
  for (std::size_t k = 0; k < xr.size(); ++k) {
    const double period = 60.0 / rpm[k];
    for (int n = 0; n < settle + xr[k].revs; ++n) {
      start_s->push_back(start_s->back() + period);
      used->push_back(n >= settle ? 1 : 0);
    }
    const int first = static_cast<int>(used->size()) - xr[k].revs;
    for (int n = 0; n < xr[k].revs; ++n) {
      for (int j = 0; j < S; ++j) {
        const double px = xr[k].value_m[n * S + j], py = yr[k].value_m[n * S + j];
        tracked.record.x.push_back((sy * px - sx * py) / det);
        tracked.record.y.push_back((cx * py - cy * px) / det);
      }
      tracked.record.rpm.push_back(rpm[k]);
      tracked.rev_index.push_back(first + n);
    }
  }
  return tracked;
}

}  // namespace

bool ImportSystem1(const std::string& x_path, const std::string& y_path,
                   const ImportOptions& options, Sweep* sweep, std::string* error) {
  std::string why;
  if (!options.IsValid(&why)) {
    *error = x_path + ": " + why;
    return false;
  }
  std::vector<System1Record> xr, yr;
  if (!ReadSystem1Csv(x_path, &xr, error) || !ReadSystem1Csv(y_path, &yr, error)) return false;
  std::vector<double> rpm;
  if (!PairRecords(xr, yr, options.direction, &rpm, error)) return false;

  const int S = xr.front().samples_per_rev, settle = options.hold_settle_revs;
  ReduceOptions ro = options.reduce;
  ro.samples_per_rev = S;
  ro.bin_rpm = 1e-3;           // one bin per hold: the holds' speeds differ (PairRecords)
  ro.speed_smoothing_revs = 1; // a hold's speed is constant; smoothing would mix holds
  ro.min_revs_per_bin = 1;
  std::vector<double> start_s;
  std::vector<std::uint8_t> used;
  const TrackedRecord tracked = HoldsRecord(xr, yr, rpm, settle, ro, &start_s, &used);
  ReducedSweep reduced;
  if (!ReduceTracked(tracked, options.direction, ro, &reduced, &why)) {
    *error = x_path + " and " + y_path + ": " + why;
    return false;
  }
  if (reduced.bins.size() != xr.size()) {
    *error = x_path + " and " + y_path + ": " + std::to_string(xr.size()) + " holds reduced to " +
             std::to_string(reduced.bins.size()) + " bins";
    return false;
  }

  *sweep = Sweep();
  SweepInfo& in = sweep->info;
  in.name = options.name.empty() ? std::filesystem::path(x_path).stem().string() : options.name;
  if (!IsValidSweepName(in.name, &why)) {
    *error = x_path + ": " + why + "; give one with --name";
    return false;
  }
  in.clearance_m = options.clearance_m;
  in.direction = options.direction;
  in.probe_angle_x_deg = ro.probe_angle_x_deg;
  in.probe_angle_y_deg = ro.probe_angle_y_deg;
  in.source = std::filesystem::path(x_path).filename().string() + " + " +
              std::filesystem::path(y_path).filename().string() + " (System 1)";
  in.rig_m_kg = options.rig_m_kg;
  in.rig_c_kg_per_s = options.rig_c_kg_per_s;
  in.rig_k_N_per_m = options.rig_k_N_per_m;
  double step = 0.0;  // the smallest speed step between holds: the sweep's bin width
  for (std::size_t k = 1; k < rpm.size(); ++k) {
    const double d = std::fabs(rpm[k] - rpm[k - 1]);
    step = k == 1 ? d : std::min(step, d);
  }
  // Speeds from the X-axis step carry its rounding (49.9998 rpm for 50): 3 significant digits.
  if (step > 0.0) {
    const double unit = std::pow(10.0, std::floor(std::log10(step)) - 2);
    step = std::round(step / unit) * unit;
  }
  in.bin_rpm = step > 0.0 ? step : options.reduce.bin_rpm;
  in.samples_per_rev = S;
  in.slow_roll = std::string(SlowRollName(ro.slow_roll));
  in.noise_estimate_m = reduced.noise_estimate_m;
  in.hold_settle_revs = settle;
  in.findings.push_back("System 1 waveforms: " + std::to_string(xr.size()) + " holds of " +
                        std::to_string(S) + " samples/rev, " + FormatG(rpm.front(), 6) + " to " +
                        FormatG(rpm.back(), 6) + " rpm; timeline constructed with " +
                        std::to_string(settle) + " unmeasured revolutions before each hold");
  for (std::size_t k = 0; k < xr.size(); ++k) {
    if (xr[k].timestamp != yr[k].timestamp)
      in.findings.push_back("record " + std::to_string(k + 1) + ": x timestamp '" + xr[k].timestamp +
                            "', y timestamp '" + yr[k].timestamp + "'");
  }
  in.findings.insert(in.findings.end(), reduced.notes.begin(), reduced.notes.end());
  sweep->reduced = MakeReducedTable(reduced.bins);
  AddRevolutionSpans(reduced.first_rev, reduced.rev_count, &sweep->reduced);
  sweep->full_spectrum = MakeFullSpectrumTable(reduced.spectra);
  sweep->revolution_start_s = start_s;
  sweep->revolution_used = std::move(used);
  sweep->angle_start_s = std::move(start_s);  // exact: the fit's replay takes them as they are
  return true;
}

}  // namespace rubid
