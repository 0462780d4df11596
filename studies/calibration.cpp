// The calibration and confusion studies of issue 14, on records made the way a DAQ records them
// (TTL keyphasor sampled with the probes at 4096 Hz, 0.5 um noise, a start from rest with a 4 s
// dwell, 1100 <-> 2100 rpm at 20 rpm/s) from truths drawn across the rig's plausible range.
//
//   calibration: each record fitted with its generating law as a user would (fits/rk4.toml's
//                settings); per parameter, how often the 95 % interval holds the truth, over the
//                records where the fit flags it identifiable.
//   confusion:   each record fitted with every law; how often the generating law ranks first,
//                and first with an AIC lead over 10.
//
// Records are kept in the output folder (record_<i>.h5), so a rerun refits without simulating.
// One command: see studies/README.md.
#include <CLI/CLI.hpp>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "rubid/fit/coverage.h"
#include "rubid/fit/run.h"
#include "rubid/features/import.h"
#include "rubid/measurements/store.h"
#include "rubid/simulate/synth.h"
#include "rubid/rank/confusion.h"
#include "rubid/rank/rank.h"
#include "rubid/util/units.h"

namespace fs = std::filesystem;
using namespace rubid;

namespace {

struct Truth {
  ContactLaw law;
  Model model;
  bool down;
};

// Truths across the ranges: d 0.1-0.5 mm, Kc 500k-4000k (log-uniform), mu 0-0.3,
// nu 0.1-0.8, db 0-60 um, beta anywhere; e, m, c, k as Table 1.
Truth Draw(ContactLaw law, std::uint64_t seed, int index) {
  std::mt19937_64 rng(seed * 1000003u + index);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Truth t;
  t.law = law;
  t.model.law = law;
  t.model.d = 1e-4 + 4e-4 * u(rng);
  t.model.Kc = 35000.0 * 500.0 * std::pow(8.0, u(rng));
  t.model.mu = 0.3 * u(rng);
  t.model.nu = 0.1 + 0.7 * u(rng);
  t.model.db = 60e-6 * u(rng);
  t.model.beta = -kPi + 2 * kPi * u(rng);
  t.down = index % 2 == 1;
  return t;
}

bool MakeRecord(const Truth& t, std::uint64_t seed, const std::string& path, std::string* why) {
  SynthOptions o;
  o.model = t.model;
  o.from_rpm = 1100;
  o.to_rpm = 2100;
  o.rate_rpm_per_s = 20;
  o.direction = t.down ? SweepDirection::kDown : SweepDirection::kUp;
  o.sample_rate_hz = 4096;
  o.noise_m = 0.5e-6;
  o.keyphasor = SynthKeyphasor::kTtl;
  o.start = SynthStart::kRest;
  o.dwell_s = 4.0;
  o.seed = seed;
  RawRecord raw;
  SimulationStats stats;
  if (!SynthesizeRecord(o, &raw, &stats, why)) return false;
  const std::string csv = path + ".csv";
  if (!WriteRawCsv(raw, csv, why)) return false;
  ImportOptions io;
  io.name = fs::path(path).stem().string();
  io.clearance_m = t.model.d;
  io.direction = o.direction;
  Sweep sweep;
  const bool ok = ImportCsv(csv, io, &sweep, why);
  fs::remove(csv);
  if (!ok) return false;
  sweep.info.synthetic = true;
  sweep.info.synthesis = SynthesisAttributes(o);
  return WriteStore(path, {sweep}, StoreOptions(), why);
}

struct Outcome {
  int index = 0;
  Truth truth;
  std::string error;
  FitRun run;
};

double TruthValue(const Model& m, const std::string& name) {
  Model copy = m;
  return *FindParameter(copy, name);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rubid calibration and confusion studies (issue 14) on DAQ-like synthetic records"};
  int records = 30, threads = 2, starts = 4;
  std::uint64_t seed = 1;
  std::string mode = "calibration", out = "out/calibration", config_path;
  std::vector<std::string> laws = {"piecewise"};
  app.add_option("--mode", mode, "calibration or confusion")->capture_default_str();
  app.add_option("--records", records, "records per generating law")->capture_default_str();
  app.add_option("--laws", laws, "generating laws (confusion: also the laws fitted)");
  app.add_option("--seed", seed, "study seed")->capture_default_str();
  app.add_option("--starts", starts, "starts per fit")->capture_default_str();
  app.add_option("--threads", threads, "records fitted in parallel")->capture_default_str();
  app.add_option("--config", config_path, "fit config (default: fits/rk4.toml of the source)");
  bool no_profile = false;
  app.add_flag("--no-profile", no_profile,
               "no profile intervals (the ranking does not use them; a confusion run is ~2x faster, "
               "without the profile's restarts)");
  app.add_option("-o,--out", out, "output folder (records kept there)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (config_path.empty()) config_path = std::string(RUBID_SOURCE_DIR) + "/fits/rk4.toml";
  FitConfig base;
  std::string why;
  if (!LoadFitConfig(config_path, &base, &why)) return std::cerr << why << "\n", 2;
  fs::create_directories(out);
  std::vector<ContactLaw> gen;
  for (const std::string& s : laws) {
    ContactLaw l;
    if (!ParseLaw(s, &l)) return std::cerr << "unknown law " << s << "\n", 2;
    gen.push_back(l);
  }

  std::vector<Outcome> outcomes;
  for (ContactLaw l : gen) {
    for (int i = 0; i < records; ++i) outcomes.push_back({static_cast<int>(outcomes.size()), Draw(l, seed, i)});
  }
  std::atomic<int> next{0}, done{0};
  std::mutex io_mutex;
  auto work = [&] {
    for (int k; (k = next++) < static_cast<int>(outcomes.size());) {
      Outcome& o = outcomes[k];
      const std::string store = out + "/record_" + std::string(LawName(o.truth.law)) + "_" +
                                std::to_string(k) + ".h5";
      std::string w;
      if (!fs::exists(store) && !MakeRecord(o.truth, seed * 7919u + k, store, &w)) {
        o.error = "synth: " + w;
      } else {
        FitConfig c = base;
        c.source.clear();
        c.data = {store};
        // As `rubid fit --laws ...`: the config's free list keeps what these laws have.
        FitOverrides ov;
        for (ContactLaw l : mode == "confusion" ? gen : std::vector<ContactLaw>{o.truth.law}) {
          ov.laws += (ov.laws.empty() ? "" : ",") + std::string(LawName(l));
        }
        // Confusion: every law with its own contact parameters free (Kh, Cc beside Kc, nu).
        if (mode == "confusion") ov.free = "e,beta,db,Kc,mu,nu,Kh,Cc";
        if (!ApplyOverrides(ov, &c, &w)) o.error = "config: " + w;
        c.starts = starts;
        c.threads = 1;
        if (no_profile) c.uncertainty.profile.clear();
        if (o.error.empty() && !RunFit(c, nullptr, &o.run, &w)) o.error = "fit: " + w;
      }
      std::lock_guard<std::mutex> lock(io_mutex);
      std::cerr << "record " << ++done << "/" << outcomes.size() << (o.error.empty() ? "" : ": " + o.error) << "\n";
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < std::max(1, threads); ++i) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();

  std::ofstream csv(out + "/" + mode + ".csv");
  csv << "record,law,fitted_law,parameter,truth,value,ci_lower,ci_upper,identifiable,covered,rms\n";
  std::map<std::string, std::pair<int, int>> cover;  // parameter -> (identifiable, covered)
  std::map<std::string, std::array<int, 4>> confusion;  // law -> records, first, AIC > 10, told apart
  std::ofstream per_record;
  if (mode == "confusion") {
    per_record.open(out + "/confusion_records.csv");
    per_record << "record,law,best,second,delta_aic,told_apart,generating_rms\n";
  }
  for (const Outcome& o : outcomes) {
    if (!o.error.empty()) continue;
    const std::vector<RankInput> in = RankInputsOfFits(o.run.laws);
    for (const LawFit& f : o.run.laws) {
      if (!f.ok) continue;
      for (const ParameterEstimate& p : f.parameters) {
        if (!p.free || f.law != o.truth.law) continue;
        double lo = 0, hi = 0;
        ParameterInterval(f, p, &lo, &hi);
        double truth = TruthValue(o.truth.model, p.name);
        if (p.name == "beta") truth = p.value + std::remainder(truth - p.value, 2 * kPi);
        const bool covered = p.identifiable && IntervalHoldsTruth(f, p, truth);
        if (p.identifiable) ++cover[p.name].first, cover[p.name].second += covered;
        csv << o.index << "," << LawName(o.truth.law) << "," << LawName(f.law) << "," << p.name
            << "," << truth << "," << p.value << "," << lo << "," << hi << "," << p.identifiable
            << "," << covered << "," << f.rms << "\n";
      }
    }
    if (mode != "confusion") continue;
    Ranking r;
    std::string w;
    auto& row = confusion[std::string(LawName(o.truth.law))];
    ++row[0];
    if (!RankLaws(in, RankOptions{}, &r, &w) || r.entries.empty()) continue;
    const std::string gen(LawName(o.truth.law));
    // Told apart: rubid/rank/confusion.h (an AIC lead over 10, a likelihood-ratio test against
    // a law nesting the generating one), as the synthetic-fit study's told_apart column.
    LawConfusion judged;
    const bool apart = JudgeConfusion(in, gen, ConfusionOptions{}, &judged, &w) && judged.told_apart;
    const std::string& first = r.entries.front().law;  // ranked first by rms (r.best may be the nested test's answer)
    if (first == gen) {
      ++row[1];
      if (r.entries.size() < 2 || r.entries[1].aic - r.entries[0].aic > 10) ++row[2];
    }
    row[3] += apart;
    double gen_rms = NAN;
    for (const RankInput& i : in) gen_rms = i.law == gen ? i.rms : gen_rms;
    per_record << o.index << "," << gen << "," << first << ","
               << (r.entries.size() > 1 ? r.entries[1].law : std::string()) << ","
               << (r.entries.size() > 1 ? r.entries[1].aic - r.entries[0].aic : NAN) << ","
               << apart << "," << gen_rms << "\n";
  }
  std::ostringstream md;
  if (mode == "calibration") {
    md << "| parameter | records where identifiable | 95 % interval holds the truth | coverage |\n|---|---:|---:|---:|\n";
    for (const auto& [name, c] : cover) {
      char pct[32];
      std::snprintf(pct, sizeof pct, "%.0f %%", c.first ? 100.0 * c.second / c.first : 0.0);
      md << "| " << name << " | " << c.first << " | " << c.second << " | " << pct << " |\n";
    }
  } else {
    md << "| generating law | records | ranked first | first with ΔAIC > 10 | told apart (nesting: LR test) |\n|---|---:|---:|---:|---:|\n";
    for (const auto& [law, c] : confusion) {
      md << "| " << law << " | " << c[0] << " | " << c[1] << " | " << c[2] << " | " << c[3] << " |\n";
    }
  }
  int failed = 0;
  for (const Outcome& o : outcomes) failed += !o.error.empty();
  md << "\n" << outcomes.size() << " records, " << failed << " failed; seed " << seed << ", " << starts << " starts per fit\n";
  std::ofstream(out + "/" + mode + ".md") << md.str();
  std::cout << md.str();
  return failed == 0 ? 0 : 1;
}
