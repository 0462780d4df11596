// rubid fit: identify the contact parameters of each law from measured sweeps.
#include <glog/logging.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.h"
#include "rubid/fit/run.h"
#include "rubid/report/user_units.h"
#include "rubid/util/format.h"
#include "rubid/rank/result_file.h"
#include "rubid/report/report.h"
#include "rubid/util/units.h"

namespace rubid::cli {
namespace {

constexpr const char* kDefaultConfig = "fits/rk4.toml";

struct FitArgs {
  std::string config;
  std::vector<std::string> data, sets, speed_ranges, excludes;
  std::string laws, free, out = "out/fit", non_stationary;
  int starts = 0, threads = 0;
  bool quiet = false;
  bool no_report = false;
  bool print_config = false;
};

// A value in the unit an engineer reads it in (report/user_units.h, as the report uses),
// four significant digits, the unit in ASCII for terminals.
std::string UserValue(const std::string& name, double v, double k) {
  const UserUnit u = UserUnitFor(name, k, ParameterUnit(name));
  if (!u.suffix.empty()) return FormatG(v * u.per_si, 4) + u.suffix;
  const std::string label = u.label == "µm" ? "um" : u.label;
  return FormatG(v * u.per_si, 4) + (label == "-" ? "" : " " + label);
}

std::string UserError(const std::string& name, double se, double value, double k) {
  if (name == "Kc" || name == "Cc" || name == "Kh" || name == "hc_alpha" || name == "e" || name == "db") {
    std::ostringstream s;
    s << std::setprecision(2) << 100 * se / std::max(std::abs(value), 1e-300) << " %";
    return s.str();
  }
  return UserValue(name, se, k);
}

void PrintSummary(const FitRun& run, const std::string& dir) {
  const double k = run.fitted.empty() ? Model{}.k : run.fitted.front().rig_k_N_per_m;
  for (const LawFit& f : run.laws) {
    std::cout << "\n" << LawName(f.law) << ": ";
    if (!f.ok) {
      std::cout << "NOT FITTED: " << f.message << "\n";
      continue;
    }
    int conv = 0, failed = 0;
    for (const StartOutcome& o : f.starts) conv += o.converged, failed += o.failed;
    std::cout << "rms " << std::setprecision(4) << f.rms << " (weighted, " << f.n_residuals
              << " residuals, " << f.n_parameters << " parameters), cost " << f.cost
              << (f.converged ? "" : ", NOT CONVERGED") << "; starts: " << f.starts.size() << ", "
              << conv << " converged, " << failed << " failed";
    if (f.heldout_rms >= 0) std::cout << "; held-out rms " << f.heldout_rms;
    std::cout << "\n";
    for (const ParameterEstimate& p : f.parameters) {
      if (!p.free) continue;
      std::cout << "  " << std::left << std::setw(9) << p.name << std::right
                << UserValue(p.name, p.value, k);
      if (p.identifiable) {
        std::cout << "  +- " << UserError(p.name, p.std_error, p.value, k) << "  95 % ["
                  << UserValue(p.name, p.ci_lower, k) << ", " << UserValue(p.name, p.ci_upper, k)
                  << "]" << (p.ci_clipped ? " (cut at a bound)" : "") << "\n";
      } else {
        std::cout << "  NOT DETERMINED: " << p.reason << "\n";
      }
      if (const ParameterProfile* pr = f.FindProfile(p.name)) {
        std::cout << "  " << std::setw(9) << "" << "profile 95 % [";
        if (!pr->ok) {
          std::cout << "failed: " << pr->message << "]\n";
          continue;
        }
        std::cout << (pr->lower_found ? UserValue(p.name, pr->lower, k) : "open") << ", "
                  << (pr->upper_found ? UserValue(p.name, pr->upper, k) : "open") << "] ("
                  << pr->points.size() << " refits, delta chi2 " << pr->threshold << ")"
                  << (pr->message.empty() ? "" : "; " + pr->message)
                  << (pr->lower_cost_found ? ", lowest at " + UserValue(p.name, pr->best_value, k) : "")
                  << "\n";
      }
    }
  }
  std::cout << "\nwrote " << dir << "/result.json and " << dir << "/fit.h5 (" << std::fixed
            << std::setprecision(1) << run.wall_s << " s)\n";
}

// CONFIG; else fits/rk4.toml in the current folder (its data paths relative to it); else, with
// --data, the copy of it built into rubid (run from any folder).
bool LoadConfig(const FitArgs& a, FitConfig* config, std::string* why) {
  if (!a.config.empty()) return LoadFitConfig(a.config, config, why);
  std::error_code ec;
  if (std::filesystem::exists(kDefaultConfig, ec)) return LoadFitConfig(kDefaultConfig, config, why);
  if (a.data.empty()) {
    *why = std::string("no CONFIG, no --data, and no ") + kDefaultConfig +
           " in the current folder: give the measurements with --data STORE.h5 (fitted with the "
           "built-in default, `rubid fit --print-config` shows it) or a CONFIG";
    return false;
  }
  return LoadBuiltinFitConfig(config, why);
}

int RunFitCommand(const FitArgs& a) {
  auto fail = [](const std::string& msg) {
    std::cerr << "rubid fit: error: " << msg << "\n";
    return 1;
  };
  namespace fs = std::filesystem;
  if (a.print_config) {
    std::cout << BuiltinFitConfigText() << std::flush;
    return std::cout ? 0 : 1;
  }
  FitConfig config;
  std::string why;
  if (!LoadConfig(a, &config, &why)) return fail(why);
  FitOverrides o;
  o.data = a.data;
  o.laws = a.laws;
  o.free = a.free;
  o.sets = a.sets;
  o.starts = a.starts;
  o.speed_ranges = a.speed_ranges;
  o.excludes = a.excludes;
  o.non_stationary = a.non_stationary;
  if (!ApplyOverrides(o, &config, &why)) return fail(why);
  for (const std::string& note : IgnoreUnusedParameters(&config, a.free.empty()))
    std::cerr << "rubid fit: note: " << note << "\n";
  if (a.threads > 0) config.threads = a.threads;
  if (!config.IsValid(&why)) return fail(why);

  FLAGS_minloglevel = google::GLOG_FATAL;  // failed starts are reported by rubid, not by Ceres
  ProgressFn progress;
  if (!a.quiet) progress = [](const std::string& line) { std::cerr << line << std::endl; };
  // The output folder, checked before the fit (which can take long) without making it yet: it,
  // or the nearest folder above it that exists, must be a folder we can write in.
  {
    // `-` means standard output everywhere else; a fit's result is a folder of files.
    if (a.out == "-") {
      return fail("-o -: a fit writes a folder (result.json, fit.h5, the report), not a stream; "
                  "name a folder");
    }
    std::error_code ec;
    fs::path f = fs::absolute(a.out, ec).lexically_normal();
    while (!f.empty() && !fs::exists(f, ec) && f.has_parent_path() && f.parent_path() != f)
      f = f.parent_path();
    if (!fs::is_directory(f, ec))
      return fail(a.out + ": cannot be the output folder (" + f.string() + " is not a folder)");
    if (::access(f.c_str(), W_OK | X_OK) != 0)
      return fail(a.out + ": cannot write the output folder in " + f.string() + ": " +
                  std::strerror(errno));
  }
  FitRun run;
  if (!RunFit(config, progress, &run, &why)) return fail(why);
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) return fail(a.out + ": cannot create the output folder: " + ec.message());
  if (!WriteResultJson((fs::path(a.out) / "result.json").string(), run, &why)) return fail(why);
  if (!WriteFitH5((fs::path(a.out) / "fit.h5").string(), run, &why)) return fail(why);
  PrintSummary(run, a.out);
  if (!a.no_report) {
    // Rank the laws into result.json and build the report beside it (rubid report does the same
    // later without refitting).
    const std::string result = (fs::path(a.out) / "result.json").string();
    Ranking ranking;
    ReportFiles files;
    if (!RankResultFile(result, RankOptions{}, &ranking, &why)) return fail(why);
    std::cout << "\nverdict: " << ranking.verdict << "\n";
    if (!ranking.misfit.empty()) std::cout << MisfitSummary(*ranking.BestMisfit(), "  ");
    if (!WriteReportForResultFile(result, ReportOptions{}, &files, &why)) return fail(why);
    std::cout << "report: " << files.html << "\n";
  }
  for (const LawFit& f : run.laws) {
    if (!f.ok) return 2;  // written, but some law could not be fitted
  }
  return 0;
}

}  // namespace

