// rubid sweep: stepped or continuous sweeps through the critical speed, one row per speed.
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "cli_common.h"
#include "commands.h"
#include "rubid/measurements/store.h"
#include "rubid/simulate/sweep.h"
#include "rubid/util/output_path.h"
#include "rubid/util/units.h"
#include "rubid/features/feature_table.h"

namespace rubid::cli {
namespace {

struct SweepArgs {
  std::string law = "piecewise";
  std::vector<std::string> sets, vary;
  double from = 1000, to = 2200, step = 10;
  std::string direction = "up", start = "continue";
  int settle = 100, measure = 48, spr = 128;
  double ramp = 0;  // rpm/s; 0 = stepped
  std::string profile;  // CSV time_s,speed_rpm: a tabulated continuous sweep
  double bin = 10;
  std::vector<double> orbits;
  double rtol = 1e-9;
  bool numeric_only = false;
  bool sampled_peaks = false;
  bool step_given = false;  // --step on the command line (contradicts --ramp)
  int threads = 2;
  std::string out;
};

struct Job {
  std::string tag;  // "Kc=500k" for a family member, "" otherwise
  Model model;
  std::vector<std::pair<std::string, std::vector<SweepPoint>>> legs;  // direction, points
  std::string error;
};

std::vector<double> Speeds(double from, double to, double step) {
  std::vector<double> v;
  const int n = static_cast<int>(std::floor(std::abs(to - from) / step + 1e-9));
  for (int i = 0; i <= n; ++i) v.push_back(from + (to >= from ? 1 : -1) * step * i);
  return v;
}

// Reads a tabulated speed profile: a header naming time_s and speed_rpm, then numbers.
SpeedProfile ReadProfile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the speed profile");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) head.push_back(c);
  }
  int it = -1, ir = -1;
  for (size_t i = 0; i < head.size(); ++i) {
    if (head[i] == "time_s") it = static_cast<int>(i);
    if (head[i] == "speed_rpm") ir = static_cast<int>(i);
  }
  if (it < 0 || ir < 0) throw std::runtime_error(path + ":1: header must name time_s and speed_rpm");
  std::vector<double> t, rpm;
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    try {
      size_t used = 0;
      const double tv = std::stod(cells.at(it), &used);
      const double rv = std::stod(cells.at(ir));
      t.push_back(tv);
      rpm.push_back(rv);
    } catch (const std::exception&) {
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": not a number in time_s or speed_rpm");
    }
  }
  try {
    return SpeedProfile::Table(t, rpm);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

bool IsStorePath(const std::string& out) { return out.size() > 3 && out.substr(out.size() - 3) == ".h5"; }

SweepOptions MakeOptions(const SweepArgs& a) {
  SweepOptions o;
  o.settle_revs = a.settle;
  o.measure_revs = a.measure;
  o.samples_per_rev = a.spr;
  o.bin_rpm = a.bin;
  o.integrator.rtol = a.rtol;
  o.integrator.closed_form = !a.numeric_only;
  o.exact_peaks = !a.sampled_peaks;
  // A store gets each point's full spectrum, computed from its samples.
  o.keep_records = !a.orbits.empty() || IsStorePath(a.out);
  return o;
}

// Runs in a worker thread: anything thrown becomes the job's error (an exception escaping a
// std::thread would end the program).
void RunJobIn(const SweepArgs& a, Job* job);
void RunJob(const SweepArgs& a, Job* job) {
  try {
    RunJobIn(a, job);
  } catch (const std::exception& e) {
    job->error = e.what();
  }
}

void RunJobIn(const SweepArgs& a, Job* job) {
  SweepOptions o = MakeOptions(a);
  // Progress on stderr for anything longer than a few seconds.
  const auto t0 = std::chrono::steady_clock::now();
  auto last = std::make_shared<double>(0.0);
  o.progress = [t0, last, tag = job->tag](int done, int total) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (s > 3 && s - *last > 2) {
      *last = s;
      std::cerr << "rubid sweep: " << (tag.empty() ? "" : tag + ": ") << done << "/" << total
                << " speeds, " << static_cast<int>(s) << " s\n";
    }
  };
  const StartState start = a.start == "linear" ? StartState::kLinear : StartState::kRest;
  const double lo = std::min(a.from, a.to), hi = std::max(a.from, a.to);
  std::vector<std::string> dirs;
  if (a.direction == "both" || a.direction == "up") dirs.push_back("up");
  if (a.direction == "both" || a.direction == "down") dirs.push_back("down");
  Phase phase;
  if (!a.profile.empty()) {  // one continuous sweep along the table, in its own direction
    const SpeedProfile prof = ReadProfile(a.profile);
    std::vector<SweepPoint> pts;
    const double t_end = prof.end_time() - prof.start_time();
    const auto st = ContinuousSweep(job->model, prof, t_end, start, a.settle, o, &pts);
    if (!st.ok) {
      job->error = st.message;
      return;
    }
    const bool up = prof.Omega(prof.end_time()) >= prof.Omega(prof.start_time());
    job->legs.emplace_back(up ? "up" : "down", std::move(pts));
    return;
  }
  for (size_t i = 0; i < dirs.size(); ++i) {
    const bool up = dirs[i] == "up";
    std::vector<SweepPoint> pts;
    SimulationStatus st;
    if (a.ramp > 0) {
      const double rpm0 = up ? lo : hi;
      const SpeedProfile prof = SpeedProfile::Ramp(rpm0, up ? a.ramp : -a.ramp, (hi - lo) / a.ramp);
      st = ContinuousSweep(job->model, prof, (hi - lo) / a.ramp, start, a.settle, o, &pts);
    } else {
      const auto speeds = Speeds(up ? lo : hi, up ? hi : lo, a.step);
      // "both" continues the down leg from the top of the up leg unless --start says otherwise.
      const bool carry = i > 0 && a.start == "continue";
      if (!carry) st = Settle(job->model, speeds.front(), start, 0, o.integrator, &phase);
      if (st.ok) st = SteppedSweep(job->model, speeds, o, &phase, &pts);
    }
    if (!st.ok) {
      job->error = st.message;
      return;
    }
    job->legs.emplace_back(dirs[i], std::move(pts));
  }
}

