// rubid_bench: Google Benchmark programs of issue 7 and, at the end, the table of ratios
// (time of each baseline / time of rubid in the same run, CPU time) with each one's pk-pk error.
//
//   rubid_bench [--rubid_full] [--rubid_fit] [--rubid_calibrate | --rubid_profile] [Google Benchmark flags]
//     --rubid_full       also the full 10-rpm sweeps (once each; a few minutes in all)
//     --rubid_fit        also the fit benchmarks (bench_fit.cpp: full fits, minutes each)
//     --rubid_profile    instead of benchmarking: rubid's quick db = 0 sweep once and nothing
//                        else (no reference), for a profiler: valgrind --tool=callgrind ...
//                        (with --rubid_full: the full 10-rpm db = 0 sweep; with
//                        --rubid_repeat=N: N runs and the least CPU time of them)
//     --rubid_profile_deadband  the same for issue 17's piecewise dead-band sweep at 20 um
//                        (--rubid_deadband_um=50: at 50 um; --rubid_taylor_order=N: the series'
//                        order, 0 = from rtol; --rubid_print_pp: each hold's pk-pk to 17 digits,
//                        for comparing two builds bit for bit)
//     --rubid_calibrate  instead of benchmarking: pk-pk error and time of every integrator at
//                        several tolerances on the quick sweeps (how the baselines' tolerances were chosen)
#include <benchmark/benchmark.h>
#include <gsl/gsl_errno.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include "bench_common.h"