void RegisterFit(CLI::App& app) {
  auto a = std::make_shared<FitArgs>();
  CLI::App* cmd = app.add_subcommand(
      "fit",
      "Identify each contact law's parameters from measured sweeps (Levenberg-Marquardt with\n"
      "bounds, multistart, exact derivatives through the simulator), with standard errors, 95 %\n"
      "intervals and identifiability. Settings: a TOML file (docs/fit-config.md); with no CONFIG\n"
      "it fits fits/rk4.toml of the current folder, or else the copy built into rubid (its data\n"
      "replaced by --data). Writes DIR/result.json and DIR/fit.h5.");
  cmd->add_option("config", a->config,
                  "fit configuration (TOML); default fits/rk4.toml, else the built-in one");
  cmd->add_flag("--print-config", a->print_config,
                "print the built-in default configuration (TOML) and exit: a file to start from "
                "(rubid fit --print-config > my.toml)");
  cmd->add_option("--data", a->data, "measurement store(s) to fit instead of the config's");
  cmd->add_option("--laws", a->laws, "laws to fit, comma-separated: piecewise,rebound,hunt-crossley,kelvin-voigt");
  cmd->add_option("--free", a->free, "free parameters, comma-separated (e,beta,db,Kc,mu,nu); each "
                                     "law frees those it has");
  cmd->add_option("--set", a->sets, "NAME=VALUE (fixed value, or start of a free one), "
                                    "NAME.lower=VALUE, NAME.upper=VALUE; units allowed (36um, 2000k)");
  cmd->add_option("--starts", a->starts, "number of starts (the given one, then Sobol points)");
  cmd->add_option("--threads", a->threads, "starts run in parallel");
  cmd->add_option("--speed-range", a->speed_ranges,
                  "[SWEEP=]LO:HI: fit only the bins in this speed range, rpm (all sweeps, or "
                  "the named one; replaces the config's)");
  cmd->add_option("--exclude", a->excludes,
                  "[SWEEP=]RPM or [SWEEP=]LO:HI: leave out the bins at this speed (within half a "
                  "bin) or in this range, rpm; repeatable");
  cmd->add_option("--non-stationary", a->non_stationary,
                  "keep | downweight | exclude: what to do with bins flagged as not stationary "
                  "(start transient, amplitude trend, dwell or reversal, probe spike)");
  cmd->add_option("-o,--out", a->out, "output folder")->capture_default_str();
  cmd->add_flag("-q,--quiet", a->quiet, "no progress on stderr");
  cmd->add_flag("--no-report", a->no_report,
                "only result.json and fit.h5: skip ranking and the report (rubid report builds it later)");
  cmd->callback([a] { ExitCode() = RunFitCommand(*a); });
}

}  // namespace rubid::cli
