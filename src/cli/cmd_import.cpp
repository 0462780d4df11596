// rubid import: a raw CSV record -> order-tracked, reduced sweep in a measurement store.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "measurement_args.h"
#include "rubid/measurements/import.h"
#include "rubid/measurements/store.h"

namespace rubid::cli {
namespace {

struct ImportArgs {
  std::string csv, out, clearance, direction, name, probe_angles = "0,90", slow_roll = "off";
  double bin_rpm = 10.0, slow_roll_rpm = 0.0;
  int samples_per_rev = 128;
  bool append = false, no_raw = false, no_despike = false;
  std::vector<std::string> sets;
};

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
  const std::string name = a.name.empty() ? std::filesystem::path(a.csv).stem().string() : a.name;
  if (!CheckStoreOutput(a.out, a.append, name, a.csv, &why)) return fail(why);

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Sweep> sweeps(1);  // a vector, so that writing does not copy the raw channels
  Sweep& sweep = sweeps[0];
  if (!ImportCsv(a.csv, o, &sweep, &why)) return fail(why);
  const auto t1 = std::chrono::steady_clock::now();
  const bool ok = a.append ? AppendSweep(a.out, sweep, StoreOptions(), &why)
                           : WriteStore(a.out, sweeps, StoreOptions(), &why);
  if (!ok) return fail(why);
  const auto t2 = std::chrono::steady_clock::now();

  const double mb = std::filesystem::file_size(a.csv) / 1e6;
  const double read_s = std::chrono::duration<double>(t1 - t0).count();
  const double write_s = std::chrono::duration<double>(t2 - t1).count();
  // With -o - the store is standard output: the summary goes to stderr.
  std::ostream& info = IsStdout(a.out) ? std::cerr : std::cout;
  info << a.csv << ": " << (sweep.raw ? sweep.raw->size() : 0) << " samples, "
       << Fixed(mb, 1) << " MB read and reduced in " << Fixed(read_s, 2) << " s ("
       << Fixed(mb / std::max(read_s, 1e-9), 0) << " MB/s), stored in " << Fixed(write_s, 2)
       << " s\n";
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
      "tracking, reduction per speed bin (pk-pk, 1X/2X/3X, 1/2X, 1/3X, orbit centre, period).");
  cmd->add_option("csv", args->csv, "raw record, CSV")->required();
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
  cmd->callback([args] { ExitCode() = RunImport(*args); });
}

}  // namespace rubid::cli
