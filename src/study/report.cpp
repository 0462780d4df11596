// A study's report: what results.h5 holds, as tables and figures, in the fit report's document
// form (report/report_content.h) so that the HTML and the Markdown say the same.
#include "rubid/study/report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "report/report_content.h"
#include "report_parts.h"
#include "rubid/model/model.h"
#include "rubid/report/grid_plots.h"
#include "rubid/report/user_units.h"
#include "rubid/study/study.h"
#include "rubid/study/task.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/format.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

namespace fs = std::filesystem;
using report_internal::Block;
using report_internal::Document;
using report_internal::Section;
using report_internal::Table;

const std::vector<std::string> kLaws = {"piecewise", "rebound", "hunt-crossley", "kelvin-voigt"};

// "k / n = p %" (or "0 / 0" where nothing was counted).
std::string Share(int k, int n) {
  if (n == 0) return "0 / 0";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%d / %d = %.0f %%", k, n, 100.0 * k / n);
  return buf;
}

Block Paragraph(const std::string& text, Block::Kind kind = Block::kParagraph) {
  Block b;
  b.kind = kind;
  b.text = text;
  return b;
}

Block TableBlock(Table t) {
  Block b;
  b.kind = Block::kTable;
  b.table = std::move(t);
  return b;
}

// The fitted laws: those with a "<law>.rms" column, in the order of ContactLaw.
std::vector<std::string> FittedLaws(const StudyResults& r) {
  std::vector<std::string> out;
  for (const auto& l : kLaws) {
    if (r.Numbers(l + ".rms")) out.push_back(l);
  }
  return out;
}

// The law that made each record: the "law" column, or the one law fitted (files before it).
bool GeneratingLaws(const StudyResults& r, std::vector<std::string>* laws, std::string* error) {
  if (const auto* col = r.Strings("law")) {
    *laws = *col;
    return true;
  }
  const auto fitted = FittedLaws(r);
  if (fitted.size() == 1) {
    laws->assign(r.rows(), fitted[0]);
    return true;
  }
  *error = r.path + ": no 'law' column and " + std::to_string(fitted.size()) +
           " laws fitted: cannot tell which law made each record";
  return false;
}

double Cell(const std::vector<double>* col, size_t i) { return col ? (*col)[i] : std::nan(""); }

// The parameters a law's fit freed, from its "<law>.<column>.identifiable" columns, in
// ParameterNames() order.
std::vector<std::string> FreedParameters(const StudyResults& r, const std::string& law) {
  std::vector<std::string> out;
  for (const auto& p : ParameterNames()) {
    if (r.Numbers(law + "." + StudyColumn(p) + ".identifiable")) out.push_back(p);
  }
  return out;
}

struct Context {
  explicit Context(const StudyResults& results) : r(results) {}
  const StudyResults& r;
  double shaft_k = Model{}.k;  // N/m: K_c is shown as a multiple of it
  Document doc;
  std::vector<ColourMapFigure> maps;
  std::vector<ScatterFigure> scatters;
  std::string coverage_markdown;
};

void Preamble(Context* c, const std::string& study_note) {
  const StudyResults& r = c->r;
  int failed = 0;
  for (int ok : r.ok) failed += !ok;
  c->doc.title = "Study report: " + fs::path(r.path).parent_path().filename().string();
  if (r.kind == "synthetic-fit") {
    c->doc.preamble.push_back(Paragraph("All records of this study are SYNTHETIC: made by rubid's simulator from "
                                        "known truths, then imported and fitted.", Block::kWarning));
  }
  c->doc.preamble.push_back(Paragraph("Kind " + r.kind + ", " + std::to_string(r.rows()) + " tasks, " +
                                      std::to_string(failed) + " failed; task list " + r.task_list_hash + "; from " +
                                      r.path + "."));
  if (!study_note.empty()) c->doc.preamble.push_back(Paragraph(study_note));
}

void FailedTasks(Context* c) {
  const StudyResults& r = c->r;
  Section s;
  s.title = "Failed tasks";
  Table t;
  t.header = {"task", "label", "error"};
  t.numeric = {true, false, false};
  for (size_t i = 0; i < r.rows(); ++i) {
    if (!r.ok[i]) t.rows.push_back({std::to_string(r.task[i]), r.label[i], r.error[i]});
  }
  if (t.rows.empty()) s.blocks.push_back(Paragraph("None: every task ran."));
  else s.blocks.push_back(TableBlock(std::move(t)));
  c->doc.sections.push_back(std::move(s));
}

}  // namespace