void WriteRows(std::ostream& os, const std::vector<Job>& jobs, bool tagged) {
  os << (tagged ? "vary," : "")
     << "direction,speed_rpm,pp_x_um,pp_y_um,mean_x_um,mean_y_um,amp_1x_x_um,phase_1x_x_deg,"
        "amp_1x_y_um,phase_1x_y_deg,amp_2x_x_um,amp_2x_y_um,amp_3x_x_um,amp_3x_y_um,"
        "amp_half_x_um,amp_half_y_um,amp_third_x_um,amp_third_y_um,period_revs,n_revs\n";
  os.precision(10);
  for (const auto& job : jobs) {
    for (const auto& [dir, pts] : job.legs) {
      std::vector<double> px, py;
      for (const auto& p : pts) {
        px.push_back(p.features.phase_1x_x);
        py.push_back(p.features.phase_1x_y);
      }
      UnwrapPhaseDeg(&px);
      UnwrapPhaseDeg(&py);
      for (size_t i = 0; i < pts.size(); ++i) {
        const Features& f = pts[i].features;
        const double u = 1e6;
        if (tagged) os << job.tag << ',';
        os << dir << ',' << f.speed_rpm << ',' << f.pp_x * u << ',' << f.pp_y * u << ','
           << f.mean_x * u << ',' << f.mean_y * u << ',' << f.amp_1x_x * u << ',' << px[i] << ','
           << f.amp_1x_y * u << ',' << py[i] << ',' << f.amp_2x_x * u << ',' << f.amp_2x_y * u
           << ',' << f.amp_3x_x * u << ',' << f.amp_3x_y * u << ',' << f.amp_half_x * u << ','
           << f.amp_half_y * u << ',' << f.amp_third_x * u << ',' << f.amp_third_y * u << ','
           << f.period << ',' << f.n_revs << '\n';
      }
    }
  }
}

void WriteOrbits(std::ostream& os, const std::vector<Job>& jobs, const std::vector<double>& at,
                 bool tagged) {
  os << (tagged ? "vary," : "") << "direction,speed_rpm,sample,theta_deg,x_um,y_um,keyphasor\n";
  os.precision(10);
  for (const auto& job : jobs) {
    for (const auto& [dir, pts] : job.legs) {
      for (double want : at) {
        // The point nearest the requested speed; its last revolution(s), AC part.
        const SweepPoint* best = nullptr;
        for (const auto& p : pts) {
          if (!best || std::abs(p.features.speed_rpm - want) <
                           std::abs(best->features.speed_rpm - want)) best = &p;
        }
        if (!best || best->record.revs() == 0) continue;
        const int revs = std::min(best->record.revs(), 6);
        const Orbit orb = ExtractOrbit(best->record, best->record.revs() - revs, revs);
        const int spr = best->record.samples_per_rev;
        for (size_t j = 0; j < orb.x.size(); ++j) {
          if (tagged) os << job.tag << ',';
          os << dir << ',' << best->features.speed_rpm << ',' << j << ','
             << 360.0 * static_cast<double>(j % spr) / spr << ',' << orb.x[j] * 1e6 << ','
             << orb.y[j] * 1e6 << ',' << (j % spr == 0 ? 1 : 0) << '\n';
        }
      }
    }
  }
}

