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
#include "rubid/features/import.h"
#include "rubid/measurements/store.h"
#include "rubid/simulate/synth.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/output_path.h"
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
  bool append = false, no_despike = false;
  // DAQ-like records (defaults: the clean record).
  std::string keyphasor = "notch", start = "settled", dwell = "0s", record_start = "0s";
  std::string spike = "0um", runout = "0um", truth;
  double ttl_high = 5.0, ttl_width_deg = 5.0, spike_rate = 0.0, drop_pulses = 0.0;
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
  // The DAQ-like options only when used, so that a clean record's command reads as before.
  if (a.keyphasor != "notch")
    s << " --keyphasor " << a.keyphasor << " --ttl-high " << a.ttl_high << " --ttl-width " << a.ttl_width_deg;
  if (a.start != "settled") s << " --start " << a.start;
  if (a.dwell != "0s") s << " --dwell " << a.dwell;
  if (a.record_start != "0s") s << " --record-start " << a.record_start;
  if (a.spike_rate != 0.0) s << " --spike-rate " << a.spike_rate << " --spike " << a.spike;
  if (a.drop_pulses != 0.0) s << " --drop-pulses " << a.drop_pulses;
  if (a.runout != "0um") s << " --runout " << a.runout;
  if (a.no_despike) s << " --no-despike";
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

// Where the record's CSV waits for the import when no --csv keeps it: beside the store (its
// file system has room for it), or in the temporary folder when the store goes to a stream.
std::string ScratchCsvPath(const std::string& out) {
  namespace fs = std::filesystem;
  const std::string name = ".synth-" + std::to_string(getpid()) + ".csv";
  OutputTarget t;
  std::string why;
  if (ResolveOutput(out, &t, &why) && t.kind == OutputKind::kFile) {
    const fs::path p(t.path);
    return (p.parent_path() / ("." + p.stem().string() + name)).string();
  }
  std::error_code ec;
  const fs::path tmp = fs::temp_directory_path(ec);
  return ((ec ? fs::path("/tmp") : tmp) / ("rubid" + name)).string();
}

// The options that make the record look like a DAQ's (keyphasor, start, artefacts).
bool ApplyDaqOptions(const SynthArgs& a, SynthOptions* o, std::string* why) {
  auto fail = [&](const std::string& m) { *why = m; return false; };
  std::string w;
  if (!ParseSynthKeyphasor(a.keyphasor, &o->keyphasor))
    return fail("--keyphasor '" + a.keyphasor + "': use notch or ttl");
  if (!ParseSynthStart(a.start, &o->start)) return fail("--start '" + a.start + "': use settled, rest or rub");
  if (!ParseQuantity(a.dwell, "time", &o->dwell_s, &w)) return fail("--dwell: " + w);
  if (!ParseQuantity(a.record_start, "time", &o->record_start_s, &w)) return fail("--record-start: " + w);
  if (!ParseQuantity(a.spike, "length", &o->spike_m, &w)) return fail("--spike: " + w);
  if (!ParseQuantity(a.runout, "length", &o->runout_m, &w)) return fail("--runout: " + w);
  o->ttl_high_V = a.ttl_high;
  o->ttl_width_deg = a.ttl_width_deg;
  o->spike_rate_per_s = a.spike_rate;
  o->drop_pulses = a.drop_pulses;
  return true;
}

