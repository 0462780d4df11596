// rubid plot: the diagnostic plots (Bode, polar, full-spectrum cascade, shaft centreline) of a
// measurement store or a simulated sweep (`rubid sweep -o FILE.h5`), as SVG or PNG.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "cli_common.h"
#include "commands.h"
#include "rubid/features/reduce.h"
#include "rubid/measurements/store.h"
#include "rubid/rank/rank.h"
#include "rubid/report/diagnostic_plots.h"
#include "rubid/report/fit_summary.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/output_path.h"
#include "rubid/util/units.h"

namespace rubid::cli {
namespace {
namespace fs = std::filesystem;

struct PlotArgs {
  std::string input, out, kind, format, gnuplot = "gnuplot";
  std::vector<std::string> sweeps;
};

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// A sweep `rubid sweep` simulated (drawn as lines), not a record (markers).
bool IsSimulation(const Sweep& s) { return s.info.source.rfind("rubid sweep", 0) == 0; }

// The store's sweeps (those named by --sweep, when given), one group per clearance.
std::vector<DiagnosticGroup> GroupsOf(const std::vector<Sweep>& sweeps, const PlotArgs& a) {
  for (const std::string& want : a.sweeps) {
    bool found = false;
    std::string names;
    for (const Sweep& s : sweeps) found = found || s.info.name == want, names += " " + s.info.name;
    if (!found) throw std::invalid_argument("--sweep " + want + ": not in " + a.input + " (it has:" + names + ")");
  }
  std::vector<DiagnosticGroup> groups;
  for (const Sweep& s : sweeps) {
    if (!a.sweeps.empty() && std::find(a.sweeps.begin(), a.sweeps.end(), s.info.name) == a.sweeps.end()) continue;
    auto it = std::find_if(groups.begin(), groups.end(), [&](const DiagnosticGroup& g) {
      return std::abs(g.clearance_m - s.info.clearance_m) < 1e-9;
    });
    if (it == groups.end()) {
      DiagnosticGroup g;
      g.id = std::to_string(groups.size() + 1);
      g.clearance_m = s.info.clearance_m;
      g.title = "clearance " + FormatSignificant(s.info.clearance_m * 1e6, 3) + " µm";
      groups.push_back(g);
      it = groups.end() - 1;
    }
    DiagnosticSeries d = SeriesFromSweep(s, IsSimulation(s));
    d.label += IsSimulation(s) ? " simulated" : s.info.synthetic ? " synthetic record" : " measured";
    if (IsSimulation(s)) d.colour = "#0072B2";
    it->title += std::string(it->series.empty() ? ": " : ", ") + s.info.name;
    it->series.push_back(std::move(d));
  }
  return groups;
}

// A store written before the full spectrum: computed from its raw channels when it has them,
// else left out (the cascade says so).
void AddMissingSpectrum(const std::string& path, Sweep* s) {
  if (s->full_spectrum || s->raw_samples == 0) return;
  std::string why;
  RawRecord raw;
  if (!ReadRaw(path, s->info.name, &raw, &why)) throw std::runtime_error(why);
  s->raw = std::move(raw);
  FullSpectrumTable t;
  if (FullSpectrumFromRaw(*s, &t, &why)) {
    s->full_spectrum = std::move(t);
    std::cerr << "rubid plot: " << path << ": sweep " << s->info.name
              << " has no stored full spectrum (a store from before it): computed from its raw channels\n";
  } else {
    std::cerr << "rubid plot: " << path << ": no full spectrum: " << why << "\n";
  }
  s->raw.reset();
}

PlotFormat FormatOf(const PlotArgs& a) {
  if (a.format == "png") return PlotFormat::kPng;
  if (a.format == "svg") return PlotFormat::kSvg;
  if (!a.format.empty()) throw std::invalid_argument("--format '" + a.format + "': expected svg or png");
  return !a.kind.empty() && EndsWith(a.out, ".png") ? PlotFormat::kPng : PlotFormat::kSvg;
}

bool IsFitResult(const std::string& input);
std::vector<DiagnosticGroup> FitGroups(const std::string& input, const std::vector<std::string>& only);
std::vector<DiagnosticGroup> StoreGroups(const PlotArgs& a);
std::vector<DiagnosticGroup> CsvGroups(const std::string& path);
void Write(const PlotArgs& a, const std::vector<DiagnosticKind>& kinds, const std::vector<PlotFile>& plots);

void Run(const PlotArgs& a) {
  std::vector<DiagnosticKind> kinds;
  if (!a.kind.empty()) {
    DiagnosticKind k;
    if (!ParseDiagnosticKind(a.kind, &k))
      throw std::invalid_argument("--kind '" + a.kind + "': expected bode, polar, cascade or centreline");
    kinds.push_back(k);
  } else {
    kinds.assign(std::begin(kAllDiagnosticKinds), std::end(kAllDiagnosticKinds));
  }
  const PlotFormat format = FormatOf(a);
  const std::string ext = format == PlotFormat::kPng ? ".png" : ".svg";
  if (!a.kind.empty() && (EndsWith(a.out, ".svg") || EndsWith(a.out, ".png")) && !EndsWith(a.out, ext))
    throw std::invalid_argument("-o " + a.out + ": the name says another format than --format " + a.format);
  std::error_code ec;
  if (a.kind.empty() && a.out == "-")
    throw std::invalid_argument("-o -: without --kind the output is a folder of plots; give --kind for one plot on standard output");
  if (a.kind.empty() && fs::exists(a.out, ec) && !fs::is_directory(a.out, ec))
    throw std::invalid_argument("-o " + a.out + ": without --kind the output is a folder (one file per plot), "
                                "and this is a file");
  if (!a.kind.empty()) PrepareOutput(a.out);

  std::string error;
  std::vector<DiagnosticGroup> groups;
  if (IsFitResult(a.input)) {
    groups = FitGroups(a.input, a.sweeps);
  } else if (EndsWith(a.input, ".csv")) {
    groups = CsvGroups(a.input);
  } else {
    groups = StoreGroups(a);
  }
  if (groups.empty()) throw std::runtime_error(a.input + ": no sweeps to plot");
  if (!a.kind.empty() && groups.size() > 1)
    throw std::invalid_argument("-o " + a.out + " is one file, and " + a.input + " holds " +
                                std::to_string(groups.size()) + " clearances: name one with --sweep, or give a folder without --kind");
  PlotOptions options;
  options.gnuplot = a.gnuplot;
  std::vector<PlotFile> plots;
  if (!MakeDiagnosticPlots(groups, kinds, options, format, &plots, &error)) throw std::runtime_error(error);
  Write(a, kinds, plots);
}

// A fit's output (its folder, result.json or fit.h5): measured against the best law.
bool IsFitResult(const std::string& input) {
  std::error_code ec;
  return fs::is_directory(input, ec) || EndsWith(input, ".json") || fs::path(input).filename() == "fit.h5";
}

std::vector<DiagnosticGroup> FitGroups(const std::string& input, const std::vector<std::string>& only) {
  std::error_code ec;
  const fs::path dir = fs::is_directory(input, ec) ? fs::path(input) : fs::path(input).parent_path();
  const fs::path json = EndsWith(input, ".json") ? fs::path(input) : dir / "result.json";
  FitSummary summary;
  Ranking ranking;
  std::vector<FitH5Sweep> curves;
  std::string error;
  if (!ReadFitSummary(json.string(), &summary, &error) || !RankFitSummary(summary, &ranking, &error) ||
      !ReadFitH5Curves((json.parent_path().empty() ? fs::path(".") : json.parent_path()).append("fit.h5").string(),
                       &curves, &error))
    throw std::runtime_error(error);
  if (ranking.best.empty()) throw std::runtime_error(json.string() + ": no law was ranked: " + ranking.verdict);
  for (const std::string& want : only) {
    if (std::none_of(summary.sweeps.begin(), summary.sweeps.end(), [&](const SweepSummary& s) { return s.name == want; }))
      throw std::invalid_argument("--sweep " + want + ": not in " + json.string());
  }
  if (!only.empty()) {
    std::erase_if(summary.sweeps, [&](const SweepSummary& s) {
      return std::find(only.begin(), only.end(), s.name) == only.end();
    });
  }
  return DiagnosticGroupsFromFit(summary, ranking.best, curves);
}

std::vector<DiagnosticGroup> StoreGroups(const PlotArgs& a) {
  std::string error;
  if (!CheckStore(a.input, &error)) throw std::runtime_error(error);
  std::vector<Sweep> sweeps;
  if (!ReadStore(a.input, false, &sweeps, &error)) throw std::runtime_error(error);
  for (Sweep& s : sweeps) AddMissingSpectrum(a.input, &s);
  return GroupsOf(sweeps, a);
}

// A `rubid sweep` CSV (one row per speed; a family has a leading `vary` column): one group, a
// series per family member and direction. It has no full spectrum (the cascade says so).
std::vector<DiagnosticGroup> CsvGroups(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) head.push_back(c);
  auto col = [&](const std::string& name, bool required) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end() && required)
      throw std::runtime_error(path + ":1: no column " + name + " (not a rubid sweep CSV)");
    return it == head.end() ? -1 : static_cast<int>(it - head.begin());
  };
  const int vary = col("vary", false), dir = col("direction", true);
  const char* names[] = {"speed_rpm", "amp_1x_x_um", "amp_1x_y_um", "phase_1x_x_deg", "phase_1x_y_deg", "mean_x_um", "mean_y_um"};
  int at[7];
  for (int i = 0; i < 7; ++i) at[i] = col(names[i], true);
  DiagnosticGroup g;
  g.id = "1";
  g.title = std::filesystem::path(path).filename().string() + " (simulated)";
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (cells.size() != head.size()) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " +
                                                              std::to_string(cells.size()) + " cells, the header has " +
                                                              std::to_string(head.size()));
    const std::string label = (vary >= 0 ? cells[vary] + " " : "") + "simulated (" + cells[dir] + ")";
    if (g.series.empty() || g.series.back().label != label) {
      DiagnosticSeries d;
      d.label = label;
      d.fitted = true;
      d.down = cells[dir] == "down";
      static const char* palette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9"};
      std::size_t members = 0;
      for (const DiagnosticSeries& e : g.series) members += !e.down;
      d.colour = palette[(d.down && members > 0 ? members - 1 : members) % 6];
      g.series.push_back(d);
    }
    DiagnosticSeries& d = g.series.back();
    std::vector<double>* dst[] = {&d.speed_rpm, &d.amp_1x_x_um, &d.amp_1x_y_um, &d.phase_1x_x_deg, &d.phase_1x_y_deg, &d.mean_x_um, &d.mean_y_um};
    for (int i = 0; i < 7; ++i) {
      char* end = nullptr;
      const double v = std::strtod(cells[at[i]].c_str(), &end);
      if (end == cells[at[i]].c_str() || *end != '\0')
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + names[i] + " '" + cells[at[i]] + "' is not a number");
      dst[i]->push_back(v);
    }
  }
  if (g.series.empty()) throw std::runtime_error(path + ": no rows");
  return {g};
}

