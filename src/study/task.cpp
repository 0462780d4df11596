// One study task: a stepped sweep (up, then down from the top, the state carried over) or a
// fit of one store; and the exact one-line text form of its result.
#include "rubid/study/task.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "rubid/features/import.h"
#include "rubid/fit/coverage.h"
#include "rubid/fit/run.h"
#include "rubid/rank/confusion.h"
#include "rubid/measurements/store.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

std::string Column(const std::string& name) { return StudyColumn(name); }

}  // namespace

// "Kc" with unit "N/m" -> "Kc_N_per_m"; a bare parameter keeps its name.
std::string StudyColumn(const std::string& name) {
  std::string unit(ParameterUnit(name));
  if (unit.empty() || unit == "-") return name;
  std::string out = name + "_";
  for (char c : unit) {
    if (c == '/') out += "_per_";
    else if (c == '.' || c == '^') out += '_';
    else out += c;
  }
  return out;
}

namespace {

std::string Rpm(double rpm) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", rpm);
  return buf;
}

// One leg's features: its peak pk-pk and where, then pk-pk, 1X and period at every speed.
// Columns are named by the requested speed (the measured one differs in the last digits).
void AddLeg(const std::string& dir, const std::vector<double>& speeds,
            const std::vector<SweepPoint>& pts, TaskResult* r) {
  const double um = 1e6;
  double peak = -1, at = 0;
  for (const auto& p : pts) {
    if (p.features.pp_x > peak) peak = p.features.pp_x, at = speeds[&p - pts.data()];
  }
  r->numbers.emplace_back("peak_pp_x_um_" + dir, peak * um);
  r->numbers.emplace_back("peak_speed_rpm_" + dir, at);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Features& f = pts[i].features;
    const std::string s = "_" + dir + "_" + Rpm(speeds[i]) + "rpm";
    r->numbers.emplace_back("pp_x_um" + s, f.pp_x * um);
    r->numbers.emplace_back("pp_y_um" + s, f.pp_y * um);
    r->numbers.emplace_back("amp_1x_x_um" + s, f.amp_1x_x * um);
    r->numbers.emplace_back("period_revs" + s, f.period);
  }
}

void RunSweepTask(const Study& s, const StudyTask& t, TaskResult* r) {
  Model model = s.base;
  for (const auto& [name, v] : t.set) {
    *FindParameter(model, name) = v;
    r->numbers.emplace_back(Column(name), v);
  }
  std::string why;
  if (!model.IsValid(&why)) throw std::runtime_error("invalid model: " + why);
  const std::vector<double> up = s.speeds.Up();
  const std::vector<double> down(up.rbegin(), up.rend());
  std::vector<std::pair<std::string, const std::vector<double>*>> legs;
  if (s.speeds.direction != "down") legs.emplace_back("up", &up);
  if (s.speeds.direction != "up") legs.emplace_back("down", &down);
  Phase phase;
  SimulationStatus st = Settle(model, legs.front().second->front(), StartState::kRest, 0,
                               s.sweep.integrator, &phase);
  if (!st.ok) throw std::runtime_error(st.message);
  for (const auto& [dir, speeds] : legs) {
    std::vector<SweepPoint> pts;
    st = SteppedSweep(model, *speeds, s.sweep, &phase, &pts);
    if (!st.ok) throw std::runtime_error(dir + " sweep: " + st.message);
    AddLeg(dir, *speeds, pts, r);
  }
}