// The simulation's options from the command line (model, ramp, sampling, noise, DAQ options).
bool SynthOptionsFromArgs(const SynthArgs& a, SynthOptions* out, std::string* why) {
  auto fail = [&](const std::string& m) { *why = m; return false; };
  SynthOptions& o = *out;
  for (const auto& s : a.sets)
    if (s.rfind("d=", 0) == 0) return fail("--set '" + s + "': give the clearance with --clearance");
  try {
    o.model = ModelFromArgs(a.law, a.sets);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  std::string w;
  if (!ParseClearance(a.clearance, &o.model.d, &w)) return fail("--clearance: " + w);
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
  if (!ParseQuantity(a.noise, "length", &o.noise_m, &w)) return fail("--noise: " + w);
  o.keyphasor_noise_V = a.kp_noise;
  o.seed = a.seed;
  o.settle_revs = a.settle_revs;
  o.integrator.rtol = a.rtol;
  if (!ParseProbeAngles(a.probe_angles, &o.probe_angle_x_deg, &o.probe_angle_y_deg, &w))
    return fail("--probe-angles: " + w);
  return ApplyDaqOptions(a, &o, why) && o.IsValid(why);
}

// --csv and --truth: distinct from the store and from each other, in folders that can be written.
bool CheckSideOutputs(const SynthArgs& a, std::string* why) {
  namespace fs = std::filesystem;
  const auto same = [](const std::string& p, const std::string& q) {
    return !p.empty() && !q.empty() && fs::absolute(p).lexically_normal() == fs::absolute(q).lexically_normal();
  };
  if (same(a.csv, a.out)) return *why = "--csv and -o name the same file, " + a.out, false;
  if (same(a.truth, a.out) || same(a.truth, a.csv))
    return *why = "--truth names the same file as -o or --csv, " + a.truth, false;
  try {
    if (!a.csv.empty()) PrepareOutput(a.csv, "--csv");
    if (!a.truth.empty()) PrepareOutput(a.truth, "--truth");
  } catch (const std::invalid_argument& e) {
    return *why = e.what(), false;
  }
  return true;
}

// The import of the synthetic record: the model's clearance, direction, rig and probe angles.
ImportOptions ImportOptionsFor(const SynthArgs& a, const SynthOptions& o) {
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
  io.despike.enabled = !a.no_despike;
  return io;
}

int RunSynth(const SynthArgs& a) {
  auto fail = [](const std::string& msg) {
    std::cerr << "rubid synth: error: " << msg << "\n";
    return 1;
  };
  SynthOptions o;
  std::string why;
  if (!SynthOptionsFromArgs(a, &o, &why)) return fail(why);

  const ImportOptions io = ImportOptionsFor(a, o);
  if (!io.IsValid(&why)) return fail(why);
  // Before the simulation: a record that fits in memory, outputs that can be written.
  const double samples_wanted =
      o.sample_rate_hz * (o.dwell_s + std::abs(a.to - a.from) / o.rate_rpm_per_s - o.record_start_s);
  if (samples_wanted > 5e7)
    return fail("--rate " + Fixed(a.rate, 6) + " rpm/s over " + Fixed(std::abs(a.to - a.from), 0) +
                " rpm at " + Fixed(a.sample_rate, 0) + " Hz: " + Fixed(samples_wanted, 0) +
                " samples, more than 50000000 (a faster --rate or a lower --sample-rate)");
  if (!CheckStoreOutput(a.out, a.append, io.name, "", &why)) return fail(why);
  if (!CheckSideOutputs(a, &why)) return fail(why);

  const auto t0 = std::chrono::steady_clock::now();
  RawRecord record;
  SimulationStats stats;
  SynthTruth truth;
  if (!SynthesizeRecord(o, &record, &stats, &why, &truth)) return fail("simulation: " + why);
  const auto t1 = std::chrono::steady_clock::now();

  // The CSV goes to a temporary (that of --csv, beside the file it names; else beside the
  // store) and reaches --csv only once the store is written, so a failure leaves neither behind.
  std::unique_ptr<TemporaryFile> kept_csv;
  RemoveOnExit scratch_csv;
  if (!a.csv.empty()) {
    kept_csv = std::make_unique<TemporaryFile>(a.csv, /*binary=*/false);
    if (!kept_csv->Ready(&why)) return fail(why);
  } else {
    scratch_csv.path = ScratchCsvPath(a.out);
  }
  const std::string csv = kept_csv ? kept_csv->path() : scratch_csv.path;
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
  if (kept_csv && !kept_csv->Commit(&why)) return fail(why);
  if (!a.truth.empty() && !WriteTruthCsv(truth, a.truth, &why)) return fail(why);
  const auto t2 = std::chrono::steady_clock::now();

  sweeps[0].raw_samples = samples;
  // An output on standard output: the summary goes to stderr.
  std::ostream& info =
      IsStdout(a.out) || IsStdout(a.csv) || IsStdout(a.truth) ? std::cerr : std::cout;
  info << "simulated " << Fixed(o.dwell_s + std::abs(a.to - a.from) / o.rate_rpm_per_s, 1)
            << " s, recorded " << Fixed((samples - 1) / o.sample_rate_hz, 1) << " s ("
            << samples << " samples, " << stats.steps << " steps, " << stats.events
            << " contact events) in " << Fixed(std::chrono::duration<double>(t1 - t0).count(), 2)
            << " s; CSV + import + store in "
            << Fixed(std::chrono::duration<double>(t2 - t1).count(), 2) << " s\n";
  info << DescribeSweep(sweeps[0], true);
  info << (a.append ? "appended to " : "wrote ") << a.out << SizeNote(a.out);
  if (!a.csv.empty()) info << " and " << a.csv;
  if (!a.truth.empty()) info << " and " << a.truth;
  info << "\n";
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
  cmd->add_option("--keyphasor", a->keyphasor,
                  "keyphasor: notch (ramp edges, mark at half depth) or ttl (sampled square pulse, "
                  "mark at the rising edge)")->capture_default_str();
  cmd->add_option("--ttl-high", a->ttl_high, "TTL pulse level, V")->capture_default_str();
  cmd->add_option("--ttl-width", a->ttl_width_deg, "TTL pulse width, shaft deg")->capture_default_str();
  cmd->add_option("--start", a->start,
                  "start state: settled (linear steady state, settled), rest (x = y = 0 at the first "
                  "speed), rub (on the stop, settled)")->capture_default_str();
  cmd->add_option("--dwell", a->dwell, "hold at the first speed before the ramp, e.g. 4s")
      ->capture_default_str();
  cmd->add_option("--record-start", a->record_start,
                  "recording starts this long after the simulation (t = 0 of the record)")
      ->capture_default_str();
  cmd->add_option("--spike-rate", a->spike_rate, "probe spikes per second (Poisson)")->capture_default_str();
  cmd->add_option("--spike", a->spike, "probe spike height, e.g. 30um (1-3 samples, random sign)")
      ->capture_default_str();
  cmd->add_option("--drop-pulses", a->drop_pulses,
                  "fraction of revolutions without a keyphasor pulse, in [0, 0.3]")->capture_default_str();
  cmd->add_option("--runout", a->runout, "shaft runout, pk-pk (1X, 2X, a little 3X, 4X), e.g. 5um")
      ->capture_default_str();
  cmd->add_option("--truth", a->truth,
                  "write the exact mark times and states (CSV: mark, time_s, speed_rpm, x_um, y_um, "
                  "vx_mm_per_s, vy_mm_per_s, pulse)");
  cmd->add_flag("--no-despike", a->no_despike, "do not despike the probe channels at import");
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
