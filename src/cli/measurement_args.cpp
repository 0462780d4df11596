#include "measurement_args.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "cli_common.h"
#include "rubid/measurements/shaft_angle.h"
#include "rubid/measurements/store.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/units.h"

namespace rubid::cli {
namespace {

bool PlainNumber(const std::string& s, double* v) {
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, *v);
  return ec == std::errc() && ptr == end;
}

std::string Trimmed(std::string s) {
  s.erase(0, s.find_first_not_of(" \t"));
  s.erase(s.find_last_not_of(" \t") + 1);
  return s;
}

}  // namespace

std::string Fixed(double v, int decimals) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(decimals);
  s << v;
  return s.str();
}

std::string SizeNote(const std::string& path) {
  std::error_code ec;
  if (path == "-" || !std::filesystem::is_regular_file(path, ec)) return "";
  const auto bytes = std::filesystem::file_size(path, ec);
  return ec ? "" : " (" + Fixed(bytes / 1e6, 2) + " MB)";
}

bool ParseClearance(const std::string& text, double* m, std::string* why) {
  if (!ParseQuantity(text, "length", m, why)) return false;
  if (!(*m > 0.0 && *m <= 0.01)) {
    *why = "clearance '" + text + "' is " + Fixed(*m * 1e3, 3) +
           " mm; a rub clearance is in (0, 10] mm (give a unit: 0.1mm, 100um)";
    return false;
  }
  return true;
}

bool ParseProbeAngles(const std::string& text, double* x, double* y, std::string* why) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) {
    *why = "probe angles '" + text + "': expected X_DEG,Y_DEG, e.g. 0,90 or -45,45";
    return false;
  }
  double* out[2] = {x, y};
  const std::string parts[2] = {Trimmed(text.substr(0, comma)), Trimmed(text.substr(comma + 1))};
  for (int i = 0; i < 2; ++i) {
    if (PlainNumber(parts[i], out[i])) continue;
    double rad = 0.0;
    if (!ParseQuantity(parts[i], "angle", &rad, why)) {
      *why = "probe angles '" + text + "': " + *why;
      return false;
    }
    *out[i] = rad * 180.0 / kPi;
  }
  return true;
}

bool ApplyRigSettings(const std::vector<std::string>& sets, ImportOptions* o, std::string* why) {
  for (const std::string& s : sets) {
    const auto eq = s.find('=');
    const std::string name = s.substr(0, eq);
    if (eq == std::string::npos || (name != "m" && name != "c" && name != "k")) {
      *why = "--set '" + s + "': import takes the rig parameters m, c, k as NAME=VALUE";
      return false;
    }
    double v = 0.0;
    if (!ParseParameterValue(name, s.substr(eq + 1), o->rig_k_N_per_m, &v, why)) return false;
    (name == "m" ? o->rig_m_kg : name == "c" ? o->rig_c_kg_per_s : o->rig_k_N_per_m) = v;
  }
  return true;
}

bool CheckStoreOutput(const std::string& out, bool append, const std::string& sweep_name,
                      const std::string& input, std::string* why) {
  try {
    PrepareOutput(out);
  } catch (const std::invalid_argument& e) {
    *why = e.what();
    return false;
  }
  std::error_code ec;
  if (!input.empty() && std::filesystem::exists(out, ec) &&
      std::filesystem::equivalent(input, out, ec)) {
    *why = "-o " + out + " is the input record itself; give another output file";
    return false;
  }
  // Before the work: an HDF5 store cannot go to a terminal, nor into a folder that is missing.
  if (!TemporaryFile(out).Ready(why)) return false;
  if (append && (out == "-" || (std::filesystem::exists(out, ec) &&
                                 !std::filesystem::is_regular_file(out, ec)))) {
    *why = "--append -o " + out + ": appending needs a store file (not standard output, a "
           "device or a FIFO)";
    return false;
  }
  if (!append || !std::filesystem::exists(out, ec)) return true;
  std::vector<Sweep> existing;
  if (!ReadStore(out, false, &existing, why)) {
    *why = "--append: " + *why;
    return false;
  }
  for (const Sweep& s : existing) {
    if (s.info.name == sweep_name) {
      *why = "--append: a sweep named '" + sweep_name + "' exists in " + out +
             " (give another with --name)";
      return false;
    }
  }
  return true;
}