// The same sweeps in the measurement store's layout (synthetic, reduced table only), so a
// simulated sweep can be read wherever a measured one can.
void WriteStoreFile(const std::string& path, const std::vector<Job>& jobs, const SweepArgs& a) {
  std::vector<Sweep> sweeps;
  for (const auto& job : jobs) {
    for (const auto& [dir, pts] : job.legs) {
      Sweep sw;
      std::string tag = job.tag;
      for (char& ch : tag) {
        if (ch == '/' || ch == '=') ch = '_';
      }
      sw.info.name = (tag.empty() ? "" : tag + "_") + "sim_" + dir;
      sw.info.synthetic = true;
      sw.info.clearance_m = job.model.d;
      ParseDirection(dir, &sw.info.direction);
      sw.info.source = "rubid sweep (simulation, " + std::string(LawName(job.model.law)) + ")";
      sw.info.rig_m_kg = job.model.m;
      sw.info.rig_c_kg_per_s = job.model.c;
      sw.info.rig_k_N_per_m = job.model.k;
      sw.info.samples_per_rev = a.spr;
      sw.info.synthesis.push_back({"law", std::string(LawName(job.model.law))});
      Model m = job.model;
      for (const auto& name : ParameterNames()) {
        std::string unit(ParameterUnit(name));
        for (char& ch : unit) {
          if (ch == '/') ch = '_';
        }
        sw.info.synthesis.push_back({name + "_" + (unit == "-" ? "1" : unit), *FindParameter(m, name)});
      }
      sw.info.synthesis.push_back({"noise_m", 0.0});
      std::vector<Features> f;
      std::vector<FullSpectrum> spectra;
      for (const auto& p : pts) {
        f.push_back(p.features);
        if (p.record.revs() > 0) spectra.push_back(ComputeFullSpectrum(p.record));
      }
      sw.reduced = MakeReducedTable(f);
      if (spectra.size() == pts.size()) sw.full_spectrum = MakeFullSpectrumTable(spectra);
      sweeps.push_back(std::move(sw));
    }
  }
  std::string error;
  if (!WriteStore(path, sweeps, StoreOptions{}, &error)) throw std::runtime_error(error);
}