// Per law: ok, rms, cost, converged, whether its replay shoots (LawFit::shooting_kept), each free
// parameter's value and standard error; with a truth, also whether the 95 % interval holds it
// and whether the fit flags it identifiable.
void AddFitColumns(const FitRun& run, const Model* truth, TaskResult* r) {
  for (const LawFit& f : run.laws) {
    const std::string law(LawName(f.law));
    r->numbers.emplace_back(law + ".ok", f.ok ? 1.0 : 0.0);
    r->numbers.emplace_back(law + ".rms", f.rms);
    r->numbers.emplace_back(law + ".cost", f.cost);
    r->numbers.emplace_back(law + ".converged", f.converged ? 1.0 : 0.0);
    r->numbers.emplace_back(law + ".shooting_kept", f.shooting_kept ? 1.0 : 0.0);
    for (const ParameterEstimate& p : f.parameters) {
      if (!p.free) continue;
      r->numbers.emplace_back(law + "." + Column(p.name), p.value);
      r->numbers.emplace_back(law + "." + Column(p.name) + ".std_error", p.std_error);
      if (!truth) continue;
      Model m = *truth;
      const double x = *FindParameter(m, p.name);
      const std::string col = law + "." + Column(p.name);
      r->numbers.emplace_back(col + ".identifiable", p.identifiable ? 1.0 : 0.0);
      r->numbers.emplace_back(col + ".covered", IntervalHoldsTruth(f, p, x) ? 1.0 : 0.0);
      // The interval .covered tests (rubid/fit/coverage.h), NaN where there is none (no standard
      // error, no closed profile), and whether it is the profile's: why a record is or is not
      // covered, from the table.
      double lo = 0, hi = 0;
      const bool profiled = ParameterInterval(f, p, &lo, &hi);
      const bool any = profiled || p.std_error >= 0;
      const double nan = std::numeric_limits<double>::quiet_NaN();
      r->numbers.emplace_back(col + ".ci_lower", any ? lo : nan);
      r->numbers.emplace_back(col + ".ci_upper", any ? hi : nan);
      r->numbers.emplace_back(col + ".ci_profile", profiled ? 1.0 : 0.0);
    }
    if (!f.ok) r->strings.emplace_back(law + ".message", f.message);
  }
}

// Several laws fitted to a record of a known law: which ranks first (weighted rms), the
// generating law's AIC lead over the best other and whether it is told apart
// (rubid/rank/confusion.h, as studies/calibration.cpp's confusion mode).
// With the generating law's replay at the truth (truth_rms >= 0), the same judgement with its
// fit replaced by the truth: told apart at the truth, and how far the fit stopped above it
// (n (rms^2 - truth_rms^2), -2 log L) — a record the truth itself does not tell apart is
// ambiguous at its noise; one told apart at the truth but not by the fit is the optimizer's.
void AddConfusionColumns(const FitRun& run, ContactLaw generating, double truth_rms, TaskResult* r) {
  if (run.laws.size() < 2) return;
  const std::vector<RankInput> in = RankInputsOfFits(run.laws);
  ConfusionOptions options;
  Ranking ranking;
  std::string why;
  if (in.empty() || !RankLaws(in, options.rank, &ranking, &why)) return;
  r->strings.emplace_back("confusion.ranked_first", ranking.entries.front().law);  // by rms, not the nested answer
  LawConfusion c;
  const bool judged = JudgeConfusion(in, std::string(LawName(generating)), options, &c, &why);
  r->numbers.emplace_back("confusion.delta_aic", judged ? c.delta_aic : std::nan(""));
  r->numbers.emplace_back("confusion.nested_lr", judged ? c.nested_lr : std::nan(""));
  r->numbers.emplace_back("confusion.told_apart", judged && c.told_apart ? 1.0 : 0.0);
  if (!(truth_rms >= 0)) return;
  std::vector<RankInput> at_truth = in;
  double excess = std::nan("");
  for (RankInput& f : at_truth) {
    if (f.law != LawName(generating)) continue;
    excess = f.n_residuals * (f.rms * f.rms - truth_rms * truth_rms) + f.model_error_penalty;
    f.rms = truth_rms;
    f.model_error_penalty = 0.0;  // the truth's replay has the data's sigmas only
    f.cost = 0.5 * f.n_residuals * truth_rms * truth_rms;
  }
  LawConfusion ct;
  const bool judged_truth = JudgeConfusion(at_truth, std::string(LawName(generating)), options, &ct, &why);
  r->numbers.emplace_back("confusion.truth_told_apart", judged_truth && ct.told_apart ? 1.0 : 0.0);
  r->numbers.emplace_back("confusion.fit_above_truth", excess);
}

FitRun FitStore(const Study& s, const std::string& store) {
  FitConfig config = s.fit;
  config.data = {store};
  std::string why;
  if (!config.IsValid(&why)) throw std::runtime_error(why);
  FitRun run;
  if (!RunFit(config, ProgressFn{}, &run, &why)) throw std::runtime_error(why);
  return run;
}