void Write(const PlotArgs& a, const std::vector<DiagnosticKind>& kinds, const std::vector<PlotFile>& plots) {
  std::error_code ec;
  if (!a.kind.empty()) {
    AtomicWrite(a.out, [&](std::ostream& os) { os << plots.front().svg; });
    std::cerr << "rubid plot: " << DiagnosticKindName(kinds.front()) << " -> " << a.out << "\n";
    return;
  }
  fs::create_directories(a.out, ec);
  if (ec) throw std::runtime_error("-o " + a.out + ": cannot create the folder: " + ec.message());
  for (const PlotFile& p : plots) {
    AtomicWrite((fs::path(a.out) / p.name).string(), [&](std::ostream& os) { os << p.svg; });
  }
  std::cerr << "rubid plot: " << plots.size() << " plots -> " << a.out << "\n";
}

}  // namespace

void RegisterPlot(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "plot", "Draw the diagnostic plots of a store or a simulated sweep (.h5): Bode, polar, "
              "full-spectrum cascade and shaft centreline");
  auto a = std::make_shared<PlotArgs>();
  cmd->add_option("input", a->input, "Measurement store (rubid import, rubid synth), simulated sweep "
                                     "(rubid sweep -o FILE.h5), or a fit's folder (its result.json and "
                                     "fit.h5: measured against the best law)")->required();
  cmd->add_option("-o,--output", a->out,
                  "A folder (one file per plot and clearance: bode-1.svg, polar-1.svg, ...) or, with "
                  "--kind, one file (FILE.svg, FILE.png, - for standard output)")->required();
  cmd->add_option("--kind", a->kind, "One plot: bode, polar, cascade or centreline");
  cmd->add_option("--format", a->format, "svg or png (gnuplot's pngcairo); default svg, or png for -o FILE.png");
  cmd->add_option("--sweep", a->sweeps, "Only these sweeps of the store (repeat or comma-separate)")->delimiter(',');
  cmd->add_option("--gnuplot", a->gnuplot, "gnuplot program (draws the plots)")->capture_default_str();
  cmd->callback([a]() { Run(*a); });
}

}  // namespace rubid::cli