// Every setting is checked before any simulation starts, each with its own message.
void CheckArgs(const SweepArgs& a) {
  auto refuse = [](const std::string& why) { throw std::invalid_argument(why); };
  if (!(std::isfinite(a.from) && a.from > 0)) refuse("--from " + Num(a.from) + ": must be a finite speed > 0 rpm");
  if (!(std::isfinite(a.to) && a.to > 0)) refuse("--to " + Num(a.to) + ": must be a finite speed > 0 rpm");
  if (a.settle < 0) refuse("--settle-revs " + std::to_string(a.settle) + ": must be >= 0");
  if (a.measure < 1) refuse("--measure-revs " + std::to_string(a.measure) + ": must be >= 1");
  if (a.spr < 8 || a.spr > 4096)
    refuse("--samples-per-rev " + std::to_string(a.spr) + ": must be in [8, 4096]");
  if (a.threads < 1) refuse("--threads " + std::to_string(a.threads) + ": must be >= 1");
  double lo = std::min(a.from, a.to), hi = std::max(a.from, a.to);
  const int legs = a.direction == "both" ? 2 : 1;
  double revs = 0;  // simulated revolutions per sweep, to refuse a run of days
  if (!a.profile.empty()) {
    if (a.ramp != 0) refuse("--profile and --ramp: the profile gives the speed");
    if (a.step_given) refuse("--profile and --step: a profile sweep is continuous, not stepped");
    if (!(std::isfinite(a.bin) && a.bin > 0)) refuse("--bin-rpm " + Num(a.bin) + ": must be > 0 rpm");
    const SpeedProfile prof = ReadProfile(a.profile);  // its errors now, not after settling
    revs = a.settle + (prof.Theta(prof.end_time()) - prof.Theta(prof.start_time())) / (2 * kPi);
    lo = hi = RadPerSecToRpm(prof.Omega(prof.start_time()));
    for (double t : prof.knots()) {
      lo = std::min(lo, RadPerSecToRpm(prof.Omega(t)));
      hi = std::max(hi, RadPerSecToRpm(prof.Omega(t)));
    }
  } else if (a.ramp != 0) {
    if (!(std::isfinite(a.ramp) && a.ramp > 0))
      refuse("--ramp " + Num(a.ramp) + ": must be a rate > 0 rpm/s (--direction gives the sign)");
    if (a.step_given) refuse("--ramp and --step: a sweep is either continuous or stepped");
    if (!(hi > lo)) refuse("--ramp: --from and --to must differ (both are " + Num(lo) + " rpm)");
    if (!(std::isfinite(a.bin) && a.bin > 0)) refuse("--bin-rpm " + Num(a.bin) + ": must be > 0 rpm");
    revs = legs * (a.settle + 0.5 * (lo + hi) / 60.0 * (hi - lo) / a.ramp);
  } else {
    if (!(std::isfinite(a.step) && a.step > 0))
      refuse("--step " + Num(a.step) + ": must be > 0 rpm (or give --ramp for a continuous sweep)");
    const double speeds = std::floor((hi - lo) / a.step + 1e-9) + 1;
    if (speeds > 100000)
      refuse("--from " + Num(a.from) + " --to " + Num(a.to) + " --step " + Num(a.step) + ": " +
             Num(speeds) + " speeds, more than 100000");
    revs = legs * speeds * (a.settle + a.measure) + a.settle;
  }
  if (revs > 1e7)
    refuse("this sweep would simulate " + Num(revs) + " revolutions (more than 1e7, hours of "
           "work): fewer speeds, --settle-revs, --measure-revs or a faster --ramp");
  for (double rpm : a.orbits) {
    if (!(rpm >= lo - 0.5 * std::max(a.step, a.bin) && rpm <= hi + 0.5 * std::max(a.step, a.bin)))
      refuse("--orbits " + Num(rpm) + ": outside the sweep, " + Num(lo) + "-" + Num(hi) + " rpm");
  }
  IntegratorOptions integ;
  integ.rtol = a.rtol;
  std::string why;
  if (!integ.IsValid(&why)) refuse("--rtol " + Num(a.rtol) + ": " + why);
  if (!MakeOptions(a).IsValid(&why)) refuse(why);
}

}  // namespace