const std::vector<std::string>& StudyDerivedMapColumns() {
  static const std::vector<std::string> names = {"hysteresis_pp_x_um", "max_jump_pp_x_um_up",
                                                 "max_jump_pp_x_um_down", "motion_class_up",
                                                 "motion_class_down"};
  return names;
}

bool StudyReportOptions::IsValid(std::string* why) const { return plots.IsValid(why); }

bool StudyCoverage(const StudyResults& r, std::vector<CoverageRow>* rows, std::string* error) {
  rows->clear();
  std::vector<std::string> gen;
  if (!GeneratingLaws(r, &gen, error)) return false;
  std::vector<std::string> order;
  for (const auto& g : gen) {
    if (std::find(order.begin(), order.end(), g) == order.end()) order.push_back(g);
  }
  for (const auto& law : order) {
    const auto* fit_ok = r.Numbers(law + ".ok");
    for (const auto& p : FreedParameters(r, law)) {
      const auto* ident = r.Numbers(law + "." + StudyColumn(p) + ".identifiable");
      const auto* covered = r.Numbers(law + "." + StudyColumn(p) + ".covered");
      CoverageRow row{law, p};
      for (size_t i = 0; i < r.rows(); ++i) {
        if (gen[i] != law || !r.ok[i] || !(Cell(fit_ok, i) == 1.0)) continue;
        ++row.fits;
        if (Cell(ident, i) != 1.0) continue;
        ++row.identifiable;
        row.covered += Cell(covered, i) == 1.0;
      }
      rows->push_back(row);
    }
  }
  return true;
}

bool StudyConfusion(const StudyResults& r, ConfusionTable* table, std::string* error) {
  *table = ConfusionTable{};
  const auto* first = r.Strings("confusion.ranked_first");
  const auto* apart = r.Numbers("confusion.told_apart");
  const auto* apart_truth = r.Numbers("confusion.truth_told_apart");
  const auto* above = r.Numbers("confusion.fit_above_truth");
  table->has_truth = apart_truth && above;
  table->fitted = FittedLaws(r);
  if (table->fitted.size() < 2 || !first || !apart) return false;
  std::vector<std::string> gen;
  if (!GeneratingLaws(r, &gen, error)) return false;
  for (size_t i = 0; i < r.rows(); ++i) {
    if (!r.ok[i]) continue;
    auto row = std::find_if(table->rows.begin(), table->rows.end(), [&](const ConfusionRow& x) { return x.law == gen[i]; });
    if (row == table->rows.end()) {
      table->rows.push_back({gen[i], 0, std::vector<int>(table->fitted.size(), 0)});
      row = table->rows.end() - 1;
    }
    ++row->records;
    for (size_t k = 0; k < table->fitted.size(); ++k) row->first[k] += (*first)[i] == table->fitted[k];
    row->generating_first += (*first)[i] == gen[i];
    row->told_apart += (*apart)[i] == 1.0;
    if (!table->has_truth) continue;
    row->told_apart_at_truth += (*apart_truth)[i] == 1.0;
    row->fit_above_truth += (*above)[i] > table->above_truth_limit;
  }
  return true;
}