void RunFitTask(const Study& s, const StudyTask& t, TaskResult* r) {
  r->strings.emplace_back("store", t.store);
  AddFitColumns(FitStore(s, t.store), nullptr, r);
}

// Removes a file when it goes out of scope.
struct Scratch {
  std::string path;
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};

// The directions of a task's records (Study::directions); a second record's noise has its own
// seed, so that the run-up and the run-down of one truth are independent.
std::vector<std::pair<SweepDirection, std::uint64_t>> TaskRecords(const Study& s, const StudyTask& t) {
  constexpr std::uint64_t kSecondStream = 0x9E3779B97F4A7C15ULL;
  switch (s.directions) {
    case StudyDirections::kUp: return {{SweepDirection::kUp, t.seed}};
    case StudyDirections::kDown: return {{SweepDirection::kDown, t.seed}};
    case StudyDirections::kBoth:
      return {{SweepDirection::kUp, t.seed}, {SweepDirection::kDown, t.seed + kSecondStream}};
    default: return {{t.index % 2 == 1 ? SweepDirection::kDown : SweepDirection::kUp, t.seed}};
  }
}

// One record of the truth, made as studies/calibration makes it: synthesised, written as the
// DAQ's CSV under base (a name fixed by the task list and the task, so that messages naming it
// are the same wherever the task ran), imported as a user would, the CSV removed.
Sweep SynthesizedSweep(const Study& s, const Model& truth, SweepDirection direction,
                       std::uint64_t seed, const std::string& name, const std::string& base) {
  std::string why;
  SynthOptions o = s.synth;
  o.model = truth;
  o.seed = seed;
  o.direction = direction;
  RawRecord raw;
  if (!SynthesizeRecord(o, &raw, nullptr, &why)) throw std::runtime_error("synth: " + why);
  Scratch csv{base + ".csv"};
  if (!WriteRawCsv(raw, csv.path, &why)) throw std::runtime_error(why);
  ImportOptions io;
  io.name = name;
  io.clearance_m = truth.d;
  io.direction = o.direction;
  io.reduce.probe_angle_x_deg = o.probe_angle_x_deg;  // the user knows where the probes sit
  io.reduce.probe_angle_y_deg = o.probe_angle_y_deg;
  Sweep sweep;
  if (!ImportCsv(csv.path, io, &sweep, &why)) throw std::runtime_error("import: " + why);
  sweep.info.synthetic = true;
  sweep.info.synthesis = SynthesisAttributes(o);
  return sweep;
}

// The truth's records (TaskRecords) in one store in the temporary folder, fitted, removed.
void RunSyntheticFitTask(const Study& s, const StudyTask& t, TaskResult* r) {
  Model truth = s.base;
  truth.law = t.law;
  r->strings.emplace_back("law", std::string(LawName(t.law)));
  for (const auto& [name, v] : t.set) {
    *FindParameter(truth, name) = v;
    r->numbers.emplace_back("truth." + Column(name), v);
  }
  // The truths of the other fitted parameters too (fixed at the study's values), so that every
  // parameter of the coverage table has its estimate-against-truth (rubid report).
  for (const std::string& name : s.fit.free) {
    const bool design = std::any_of(t.set.begin(), t.set.end(), [&](const auto& x) { return x.first == name; });
    if (!design && FindParameter(truth, name)) r->numbers.emplace_back("truth." + Column(name), *FindParameter(truth, name));
  }
  r->numbers.emplace_back("seed", static_cast<double>(t.seed));
  std::string why;
  if (!truth.IsValid(&why)) throw std::runtime_error("invalid truth: " + why);
  const std::string base = (std::filesystem::temp_directory_path() /
                            ("rubid-study-" + HashHex(s.hash) + "-" + std::to_string(t.index))).string();
  const auto records = TaskRecords(s, t);
  std::vector<Sweep> sweeps;
  std::string directions;
  for (const auto& [direction, seed] : records) {
    std::string name = "record_" + std::to_string(t.index);
    if (records.size() > 1) name += "_" + std::string(DirectionName(direction));
    sweeps.push_back(SynthesizedSweep(s, truth, direction, seed, name, base));
    directions += (directions.empty() ? "" : ",") + std::string(DirectionName(direction));
  }
  r->strings.emplace_back("records", directions);
  Scratch store{base + ".h5"};
  if (!WriteStore(store.path, sweeps, StoreOptions(), &why)) throw std::runtime_error(why);
  const FitRun run = FitStore(s, store.path);
  AddFitColumns(run, &truth, r);
  // The record replayed at the truth, compared as the fit compares: the cost a fit should reach.
  double truth_rms = -1.0;
  if (!ReplayRmsAt(run.config, run.fitted, t.law, truth, &truth_rms, &why)) {
    throw std::runtime_error("replay at the truth: " + why);
  }
  r->numbers.emplace_back("truth.replay_rms", truth_rms);
  AddConfusionColumns(run, t.law, truth_rms, r);
}

