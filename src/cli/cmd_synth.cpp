// rubid synth: a simulated run-up (or run-down) recorded like a rig's: probe noise, keyphasor
// notch, CSV; then imported through the same code path as `rubid import`, marked synthetic.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "measurement_args.h"
#include "rubid/measurements/import.h"
#include "rubid/measurements/store.h"
#include "rubid/measurements/synth.h"
#include "rubid/util/units.h"

namespace rubid::cli {
namespace {

struct SynthArgs {
  std::string law = "piecewise", clearance, direction, noise = "1um", name, out, csv;
  std::string probe_angles = "0,90";
  std::vector<std::string> sets;
  double from = 1200.0, to = 2100.0, rate = 20.0, sample_rate = 2560.0, kp_noise = 0.05;
  double bin_rpm = 10.0, rtol = 1e-9;
  int samples_per_rev = 128, settle_revs = 200;
  std::uint64_t seed = 1;
  bool append = false;
};

// The command as it could be typed again (for the file's record of how it was made).
std::string CommandLine(const SynthArgs& a) {
  std::ostringstream s;
  s.precision(10);
  s << "rubid synth --law " << a.law;
  for (const auto& v : a.sets) s << " --set " << v;
  s << " --clearance " << a.clearance << " --from " << a.from << " --to " << a.to << " --rate "
    << a.rate;
  if (!a.direction.empty()) s << " --direction " << a.direction;
  s << " --sample-rate " << a.sample_rate << " --noise " << a.noise << " --keyphasor-noise "
    << a.kp_noise << " --seed " << a.seed << " --settle-revs " << a.settle_revs << " --rtol "
    << a.rtol << " --probe-angles " << a.probe_angles;
  return s.str();
}

// Removes a file on scope exit (the CSV when the user did not ask to keep it).
struct RemoveOnExit {
  std::string path;
  ~RemoveOnExit() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove(path, ec);
  }
};

int RunSynth(const SynthArgs& a) {
  auto fail = [](const std::string& msg) {
    std::cerr << "rubid synth: error: " << msg << "\n";
    return 1;
  };
  SynthOptions o;
  std::string why;
  for (const auto& s : a.sets)
    if (s.rfind("d=", 0) == 0) return fail("--set '" + s + "': give the clearance with --clearance");
  try {
    o.model = ModelFromArgs(a.law, a.sets);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  if (!ParseClearance(a.clearance, &o.model.d, &why)) return fail("--clearance: " + why);
  o.direction = a.rate < 0 ? SweepDirection::kDown : SweepDirection::kUp;
  if (!a.direction.empty()) {
    SweepDirection d;
    if (!ParseDirection(a.direction, &d)) return fail("--direction '" + a.direction + "': use up or down");
    if (a.rate < 0 && d == SweepDirection::kUp) return fail("--rate < 0 is a run-down, but --direction is up");
    o.direction = d;
  }
  o.from_rpm = a.from;
  o.to_rpm = a.to;
  o.rate_rpm_per_s = std::abs(a.rate);
  o.sample_rate_hz = a.sample_rate;
  if (!ParseQuantity(a.noise, "length", &o.noise_m, &why)) return fail("--noise: " + why);
  o.keyphasor_noise_V = a.kp_noise;
  o.seed = a.seed;
  o.settle_revs = a.settle_revs;
  o.integrator.rtol = a.rtol;
  if (!ParseProbeAngles(a.probe_angles, &o.probe_angle_x_deg, &o.probe_angle_y_deg, &why))
    return fail("--probe-angles: " + why);
  if (!o.IsValid(&why)) return fail(why);

  ImportOptions io;
  io.name = a.name.empty() ? std::filesystem::path(a.out).stem().string() : a.name;
  io.clearance_m = o.model.d;
  io.direction = o.direction;
  io.rig_m_kg = o.model.m;
  io.rig_c_kg_per_s = o.model.c;
  io.rig_k_N_per_m = o.model.k;
  io.reduce.bin_rpm = a.bin_rpm;
  io.reduce.samples_per_rev = a.samples_per_rev;
  io.reduce.probe_angle_x_deg = o.probe_angle_x_deg;
  io.reduce.probe_angle_y_deg = o.probe_angle_y_deg;
  if (!io.IsValid(&why)) return fail(why);
  // Before the simulation: a record that fits in memory, outputs that can be written.
  const double samples_wanted = o.sample_rate_hz * std::abs(a.to - a.from) / o.rate_rpm_per_s;
  if (samples_wanted > 5e7)
    return fail("--rate " + Fixed(a.rate, 6) + " rpm/s over " + Fixed(std::abs(a.to - a.from), 0) +
                " rpm at " + Fixed(a.sample_rate, 0) + " Hz: " + Fixed(samples_wanted, 0) +
                " samples, more than 50000000 (a faster --rate or a lower --sample-rate)");
  if (!CheckStoreOutput(a.out, a.append, io.name, "", &why)) return fail(why);
  if (!a.csv.empty()) {
    namespace fs = std::filesystem;
    if (fs::absolute(a.csv).lexically_normal() == fs::absolute(a.out).lexically_normal())
      return fail("--csv and -o name the same file, " + a.out);
    try {
      PrepareOutput(a.csv, "--csv");
    } catch (const std::invalid_argument& e) {
      return fail(e.what());
    }
  }

  const auto t0 = std::chrono::steady_clock::now();
  RawRecord record;
  SimulationStats stats;
  if (!SynthesizeRecord(o, &record, &stats, &why)) return fail("simulation: " + why);
  const auto t1 = std::chrono::steady_clock::now();

  // The CSV goes to a temporary (next to --csv, else next to the output) and is renamed to
  // --csv only once the store is written, so a failure leaves neither behind.
  const std::filesystem::path near(a.csv.empty() ? a.out : a.csv);
  RemoveOnExit tmp_csv{(near.parent_path() / ("." + near.stem().string() + ".synth-" +
                                              std::to_string(getpid()) + ".csv")).string()};
  const std::string csv = tmp_csv.path;
  if (!WriteRawCsv(record, csv, &why)) return fail(why);
  const std::size_t samples = record.size();
  record = RawRecord();  // the import reads the CSV back, as for a recorded file

  Sweep sweep;
  if (!ImportCsv(csv, io, &sweep, &why)) return fail("importing the synthetic record: " + why);
  sweep.info.synthetic = true;
  sweep.info.source = a.csv.empty() ? "rubid synth (CSV not kept)"
                                    : std::filesystem::path(a.csv).filename().string();
  sweep.info.synthesis = SynthesisAttributes(o);
  sweep.info.synthesis.push_back({"command", CommandLine(a)});
  std::vector<Sweep> sweeps(1);
  sweeps[0] = std::move(sweep);
  const bool ok = a.append ? AppendSweep(a.out, sweeps[0], StoreOptions(), &why)
                           : WriteStore(a.out, sweeps, StoreOptions(), &why);
  if (!ok) return fail(why);
  if (!a.csv.empty()) {
    std::error_code ec;
    std::filesystem::rename(csv, a.csv, ec);
    if (ec) return fail(a.csv + ": cannot write: " + ec.message());
  }
  const auto t2 = std::chrono::steady_clock::now();

  sweeps[0].raw_samples = samples;
  std::cout << "simulated " << Fixed(std::abs(a.to - a.from) / o.rate_rpm_per_s, 1) << " s ("
            << samples << " samples, " << stats.steps << " steps, " << stats.events
            << " contact events) in " << Fixed(std::chrono::duration<double>(t1 - t0).count(), 2)
            << " s; CSV + import + store in "
            << Fixed(std::chrono::duration<double>(t2 - t1).count(), 2) << " s\n";
  std::cout << DescribeSweep(sweeps[0], true);
  std::cout << (a.append ? "appended to " : "wrote ") << a.out << " ("
            << Fixed(std::filesystem::file_size(a.out) / 1e6, 2) << " MB)";
  if (!a.csv.empty()) std::cout << " and " << a.csv;
  std::cout << "\n";
  return 0;
}

}  // namespace

void RegisterSynth(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Make a SYNTHETIC measured sweep: simulate a continuous run-up/run-down, add probe noise\n"
      "and a keyphasor notch, write the CSV, and import it like a recorded one (marked synthetic,\n"
      "with the generating parameters, noise and seed in the file).");
  cmd->add_option("--law", a->law, "contact law: piecewise, rebound, hunt-crossley, kelvin-voigt")->capture_default_str();
  cmd->add_option("--set", a->sets, "model parameter NAME=VALUE with units (Kc=2000k, mu=0.1, e=36um)");
  cmd->add_option("--clearance", a->clearance, "clearance to the protrusion, e.g. 0.1mm")->required();
  cmd->add_option("--from", a->from, "speed range start, rpm")->capture_default_str();
  cmd->add_option("--to", a->to, "speed range end, rpm")->capture_default_str();
  cmd->add_option("--rate", a->rate, "ramp rate, rpm/s (negative: run-down)")->capture_default_str();
  cmd->add_option("--direction", a->direction, "up (from the lower speed) or down (from the upper)");
  cmd->add_option("--sample-rate", a->sample_rate, "acquisition rate, Hz")->capture_default_str();
  cmd->add_option("--noise", a->noise, "probe noise, rms (Gaussian)")->capture_default_str();
  cmd->add_option("--keyphasor-noise", a->kp_noise, "keyphasor noise, V rms")->capture_default_str();
  cmd->add_option("--seed", a->seed, "random seed (std::mt19937_64)")->capture_default_str();
  cmd->add_option("--settle-revs", a->settle_revs, "revolutions settled at the start speed")->capture_default_str();
  cmd->add_option("--rtol", a->rtol, "integrator relative tolerance")->capture_default_str();
  cmd->add_option("--probe-angles", a->probe_angles, "probe axes X_DEG,Y_DEG the record is seen along")
      ->capture_default_str();
  cmd->add_option("--bin-rpm", a->bin_rpm, "speed bin width of the import, rpm")->capture_default_str();
  cmd->add_option("--samples-per-rev", a->samples_per_rev, "order-tracked samples per revolution")
      ->capture_default_str();
  cmd->add_option("--name", a->name, "sweep name (default: the output file name)");
  cmd->add_option("--csv", a->csv, "also keep the raw record as this CSV");
  cmd->add_flag("--append", a->append, "add the sweep to an existing store");
  cmd->add_option("-o,--output", a->out, "measurement store to write (HDF5)")->required();
  cmd->callback([a] { ExitCode() = RunSynth(*a); });
}

}  // namespace rubid::cli