namespace {

// The coverage table, in the layout of docs/uncertainty.md's, and its Markdown for the caller.
void CoverageSection(Context* c, const std::vector<CoverageRow>& rows) {
  Section s;
  s.title = "Calibration: coverage of the 95 % intervals";
  const std::string interval = c->r.covered_rule.empty()
                                   ? "Wald's (this results.h5 predates the attribute that names the interval its "
                                     ".covered columns test)"
                                   : c->r.covered_rule;
  s.blocks.push_back(Paragraph("Per parameter the generating law's fit frees: over the fits that flag it "
                               "identifiable, how often the 95 % interval holds the truth. Interval: " +
                               interval + ". Goal: at least 90 %."));
  Table t;
  t.header = {"generating law", "parameter", "fits", "identifiable", "95 % interval holds the truth"};
  t.numeric = {false, false, true, true, true};
  std::ostringstream md;
  md << "| generating law | parameter | fits | identifiable | 95 % interval holds the truth |\n"
     << "|---|---|---:|---:|---:|\n";
  for (const CoverageRow& row : rows) {
    const std::string share = Share(row.covered, row.identifiable);
    t.rows.push_back({row.law, row.parameter, std::to_string(row.fits), std::to_string(row.identifiable), share});
    t.flagged_rows.push_back(row.identifiable > 0 && row.covered < 0.9 * row.identifiable);
    md << "| " << row.law << " | " << row.parameter << " | " << row.fits << " | " << row.identifiable << " | "
       << share << " |\n";
  }
  c->coverage_markdown = md.str();
  s.blocks.push_back(TableBlock(std::move(t)));
  c->doc.sections.push_back(std::move(s));
}

// Per parameter: estimate against truth, coloured by whether the interval holds the truth.
void TruthScatters(Context* c, const std::vector<CoverageRow>& rows, const std::vector<std::string>& gen) {
  const StudyResults& r = c->r;
  for (const CoverageRow& row : rows) {
    const std::string col = StudyColumn(row.parameter), key = row.law + "." + col;
    const auto *truth = r.Numbers("truth." + col), *est = r.Numbers(key);
    if (!truth || !est) continue;
    const auto *ident = r.Numbers(key + ".identifiable"), *covered = r.Numbers(key + ".covered");
    const UserUnit u = UserUnitFor(row.parameter, c->shaft_k, ParameterUnit(row.parameter));
    ScatterFigure f;
    f.name = "truth-" + std::to_string(c->scatters.size() + 1) + ".svg";
    f.title = row.law + " fit: " + row.parameter + " estimated against the truth";
    f.caption = "One point per record made with " + row.law + "; the dashed line is estimate = truth.";
    f.x_label = "truth " + row.parameter + ", " + u.label;
    f.y_label = "estimate " + row.parameter + ", " + u.label;
    f.group_names = {"interval holds the truth", "interval misses it", "not identifiable"};
    for (size_t i = 0; i < r.rows(); ++i) {
      if (gen[i] != row.law || !r.ok[i] || !std::isfinite((*est)[i])) continue;
      double e = (*est)[i];
      if (row.parameter == "beta") e = (*truth)[i] + std::remainder(e - (*truth)[i], 2 * kPi);
      f.x.push_back((*truth)[i] * u.per_si);
      f.y.push_back(e * u.per_si);
      f.group.push_back(Cell(ident, i) != 1.0 ? 2 : Cell(covered, i) == 1.0 ? 0 : 1);
    }
    f.log = row.parameter == "Kc" || row.parameter == "Kh";  // stiffnesses: fitted in log, bounds decades apart
    if (!f.x.empty()) c->scatters.push_back(std::move(f));
  }
  if (c->scatters.empty()) return;
  Section s;
  s.title = "Estimates against the truths";
  s.blocks.push_back(Paragraph("Figures follow, one per parameter."));
  c->doc.sections.push_back(std::move(s));
}

void ConfusionSection(Context* c, const ConfusionTable& t) {
  Section s;
  s.title = "Confusion: which law ranks first";
  s.blocks.push_back(Paragraph("Each record fitted with every law. Ranked first by weighted rms; told apart: "
                               "the generating law leads every other by more than 10 in AIC, except a law "
                               "nesting it (Kelvin-Voigt nests piecewise, and rebound in its stiff limit), against "
                               "which the likelihood ratio stays below 3.84 (5.99 for rebound's two extra "
                               "parameters; rubid/rank/confusion.h)." +
                               std::string(t.has_truth
                                   ? " At the truth: the same judgement with the generating law's fit replaced by "
                                     "the record replayed at its truth — what a fit that found the truth's cost would "
                                     "tell apart; a record not told apart there is ambiguous at its noise. Fit above "
                                     "its truth: records whose generating-law fit stopped more than 3.84 in "
                                     "-2 log L above the truth's replay (a local minimum)."
                                   : "")));
  Table table;
  table.header = {"generating law", "records"};
  for (const auto& l : t.fitted) table.header.push_back("ranked first: " + l);
  table.header.push_back("generating law first");
  table.header.push_back("told apart");
  if (t.has_truth) {
    table.header.push_back("told apart at the truth");
    table.header.push_back("fit above its truth");
  }
  table.numeric.assign(table.header.size(), true);
  table.numeric[0] = false;
  ConfusionRow all{"all", 0, std::vector<int>(t.fitted.size(), 0)};
  auto add = [&](const ConfusionRow& row) {
    std::vector<std::string> cells = {row.law, std::to_string(row.records)};
    for (int n : row.first) cells.push_back(std::to_string(n));
    cells.push_back(Share(row.generating_first, row.records));
    cells.push_back(Share(row.told_apart, row.records));
    if (t.has_truth) {
      cells.push_back(Share(row.told_apart_at_truth, row.records));
      cells.push_back(std::to_string(row.fit_above_truth));
    }
    table.rows.push_back(std::move(cells));
  };
  for (const ConfusionRow& row : t.rows) {
    add(row);
    all.records += row.records;
    for (size_t k = 0; k < row.first.size(); ++k) all.first[k] += row.first[k];
    all.generating_first += row.generating_first;
    all.told_apart += row.told_apart;
    all.told_apart_at_truth += row.told_apart_at_truth;
    all.fit_above_truth += row.fit_above_truth;
  }
  if (t.rows.size() > 1) add(all);
  s.blocks.push_back(TableBlock(std::move(table)));
  c->doc.sections.push_back(std::move(s));
}

bool SyntheticSections(Context* c, std::string* error) {
  std::vector<std::string> gen;
  if (!GeneratingLaws(c->r, &gen, error)) return false;
  std::vector<CoverageRow> rows;
  if (!StudyCoverage(c->r, &rows, error)) return false;
  CoverageSection(c, rows);
  ConfusionTable t;
  if (StudyConfusion(c->r, &t, error)) {
    ConfusionSection(c, t);
  } else if (t.fitted.size() > 1) {
    Section s;
    s.title = "Confusion: which law ranks first";
    s.blocks.push_back(Paragraph("Several laws were fitted, but " + c->r.path +
                                 " has no confusion columns (confusion.ranked_first, confusion.told_apart)."));
    c->doc.sections.push_back(std::move(s));
  }
  TruthScatters(c, rows, gen);
  return true;
}

// A fit study: per store the rms of every law and the law of the lowest rms.
void FitSection(Context* c) {
  const StudyResults& r = c->r;
  const auto laws = FittedLaws(r);
  const auto* store = r.Strings("store");
  Section s;
  s.title = "Stores by laws: weighted rms";
  Table t;
  t.header = {"store"};
  for (const auto& l : laws) t.header.push_back(l + " rms, -");
  t.header.push_back("best law (lowest rms)");
  t.numeric.assign(t.header.size(), true);
  t.numeric.front() = t.numeric.back() = false;
  for (size_t i = 0; i < r.rows(); ++i) {
    std::vector<std::string> cells = {store && !(*store)[i].empty() ? (*store)[i] : r.label[i]};
    std::string best = r.ok[i] ? "" : "failed";
    double lowest = INFINITY;
    for (const auto& l : laws) {
      const double rms = Cell(r.Numbers(l + ".rms"), i), ok = Cell(r.Numbers(l + ".ok"), i);
      cells.push_back(ok == 1.0 && std::isfinite(rms) ? FormatSignificant(rms, 3) : "—");
      if (ok == 1.0 && rms < lowest) lowest = rms, best = l;
    }
    cells.push_back(best.empty() ? "—" : best);
    t.rows.push_back(std::move(cells));
  }
  s.blocks.push_back(TableBlock(std::move(t)));
  c->doc.sections.push_back(std::move(s));
}

bool SweepSection(Context* c, const StudyReportOptions& o, std::string* error) {
  std::vector<std::string> columns = o.map_columns.empty() ? study_internal::DefaultMapColumns(c->r) : o.map_columns;
  std::string note;
  if (!study_internal::SweepMaps(c->r, columns, c->shaft_k, &c->maps, &note, error)) return false;
  Section s;
  s.title = "Maps";
  s.blocks.push_back(Paragraph(note.empty() ? "Figures follow, one per column (" + std::to_string(c->maps.size()) +
                                                  "); each map's cells are in plots/map-N.csv."
                                            : note));
  c->doc.sections.push_back(std::move(s));
  return true;
}

// The study file it was run from, if it can still be read: its shaft stiffness (K_c's unit)
// and whether it still gives the same task list.
std::string ReadStudyFile(const StudyResults& r, double* shaft_k) {
  if (r.study_file.empty()) return "";
  std::error_code ec;
  if (!fs::is_regular_file(r.study_file, ec)) return "Study file " + r.study_file + ": no longer there.";
  Study study;
  std::string why;
  if (!LoadStudy(r.study_file, &study, &why)) return "Study file " + r.study_file + ": cannot be read now (" + why + ").";
  *shaft_k = study.base.k;
  if (HashHex(study.hash) != r.task_list_hash)
    return "Study file " + r.study_file + ": its tasks changed since (task list " + HashHex(study.hash) + ").";
  return "Study file " + r.study_file + ".";
}

// Attaches the figures to the sections that announced them, in order.
void PlaceFigures(Document* doc, const std::vector<PlotFile>& figures) {
  int index = 0;
  for (const PlotFile& f : figures) {
    const bool map = f.kind == PlotKind::kColourMap;
    for (Section& s : doc->sections) {
      if ((map && s.title == "Maps") || (!map && s.title == "Estimates against the truths")) {
        Block b;
        b.kind = Block::kFigure;
        b.figure = &f;
        b.figure_index = ++index;
        s.blocks.push_back(b);
      }
    }
  }
}

// "mu, -" -> "mu (-)": a header cell without a comma.
std::string CsvHeader(const std::string& label) {
  const auto at = label.rfind(", ");
  std::string h = at == std::string::npos ? label : label.substr(0, at) + " (" + label.substr(at + 2) + ")";
  std::replace(h.begin(), h.end(), ',', ';');
  return h;
}

std::string MapCsv(const ColourMapFigure& m) {
  std::ostringstream o;
  o << CsvHeader(m.x_label) << "," << CsvHeader(m.y_label) << "," << CsvHeader(m.value_label) << "\n";
  o.precision(10);
  for (size_t iy = 0; iy < m.y.size(); ++iy) {
    for (size_t ix = 0; ix < m.x.size(); ++ix) o << m.x[ix] << "," << m.y[iy] << "," << m.values[iy * m.x.size() + ix] << "\n";
  }
  return o.str();
}

bool WriteFiles(const Context& c, const std::vector<PlotFile>& figures, const std::string& out_dir,
                StudyReportFiles* files, std::string* error) {
  const fs::path dir = fs::path(out_dir) / "plots";
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    *error = "cannot create " + dir.string() + ": " + ec.message();
    return false;
  }
  StudyReportFiles w;
  std::set<std::string> names;
  for (const PlotFile& f : figures) {
    w.figures.push_back((dir / f.name).string());
    names.insert(f.name);
    if (!WriteFileAtomic(w.figures.back(), f.svg, error)) return false;
  }
  for (size_t k = 0; k < c.maps.size(); ++k) {
    const std::string name = fs::path(c.maps[k].name).replace_extension(".csv").string();
    w.map_data.push_back((dir / name).string());
    names.insert(name);
    if (!WriteFileAtomic(w.map_data.back(), MapCsv(c.maps[k]), error)) return false;
  }
  for (const auto& e : fs::directory_iterator(dir, ec)) {  // figures of an earlier report only
    const std::string n = e.path().filename().string();
    if ((n.rfind("map-", 0) == 0 || n.rfind("truth-", 0) == 0) && !names.count(n)) fs::remove(e.path(), ec);
  }
  w.markdown = (fs::path(out_dir) / "report.md").string();
  w.html = (fs::path(out_dir) / "report.html").string();
  if (!WriteFileAtomic(w.markdown, report_internal::RenderDocumentMarkdown(c.doc), error)) return false;
  if (!WriteFileAtomic(w.html, report_internal::RenderDocumentHtml(c.doc), error)) return false;
  w.coverage_markdown = c.coverage_markdown;
  if (files) *files = std::move(w);
  return true;
}

}  // namespace