// Tabs, newlines and backslashes escaped so that a result is one line of tab-separated fields.
std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\') out += "\\\\";
    else if (c == '\t') out += "\\t";
    else if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else out += c;
  }
  return out;
}

std::string Unescape(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '\\' || i + 1 == s.size()) {
      out += s[i];
      continue;
    }
    const char c = s[++i];
    out += c == 't' ? '\t' : c == 'n' ? '\n' : c == 'r' ? '\r' : c;
  }
  return out;
}

}  // namespace

TaskResult RunStudyTask(const Study& study, int index) {
  TaskResult r;
  r.index = index;
  try {
    if (index < 0 || index >= static_cast<int>(study.tasks.size()))
      throw std::out_of_range("task " + std::to_string(index) + " out of range");
    const StudyTask& t = study.tasks[index];
    if (study.kind == StudyKind::kSweep) RunSweepTask(study, t, &r);
    else if (study.kind == StudyKind::kFit) RunFitTask(study, t, &r);
    else RunSyntheticFitTask(study, t, &r);
    r.ok = true;
  } catch (const std::exception& e) {
    r.ok = false;
    r.error = e.what();
  }
  return r;
}

// index, ok|fail, error, N, N x (name, value), M, M x (name, value); doubles as %a.
std::string SerializeTaskResult(const TaskResult& r) {
  std::string out = std::to_string(r.index) + "\t" + (r.ok ? "ok" : "fail") + "\t" + Escape(r.error);
  out += "\t" + std::to_string(r.numbers.size());
  char buf[40];
  for (const auto& [n, v] : r.numbers) {
    std::snprintf(buf, sizeof buf, "%a", v);
    out += "\t" + Escape(n) + "\t" + buf;
  }
  out += "\t" + std::to_string(r.strings.size());
  for (const auto& [n, v] : r.strings) out += "\t" + Escape(n) + "\t" + Escape(v);
  return out;
}

bool ParseTaskResult(const std::string& line, TaskResult* r) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  for (std::string x; std::getline(ss, x, '\t');) f.push_back(x);
  if (!line.empty() && line.back() == '\t') f.push_back("");
  size_t i = 0;
  auto next = [&](std::string* v) {
    if (i >= f.size()) return false;
    *v = f[i++];
    return true;
  };
  auto count = [](const std::string& s, long* n) {
    char* end = nullptr;
    *n = std::strtol(s.c_str(), &end, 10);
    return !s.empty() && *end == '\0' && *n >= 0;
  };
  TaskResult out;
  std::string s, st, err;
  long n = 0;
  if (!next(&s) || !count(s, &n) || !next(&st) || (st != "ok" && st != "fail") || !next(&err)) return false;
  out.index = static_cast<int>(n);
  out.ok = st == "ok";
  out.error = Unescape(err);
  if (!next(&s) || !count(s, &n)) return false;
  for (long k = 0; k < n; ++k) {
    std::string name, v;
    if (!next(&name) || !next(&v)) return false;
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0') return false;
    out.numbers.emplace_back(Unescape(name), x);
  }
  if (!next(&s) || !count(s, &n)) return false;
  for (long k = 0; k < n; ++k) {
    std::string name, v;
    if (!next(&name) || !next(&v)) return false;
    out.strings.emplace_back(Unescape(name), Unescape(v));
  }
  if (i != f.size()) return false;
  *r = std::move(out);
  return true;
}

}  // namespace rubid