namespace rubid::bench {
namespace {

class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  // Counters as columns; colour only on a terminal (the table is often redirected to a file).
  CollectingReporter()
      : ConsoleReporter(isatty(fileno(stdout)) ? OO_ColorTabular : OO_Tabular) {}
  // With --benchmark_repetitions the table uses each benchmark's median (time and counters).
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const std::string name = r.run_name.str();
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (r.run_type != Run::RT_Iteration && !median) continue;
      auto it = index_.find(name);
      if (it == index_.end()) {
        index_[name] = runs_.size();
        runs_.push_back(r);
      } else if (median) {
        runs_[it->second] = r;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  const std::vector<Run>& runs() const { return runs_; }

 private:
  std::vector<Run> runs_;
  std::map<std::string, size_t> index_;
};

double Counter(const benchmark::BenchmarkReporter::Run& r, const char* name, double dflt = NAN) {
  auto it = r.counters.find(name);
  return it == r.counters.end() ? dflt : static_cast<double>(it->second.value);
}

// Seconds per iteration (CPU, or wall for the threaded runs).
double Seconds(const benchmark::BenchmarkReporter::Run& r, bool wall) {
  const double iters = static_cast<double>(r.iterations);
  return (wall ? r.real_accumulated_time : r.cpu_accumulated_time) / iters;
}

// Ratios within each group "<family>/<scenario>/" against its "/rubid" entry; goal lines.
int PrintTable(const std::vector<benchmark::BenchmarkReporter::Run>& runs) {
  std::map<std::string, std::vector<const benchmark::BenchmarkReporter::Run*>> groups;
  std::vector<std::string> order;
  int errors = 0;
  for (const auto& r : runs) {
    const std::string name = r.run_name.function_name;
    if (r.error_occurred) {
      ++errors;
      std::printf("ERROR %s: %s\n", name.c_str(), r.error_message.c_str());
      continue;
    }
    if (name.rfind("Scale/", 0) == 0 || name.rfind("Fit/", 0) == 0 || name.rfind("Branch/", 0) == 0 ||
        name.rfind("Study/", 0) == 0)
      continue;
    const std::string group = name.substr(0, name.rfind('/'));
    if (!groups.count(group)) order.push_back(group);
    groups[group].push_back(&r);
  }
  // No ratio table when only Fit/ or Scale/ rows ran.
  if (!order.empty()) std::printf("\nTime of each integrator / time of rubid (CPU time, same binary, same run);\n"
              "pk-pk error: max (median) over speeds of |pp - pp_ref| / pp_ref, x and y, against\n"
              "rubid numerical at rtol 1e-12, at the speeds where rubid's closed form agrees with it to 1e-8;\n"
              "flips: such speeds off by more than 1e-3 (another branch).\n\n");
  if (!order.empty()) std::printf("%-18s %-18s %12s %12s %9s %11s %11s %6s %8s\n", "scenario", "integrator",
              "revs_per_s", "time_s", "ratio", "pp_err_max", "pp_err_med", "flips", "rhs/rev");
  for (const auto& g : order) {
    const benchmark::BenchmarkReporter::Run* base = nullptr;
    for (const auto* r : groups[g]) {
      if (r->run_name.function_name == g + "/rubid") base = r;
    }
    double best_cvode = 0, rk4 = 0;
    for (const auto* r : groups[g]) {
      const std::string who = r->run_name.function_name.substr(g.size() + 1);
      const double t = Seconds(*r, false);
      const double ratio = base ? t / Seconds(*base, false) : NAN;
      std::printf("%-18s %-18s %12.0f %12.4g %9.2f %11.2e %11.2e %6.0f %8.0f\n", g.c_str(),
                  who.c_str(), Counter(*r, "revs_per_s"), t, ratio, Counter(*r, "pp_err"),
                  Counter(*r, "pp_err_med"), Counter(*r, "flips", 0), Counter(*r, "rhs_per_rev"));
      if (who.rfind("cvode", 0) == 0 && (best_cvode == 0 || ratio < best_cvode)) best_cvode = ratio;
      if (who == "rk4") rk4 = ratio;
    }
    if (g.rfind("Sweep/", 0) == 0 && base) {
      const bool db0 = g.find("db=0/") != std::string::npos;
      if (db0) {
        std::printf("%-18s goal rk4 >= 50x: %s (%.2fx); fastest CVODE >= 10x: %s (%.2fx)\n", "",
                    rk4 >= 50 ? "met" : "NOT YET", rk4, best_cvode >= 10 ? "met" : "NOT YET",
                    best_cvode);
      } else {
        std::printf("%-18s goal fastest CVODE >= 2x: %s (%.2fx)\n", "",
                    best_cvode >= 2 ? "met" : "NOT YET", best_cvode);
      }
    }
  }
  // Scaling of rubid: time per unit at each size.
  bool header = false;
  for (const auto& r : runs) {
    const std::string name = r.run_name.function_name + "/" + r.run_name.args;
    if (r.error_occurred || name.rfind("Scale/", 0) != 0) continue;
    if (!header) {
      std::printf("\nrubid's cost against size (time per unit should stay flat if linear):\n");
      header = true;
    }
    const bool wall = name.find("sweeps") != std::string::npos;
    std::printf("  %-40s %10.4g s/iter (%s)  %10.0f revs_per_s\n", name.c_str(), Seconds(r, wall),
                wall ? "wall" : "cpu", Counter(r, "revs_per_s"));
  }
  // A study task's overhead: process CPU time per task (the manual time) against the direct
  // sweep call; wall time beside it.
  double direct = 0, direct_wall = 0;
  for (const auto& r : runs) {
    if (!r.error_occurred && r.run_name.function_name == "Study/direct_sweep") {
      direct = Seconds(r, true);
      direct_wall = Counter(r, "wall_ms") / 1e3;
    }
  }
  for (const auto& r : runs) {
    const std::string name = r.run_name.function_name;
    if (r.error_occurred || name.rfind("Study/", 0) != 0 || direct <= 0) continue;
    if (name == "Study/direct_sweep")
      std::printf("\nStudy tasks per task: process CPU time and wall time, each against the direct sweep call:\n");
    const double t = Seconds(r, true), w = Counter(r, "wall_ms") / 1e3;
    std::printf("  %-24s cpu %8.4g s %+7.2f %%   wall %8.4g s %+7.2f %%\n", name.c_str(), t,
                100 * (t / direct - 1), w, 100 * (w / direct_wall - 1));
  }
  return errors;
}

double CpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

// Error and time of each integrator at several tolerances: the evidence for the baselines'
// settings in bench_common.cpp.
void Calibrate(bool full) {
  for (double db : {0.0, 30e-6}) {
    const Scenario s = SweepScenario(db, full);
    const auto& ref = ReferenceSweep(s);
    int untrusted = 0;
    for (bool t : ref.trusted) untrusted += t ? 0 : 1;
    std::printf("\n%s (%zu speeds, %ld revolutions, %d untrusted)\n%-20s %8s %10s %11s %11s %6s %6s\n",
                s.name.c_str(), s.speeds_rpm.size(), s.revolutions(), untrusted, "integrator",
                "setting", "cpu_s", "pp_err_max", "pp_err_med", "worst", "flips");
    auto row = [&](const std::string& who, const std::string& setting, double secs,
                   const std::vector<Features>& got) {
      const PkPkError e = ComparePkPk(got, ref);
      std::printf("%-20s %8s %10.3f %11.2e %11.2e %6.0f %6d\n", who.c_str(), setting.c_str(), secs,
                  e.max_rel, e.median_rel,
                  e.worst_index >= 0 ? ref.features[e.worst_index].speed_rpm : 0.0, e.flips);
      std::fflush(stdout);
    };
    for (double rtol : {1e-8, 1e-9, 1e-10}) {
      std::vector<Features> got;
      const double t0 = CpuSeconds();
      const SimulationStatus st = RubidSweep(s, rtol, &got);
      if (!st.ok) std::printf("rubid failed: %s\n", st.message.c_str());
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.0e", rtol);
      row("rubid", buf, CpuSeconds() - t0, got);
    }
    auto run = [&](Baseline& b, const std::string& setting) {
      const State s0 = StartOf(s);
      double u[4] = {s0.x, s0.y, s0.vx, s0.vy};
      std::vector<Features> got;
      HoldStats hs;
      const double t0 = CpuSeconds();
      const HoldStatus st = BaselineSweep(b, s.model, s.speeds_rpm, s.settle_revs, s.measure_revs,
                                          s.samples_per_rev, SweepOptions{}.features, u, &got, &hs);
      if (!st.ok) std::printf("%s failed: %s\n", b.name().c_str(), st.message.c_str());
      row(b.name(), setting, CpuSeconds() - t0, got);
    };
    for (int n : {1000, 2000, 4000}) {
      auto b = MakeRk4(n);
      run(*b, std::to_string(n));
    }
    for (double rtol : {1e-9, 1e-10, 1e-11, 1e-12}) {
      Tolerances tol;
      tol.rtol = rtol;
      Tolerances gsl = BaselineTolerances("gsl_rk8pd");
      gsl.rtol = rtol;
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.0e", rtol);
      run(*MakeGslRk8pd(gsl, RootMethod::kBrent), buf);
      run(*MakeGslRk8pd(gsl, RootMethod::kBisection), buf);
      run(*MakeCvode(tol, CvodeMethod::kAdamsFixedPoint), buf);
      run(*MakeCvode(tol, CvodeMethod::kAdamsNewton), buf);
      run(*MakeCvode(tol, CvodeMethod::kBdfNewton), buf);
    }
  }
}

}  // namespace
}  // namespace rubid::bench