bool WriteStudyReport(const std::string& study_dir, const std::string& out_dir,
                      const StudyReportOptions& options, StudyReportFiles* files, std::string* error) {
  if (!options.IsValid(error)) return false;
  std::error_code ec;
  const std::string path = fs::is_directory(study_dir, ec) ? (fs::path(study_dir) / "results.h5").string() : study_dir;
  if (!fs::exists(path, ec)) {
    *error = path + ": no such file (rubid report STUDY_DIR draws the results.h5 that rubid study wrote there)";
    return false;
  }
  StudyResults r;
  if (!ReadStudyResults(path, &r, error)) return false;
  Context c(r);
  const std::string note = ReadStudyFile(r, &c.shaft_k);
  Preamble(&c, note);
  bool ok = true;
  if (r.kind == "sweep") ok = SweepSection(&c, options, error);
  else if (r.kind == "synthetic-fit") ok = SyntheticSections(&c, error);
  else FitSection(&c);
  if (!ok) return false;
  if (!options.map_columns.empty() && r.kind != "sweep") {
    *error = "map columns: " + path + " is a " + r.kind + " study; colour maps are drawn for sweep studies";
    return false;
  }
  FailedTasks(&c);
  std::vector<PlotFile> figures;
  if (!DrawGridFigures(c.maps, c.scatters, options.plots, &figures, error)) return false;
  PlaceFigures(&c.doc, figures);
  return WriteFiles(c, figures, out_dir, files, error);
}

}  // namespace rubid