// The shaft-angle estimate: how far the detected marks scatter about it (against the sample
// grid's quantisation) and the speed-profile breaks it found. Stores from before the estimate
// get it made now.
static std::string DescribeShaftAngle(const Sweep& sw) {
  if (sw.revolution_start_s.size() < 2) return "";
  const std::vector<std::uint8_t> detected = DetectedMarks(sw.revolution_start_s, sw.revolution_used);
  std::vector<double> marks = sw.angle_start_s, breaks = sw.angle_breaks_rev;
  std::string when = "";
  if (marks.empty()) {
    ShaftAngle a;
    std::string why;
    if (!EstimateShaftAngle(sw.revolution_start_s, detected, ShaftAngleOptions(), &a, &why))
      return "  shaft angle: " + why + "\n";
    marks = a.start_s, breaks = a.breaks_rev;
    when = " (estimated now: the store predates revolutions/angle_start_s)";
  }
  double ss = 0.0;
  int n = 0;
  for (std::size_t j = 0; j < marks.size(); ++j)
    if (detected[j]) ss += std::pow(sw.revolution_start_s[j] - marks[j], 2), ++n;
  std::ostringstream s;
  s << "  shaft angle" << when << ": detected marks scatter " << Fixed(std::sqrt(ss / n) * 1e6, 1)
    << " us rms about it";
  if (sw.angle_sample_interval_s > 0.0)
    s << " (quantisation " << Fixed(sw.angle_sample_interval_s / std::sqrt(12.0) * 1e6, 1)
      << " us rms at " << Fixed(1.0 / sw.angle_sample_interval_s, 0) << " Hz)";
  s << "; " << breaks.size() << " speed-profile break" << (breaks.size() == 1 ? "" : "s");
  for (std::size_t i = 0; i < breaks.size(); ++i) {
    const int r = std::clamp(static_cast<int>(breaks[i]), 0, static_cast<int>(marks.size()) - 1);
    s << (i == 0 ? " at revolution " : ", ") << Fixed(breaks[i], 1) << " (t = "
      << Fixed(marks[r], 3) << " s)";
  }
  s << "\n";
  return s.str();
}

std::string DescribeSweep(const Sweep& sw, bool verbose) {
  const SweepInfo& in = sw.info;
  std::ostringstream s;
  s << "sweep '" << in.name << "': " << (in.synthetic ? "SYNTHETIC" : "measured")
    << ", clearance " << Fixed(in.clearance_m * 1e3, 3) << " mm, direction "
    << DirectionName(in.direction);
  const ReducedColumn* speed = sw.reduced.Find("speed_rpm");
  if (speed && !speed->values.empty()) {
    const auto [lo, hi] = std::minmax_element(speed->values.begin(), speed->values.end());
    s << ", " << Fixed(*lo, 0) << "-" << Fixed(*hi, 0) << " rpm";
  }
  if (!sw.revolution_used.empty()) {
    const auto used = std::count(sw.revolution_used.begin(), sw.revolution_used.end(), 1);
    s << ", " << sw.revolution_used.size() << " revolutions (" << used << " used)";
  } else if (const ReducedColumn* n = sw.reduced.Find("n_revs")) {
    double total = 0.0;
    for (double v : n->values) total += v;
    s << ", " << Fixed(total, 0) << " revolutions";
  }
  s << ", " << sw.reduced.rows() << " bins";
  for (const char* col : {"pp_x_um", "pp_y_um"}) {
    const ReducedColumn* c = sw.reduced.Find(col);
    if (c && !c->values.empty())
      s << ", max " << std::string(col).substr(0, 4) << " "
        << Fixed(*std::max_element(c->values.begin(), c->values.end()), 1) << " um";
  }
  s << ", " << in.findings.size() << " finding" << (in.findings.size() == 1 ? "" : "s") << "\n";
  if (!verbose) return s.str();
  s << "  source " << (in.source.empty() ? "-" : in.source) << "; probes x " << in.probe_angle_x_deg
    << " deg, y " << in.probe_angle_y_deg << " deg; rig m " << in.rig_m_kg << " kg, c "
    << in.rig_c_kg_per_s << " kg/s, k " << in.rig_k_N_per_m / 1e3 << " N/mm\n";
  if (in.samples_per_rev > 0)
    s << "  reduced in " << in.bin_rpm << " rpm bins, " << in.samples_per_rev
      << " samples/rev, slow roll " << in.slow_roll << "; probe noise estimate "
      << Fixed(in.noise_estimate_m * 1e6, 2) << " um rms\n";
  s << "  raw channels: "
    << (sw.raw_samples > 0 ? std::to_string(sw.raw_samples) + " samples" : std::string("none"))
    << "\n";
  if (in.hold_settle_revs > 0)
    s << "  stepped sweep: " << sw.reduced.rows() << " holds, each replayed after "
      << in.hold_settle_revs << " unmeasured revolutions at its speed (constructed timeline)\n";
  else
    s << DescribeShaftAngle(sw);
  if (!in.synthesis.empty()) {
    // name=value pairs, wrapped; the command that made it on a line of its own.
    std::string line = "  synthesised with:", command;
    for (const NamedValue& nv : in.synthesis) {
      std::ostringstream v;
      std::visit([&](const auto& x) { v << x; }, nv.value);
      if (nv.name == "command") {
        command = v.str();
        continue;
      }
      const std::string item = " " + nv.name + "=" + v.str();
      if (line.size() + item.size() > 100) {
        s << line << "\n";
        line = "   ";
      }
      line += item;
    }
    s << line << "\n";
    if (!command.empty()) s << "  made by: " << command << "\n";
  }
  const std::size_t shown = std::min<std::size_t>(in.findings.size(), 12);
  for (std::size_t i = 0; i < shown; ++i) s << "  - " << in.findings[i] << "\n";
  if (shown < in.findings.size())
    s << "  ... and " << in.findings.size() - shown << " more findings\n";
  return s.str();
}

}  // namespace rubid::cli