int main(int argc, char** argv) {
  using namespace rubid::bench;
  gsl_set_error_handler_off();  // failures come back as status codes, reported by the baseline
  bool full = false, calibrate = false, fit = false, profile = false, deadband = false;
  bool print_pp = false;
  int repeat = 1, taylor_order = 0;
  double deadband_um = 20;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--rubid_full") == 0) {
      full = true;
    } else if (std::strcmp(argv[i], "--rubid_fit") == 0) {
      fit = true;
    } else if (std::strcmp(argv[i], "--rubid_calibrate") == 0) {
      calibrate = true;
    } else if (std::strcmp(argv[i], "--rubid_profile") == 0) {
      profile = true;
    } else if (std::strcmp(argv[i], "--rubid_profile_deadband") == 0) {
      profile = deadband = true;
    } else if (std::strncmp(argv[i], "--rubid_repeat=", 15) == 0) {
      repeat = std::max(1, std::atoi(argv[i] + 15));
    } else if (std::strcmp(argv[i], "--rubid_print_pp") == 0) {
      print_pp = true;
    } else if (std::strncmp(argv[i], "--rubid_deadband_um=", 20) == 0) {
      deadband_um = std::atof(argv[i] + 20);
    } else if (std::strncmp(argv[i], "--rubid_taylor_order=", 21) == 0) {
      taylor_order = std::atoi(argv[i] + 21);
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (calibrate) {
    Calibrate(full);
    return 0;
  }
  if (profile) {
    // Once for a profiler; with --rubid_repeat=N the least CPU time of N runs (a quick A/B of
    // the sweep on a loaded machine, where the minimum is the least disturbed run).
    std::vector<rubid::Features> got;
    double best = HUGE_VAL;
    bool ok = true;
    for (int k = 0; k < repeat; ++k) {
      const double t0 = CpuSeconds();
      const Scenario s =
          deadband ? DeadBandScenario(rubid::ContactLaw::kPiecewiseLinear, deadband_um * 1e-6)
                   : SweepScenario(0.0, full);
      rubid::SimulationStats stats;
      ok = ok && RubidSweep(s, kRubidRtol, &got, &stats, true, false, taylor_order).ok;
      best = std::min(best, CpuSeconds() - t0);
      if (k == 0 && repeat > 1) {
        const double revs = static_cast<double>(s.revolutions());
        std::printf("per revolution: %.2f steps (%.2f closed form, %.2f Taylor), %.2f rejected, "
                    "%.1f rhs, %.2f events\n",
                    stats.steps / revs, stats.closed_form_steps / revs, stats.taylor_steps / revs,
                    stats.rejected / revs, stats.rhs / revs, stats.events / revs);
      }
    }
    for (size_t i = 0; print_pp && i < got.size(); ++i) {
      std::printf("%zu %.17g %.17g\n", i, got[i].pp_x, got[i].pp_y);
    }
    if (repeat > 1) {
      const std::string name =
          deadband ? "deadband/piecewise/db=" + std::to_string(std::lround(deadband_um)) + "um"
                   : (full ? "db=0/full" : "db=0/quick");
      std::printf("rubid sweep %s: least CPU time of %d runs %.4f s\n", name.c_str(), repeat,
                  best);
    }
    return ok ? 0 : 1;
  }
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 2;
  RegisterSimulateBenchmarks();
  RegisterSweepBenchmarks(full);
  RegisterBranchBenchmarks();
  if (fit) RegisterFitBenchmarks();
  RegisterStudyBenchmarks();
  CollectingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const int errors = reporter.runs().empty() ? 0 : PrintTable(reporter.runs());
  PrintBranchTable(reporter.runs());
  benchmark::Shutdown();
  return errors > 0 ? 1 : 0;
}