void RegisterSweep(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sweep", "Sweep the speed through the critical: stepped (hold, settle, measure at each "
               "speed) or a continuous ramp; one CSV row of features per speed");
  auto a = std::make_shared<SweepArgs>();
  cmd->add_option("--law", a->law, "Contact law: piecewise, rebound, hunt-crossley, kelvin-voigt")->capture_default_str();
  cmd->add_option("--set", a->sets, "Model parameter NAME=VALUE with units (d=0.5mm, Kc=2000k)")->take_all();
  cmd->add_option("--vary", a->vary,
                  "A family: NAME=V1,V2,... runs one sweep per value (e.g. Kc=500k,1000k,2000k)");
  cmd->add_option("--from", a->from, "First speed, rpm")->capture_default_str();
  cmd->add_option("--to", a->to, "Last speed, rpm")->capture_default_str();
  cmd->add_option("--step", a->step, "Speed step of a stepped sweep, rpm")->capture_default_str()
      ->each([a](const std::string&) { a->step_given = true; });
  cmd->add_option("--direction", a->direction, "up, down or both (down continues from the top)")
      ->check(CLI::IsMember({"up", "down", "both"}))->capture_default_str();
  cmd->add_option("--start", a->start,
                  "continue: the first leg from rest, and `both` continues the down leg from the "
                  "top of the up leg; rest or linear (Jeffcott steady state): each direction "
                  "starts so at its first speed")
      ->check(CLI::IsMember({"continue", "rest", "linear"}))->capture_default_str();
  cmd->add_option("--settle-revs", a->settle, "Revolutions before measuring at each speed")->capture_default_str();
  cmd->add_option("--measure-revs", a->measure, "Measured revolutions at each speed")->capture_default_str();
  cmd->add_option("--samples-per-rev", a->spr, "Shaft-synchronous samples per revolution")->capture_default_str();
  cmd->add_option("--ramp", a->ramp, "Continuous sweep at this rate, rpm/s (instead of steps)");
  cmd->add_option("--profile", a->profile,
                  "Continuous sweep along a tabulated speed profile: CSV with time_s,speed_rpm")
      ->check(CLI::ExistingFile);
  cmd->add_option("--bin-rpm", a->bin, "Speed bin of a continuous sweep, rpm")->capture_default_str();
  cmd->add_option("--orbits", a->orbits, "Also write orbits (AC part) at these speeds, rpm, to OUT.orbits.csv")
      ->delimiter(',');
  cmd->add_option("--rtol", a->rtol, "Integrator relative tolerance")->capture_default_str();
  cmd->add_flag("--numeric-only", a->numeric_only,
                "Integrate every phase with Dormand-Prince, not the closed form of linear phases "
                "(a cross-check; slower)");
  cmd->add_flag("--sampled-peaks", a->sampled_peaks,
                "pk-pk from the samples alone, as a DAQ at --samples-per-rev sees it (default: the "
                "trajectory's true extremes between the samples)");
  cmd->add_option("--threads", a->threads, "Sweeps of a family run in parallel threads")->capture_default_str();
  cmd->add_option("-o,--output", a->out,
                  "Output: CSV (columns direction,speed_rpm,pp_x_um,pp_y_um,...) or, ending in "
                  ".h5, the measurement store layout (marked synthetic)")->required();
  cmd->callback([a]() {
    CheckArgs(*a);
    const Model base = ModelFromArgs(a->law, a->sets);
    std::vector<Job> jobs;
    if (a->vary.empty()) {
      jobs.push_back({"", base, {}, ""});
    }
    for (const auto& v : a->vary) {
      const auto eq = v.find('=');
      if (eq == std::string::npos) throw std::invalid_argument("--vary '" + v + "': expected NAME=V1,V2,...");
      const std::string name = v.substr(0, eq);
      for (const auto& s : a->sets) {
        if (s.substr(0, s.find('=')) == name)
          throw std::invalid_argument("--vary '" + v + "': " + name + " is also fixed by --set '" +
                                      s + "' (vary it or set it, not both)");
      }
      std::stringstream ss(v.substr(eq + 1));
      std::string val;
      int values = 0;
      while (std::getline(ss, val, ',')) {
        Job job{name + "=" + val, base, {}, ""};
        ApplySetting(job.tag, &job.model, "--vary");
        std::string why;
        if (!job.model.IsValid(&why)) throw std::invalid_argument("--vary " + job.tag + ": " + why);
        jobs.push_back(job);
        ++values;
      }
      if (values == 0) throw std::invalid_argument("--vary '" + v + "': no values after '='");
    }
    PrepareOutput(a->out);
    if (!a->orbits.empty()) {
      // The orbits go beside the output, to OUT.orbits.csv: there is no beside for a stream.
      OutputTarget t;
      std::string why;
      if (ResolveOutput(a->out, &t, &why) && t.kind != OutputKind::kFile) {
        throw std::invalid_argument("--orbits writes OUT.orbits.csv beside -o OUT, and -o " +
                                    a->out + " is not a file (give -o FILE)");
      }
    }
    // Independent sweeps in parallel threads, progress on stderr.
    std::atomic<size_t> next{0}, done{0};
    std::mutex mu;
    const auto t0 = std::chrono::steady_clock::now();
    auto worker = [&]() {
      for (size_t i; (i = next++) < jobs.size();) {
        RunJob(*a, &jobs[i]);
        std::lock_guard<std::mutex> lock(mu);
        ++done;
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (jobs.size() > 1 || s > 3) {
          std::cerr << "rubid sweep: " << done << "/" << jobs.size() << " sweeps done (" << s << " s)\n";
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < std::max(1, std::min<int>(a->threads, jobs.size())); ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    for (const auto& j : jobs) {
      if (!j.error.empty()) throw std::runtime_error((j.tag.empty() ? "" : j.tag + ": ") + j.error);
    }
    const bool tagged = !a->vary.empty();
    const bool h5 = IsStorePath(a->out);
    if (h5) {
      WriteStoreFile(a->out, jobs, *a);
    } else {
      AtomicWrite(a->out, [&](std::ostream& os) { WriteRows(os, jobs, tagged); });
    }
    if (!a->orbits.empty()) {
      std::string orb = a->out;
      if (orb.size() > 4 && orb.substr(orb.size() - 4) == ".csv") orb.resize(orb.size() - 4);
      orb += ".orbits.csv";
      AtomicWrite(orb, [&](std::ostream& os) { WriteOrbits(os, jobs, a->orbits, tagged); });
      std::cerr << "rubid sweep: orbits -> " << orb << "\n";
    }
    std::cerr << "rubid sweep: -> " << a->out << "\n";
  });
}

}  // namespace rubid::cli
