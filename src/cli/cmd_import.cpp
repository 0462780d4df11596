// rubid import: a raw CSV record -> order-tracked, reduced sweep in a measurement store.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "measurement_args.h"
#include "rubid/features/import.h"
#include "rubid/measurements/store.h"
#include "rubid/features/system1.h"

namespace rubid::cli {
namespace {

struct ImportArgs {
  std::vector<std::string> csv;
  std::string format = "auto";
  int settle_revs = 100;
  bool settle_given = false;  // --settle-revs on the command line (System 1 only)
  std::string out, clearance, direction, name, probe_angles = "0,90", slow_roll = "off";
  double bin_rpm = 10.0, slow_roll_rpm = 0.0;
  int samples_per_rev = 128;
  bool append = false, no_raw = false, no_despike = false;
  std::vector<std::string> sets;
};

// --format: rubid (one CSV with time_s and a speed reference), system1 (two System 1 / ADRE
// exports, x probe then y probe), or auto (System 1 when the first file's header says so).
bool ChooseFormat(const ImportArgs& a, bool* system1, std::string* why) {
  if (a.format != "auto" && a.format != "rubid" && a.format != "system1") {
    *why = "--format '" + a.format + "': use auto, rubid or system1";
    return false;
  }
  // A pipe or standard input can be read once: the format is not sniffed from it.
  std::error_code ec;
  const auto rereadable = [&ec](const std::string& f) {
    return std::filesystem::is_regular_file(f, ec);
  };
  if (a.format == "auto" && std::filesystem::exists(a.csv.front(), ec) &&
      !std::filesystem::is_directory(a.csv.front(), ec) && !rereadable(a.csv.front())) {
    *why = a.csv.front() + ": a pipe or device can be read only once, so its format is not "
           "detected: give --format rubid or --format system1";
    return false;
  }
  std::string not_s1;
  *system1 = a.format == "system1" || (a.format == "auto" && IsSystem1Csv(a.csv.front(), &not_s1));
  if (*system1) {
    if (a.format == "system1") {
      for (const std::string& f : a.csv) {
        if (!rereadable(f)) continue;  // checked as it is read
        if (!IsSystem1Csv(f, why)) {
          *why = "--format system1: " + *why;
          return false;
        }
      }
    }
    if (a.csv.size() != 2) {
      *why = "System 1 waveforms: give two files, the x probe's then the y probe's (got " +
             std::to_string(a.csv.size()) + ")";
      return false;
    }
    return true;
  }
  if (a.csv.size() != 1) {
    *why = "a rubid CSV record holds both probes: give one file (got " + std::to_string(a.csv.size()) +
           "; two System 1 exports start with 'Machine Name,...', see --format)";
    return false;
  }
  return true;
}

int RunImport(const ImportArgs& a) {
  auto fail = [](const std::string& msg) {
    std::cerr << "rubid import: error: " << msg << "\n";
    return 1;
  };
  ImportOptions o;
  std::string why;
  if (!ParseClearance(a.clearance, &o.clearance_m, &why)) return fail("--clearance: " + why);
  if (!ParseDirection(a.direction, &o.direction))
    return fail("--direction '" + a.direction + "': use up or down");
  if (!ParseProbeAngles(a.probe_angles, &o.reduce.probe_angle_x_deg, &o.reduce.probe_angle_y_deg, &why))
    return fail("--probe-angles: " + why);
  if (!ParseSlowRoll(a.slow_roll, &o.reduce.slow_roll))
    return fail("--slow-roll '" + a.slow_roll + "': use off, vector or waveform");
  if (!ApplyRigSettings(a.sets, &o, &why)) return fail(why);
  o.reduce.slow_roll_rpm = a.slow_roll_rpm;
  o.reduce.bin_rpm = a.bin_rpm;
  o.reduce.samples_per_rev = a.samples_per_rev;
  o.name = a.name;
  o.keep_raw = !a.no_raw;
  o.despike.enabled = !a.no_despike;
  if (!o.IsValid(&why)) return fail(why);
  if (a.slow_roll_rpm != 0.0 && o.reduce.slow_roll == SlowRoll::kOff)
    return fail("--slow-roll-rpm " + Fixed(a.slow_roll_rpm, 0) +
                " without --slow-roll vector or waveform: no compensation would use it");
  o.hold_settle_revs = a.settle_revs;
  bool system1 = false;
  if (!ChooseFormat(a, &system1, &why)) return fail(why);
  if (!system1 && a.settle_given)
    return fail("--settle-revs: only for System 1 waveforms (holds); a rubid CSV is one record");
  if (!o.IsValid(&why)) return fail(why);
  const std::string& csv = a.csv.front();
  const std::string name = a.name.empty() ? std::filesystem::path(csv).stem().string() : a.name;
  for (const std::string& in : a.csv)
    if (!CheckStoreOutput(a.out, a.append, name, in, &why)) return fail(why);

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Sweep> sweeps(1);  // a vector, so that writing does not copy the raw channels
  Sweep& sweep = sweeps[0];
  if (system1 ? !ImportSystem1(a.csv[0], a.csv[1], o, &sweep, &why) : !ImportCsv(csv, o, &sweep, &why))
    return fail(why);
  const auto t1 = std::chrono::steady_clock::now();
  const bool ok = a.append ? AppendSweep(a.out, sweep, StoreOptions(), &why)
                           : WriteStore(a.out, sweeps, StoreOptions(), &why);
  if (!ok) return fail(why);
  const auto t2 = std::chrono::steady_clock::now();

  // Bytes read: known for files; a pipe's size is not, and the rate is then left out.
  double mb = 0.0;
  bool sized = true;
  for (const std::string& in : a.csv) {
    std::error_code ec;
    sized = sized && std::filesystem::is_regular_file(in, ec);
    if (sized) mb += std::filesystem::file_size(in, ec) / 1e6;
  }
  const double read_s = std::chrono::duration<double>(t1 - t0).count();
  const double write_s = std::chrono::duration<double>(t2 - t1).count();
  // With -o - the store is standard output: the summary goes to stderr.
  std::ostream& info = IsStdout(a.out) ? std::cerr : std::cout;
  info << csv << (system1 ? " + " + a.csv[1] : "") << ": "
       << (system1 ? std::to_string(sweep.reduced.rows()) + " System 1 records"
                   : std::to_string(sweep.raw ? sweep.raw->size() : 0) + " samples") << ", "
       << (sized ? Fixed(mb, 1) + " MB " : std::string()) << "read and reduced in "
       << Fixed(read_s, 2) << " s"
       << (sized ? " (" + Fixed(mb / std::max(read_s, 1e-9), 0) + " MB/s)" : std::string())
       << ", stored in " << Fixed(write_s, 2) << " s\n";
  sweep.raw_samples = sweep.raw ? sweep.raw->size() : 0;
  info << DescribeSweep(sweep, true);
  info << (a.append ? "appended to " : "wrote ") << a.out << SizeNote(a.out) << "\n";
  return 0;
}

}  // namespace

void RegisterImport(CLI::App& app) {
  auto args = std::make_shared<ImportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "import",
      "Import a raw gap-sensor record (CSV: time_s, x_<unit>, y_<unit>, keyphasor_V or speed_rpm;\n"
      "units m, mm, um, mil) into a measurement store: revolutions from the keyphasor, order\n"
      "tracking, reduction per speed bin (pk-pk, 1X/2X/3X, 1/2X, 1/3X, orbit centre, period).\n"
      "Or two Bently System 1 / ADRE waveform exports (x probe, y probe): a stepped sweep, one\n"
      "bin per record speed.");
  cmd->add_option("csv", args->csv,
                  "raw record, CSV; or two System 1 / ADRE waveform exports, x probe then y probe")
      ->required();
  cmd->add_option("--format", args->format,
                  "input format: auto (System 1 when the header says so), rubid, system1")
      ->capture_default_str();
  CLI::Option* settle = cmd->add_option("--settle-revs", args->settle_revs,
                  "System 1: unmeasured revolutions at each hold's speed before its record, for "
                  "the fit's replay")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->out, "measurement store to write (HDF5)")->required();
  cmd->add_option("--clearance", args->clearance, "clearance to the protrusion, e.g. 0.1mm")->required();
  cmd->add_option("--direction", args->direction, "sweep direction: up (run-up) or down (run-down)")
      ->required();
  cmd->add_option("--name", args->name, "sweep name (default: the CSV file name)");
  cmd->add_option("--bin-rpm", args->bin_rpm, "speed bin width, rpm")->capture_default_str();
  cmd->add_option("--samples-per-rev", args->samples_per_rev,
                  "order-tracked samples per revolution")->capture_default_str();
  cmd->add_option("--probe-angles", args->probe_angles,
                  "probe axes X_DEG,Y_DEG from horizontal toward the protrusion (RK-4: -45,45)")
      ->capture_default_str();
  cmd->add_option("--slow-roll", args->slow_roll, "slow-roll compensation: off, vector, waveform")
      ->capture_default_str();
  cmd->add_option("--slow-roll-rpm", args->slow_roll_rpm,
                  "slow-roll speed, rpm (default: the slowest bin)");
  cmd->add_option("--set", args->sets, "rig parameter NAME=VALUE stored with the sweep: m, c, k");
  cmd->add_flag("--append", args->append, "add the sweep to an existing store");
  cmd->add_flag("--no-raw", args->no_raw, "do not store the raw channels");
  cmd->add_flag("--no-despike", args->no_despike,
                "do not remove probe spikes (Hampel filter, local quadratic of 13 samples, 6 sigma)");
  cmd->callback([args, settle] {
    args->settle_given = settle->count() > 0;
    for (std::string& f : args->csv)
      if (f == "-") f = "/dev/stdin";  // `-` reads standard input, as a stream
    ExitCode() = RunImport(*args);
  });
}

}  // namespace rubid::cli
