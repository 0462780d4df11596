#include "rubid/report/report.h"

#include "rubid/report/bifurcation_plots.h"
#include "rubid/report/diagnostic_plots.h"

#include <cctype>
#include <filesystem>
#include <set>
#include <sstream>

#include "report_content.h"
#include "rubid/util/atomic_write.h"

namespace rubid {
namespace fs = std::filesystem;
using report_internal::Block;
using report_internal::Document;
using report_internal::Table;

bool ReportOptions::IsValid(std::string* why) const {
  if (!html && !markdown) {
    if (why) *why = "ReportOptions: neither html nor markdown is asked for";
    return false;
  }
  return plots.IsValid(why);
}

namespace {

std::string Html(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Md(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

bool IdChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == ':'; }

std::string FigurePrefix(int index) {
  std::string p = "f";
  p += std::to_string(index);
  p += '-';
  return p;
}

const char* kCss = R"(body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;max-width:1080px;margin:2em auto;padding:0 1em;color:#222;line-height:1.4}
h1{margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.8em}h3{margin-bottom:.3em}
table{border-collapse:collapse;margin:.6em 0;font-size:.92em}th,td{border:1px solid #ccc;padding:.25em .6em;vertical-align:top}
th{background:#f2f2f2;text-align:left}td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
tr.flag td{background:#fff1e6}
.warning{border:3px solid #b00020;background:#fde7ea;color:#7a0016;padding:.7em 1em;font-weight:bold;font-size:1.1em}
.verdict{border-left:6px solid #0072B2;background:#eef5fb;padding:.6em 1em;font-weight:bold}
figure{margin:1.2em 0}figure svg{max-width:100%;height:auto;display:block}figcaption{font-size:.9em;color:#444}
)";

void HtmlTable(const Table& t, std::ostringstream& o) {
  o << "<table>\n<tr>";
  for (const auto& h : t.header) o << "<th>" << Html(h) << "</th>";
  o << "</tr>\n";
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const bool flag = r < t.flagged_rows.size() && t.flagged_rows[r];
    o << (flag ? "<tr class=\"flag\">" : "<tr>");
    for (std::size_t c = 0; c < t.rows[r].size(); ++c) {
      const bool num = c < t.numeric.size() && t.numeric[c];
      o << (num ? "<td class=\"n\">" : "<td>") << Html(t.rows[r][c]) << "</td>";
    }
    o << "</tr>\n";
  }
  o << "</table>\n";
}

void MdTable(const Table& t, std::ostringstream& o) {
  o << "|";
  for (const auto& h : t.header) o << " " << (h.empty() ? " " : Md(h)) << " |";
  o << "\n|";
  for (std::size_t c = 0; c < t.header.size(); ++c) {
    o << (c < t.numeric.size() && t.numeric[c] ? "---:|" : "---|");
  }
  o << "\n";
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const bool flag = r < t.flagged_rows.size() && t.flagged_rows[r];
    o << "|";
    for (std::size_t c = 0; c < t.rows[r].size(); ++c) {
      const std::string cell = Md(t.rows[r][c]);
      o << " " << (flag && c == 0 ? "**" + cell + "**" : cell) << " |";
    }
    o << "\n";
  }
  o << "\n";
}

}  // namespace

std::string InlineSvg(const std::string& svg, const std::string& id_prefix) {
  std::string s = svg;
  // Drop the XML prolog and any DOCTYPE: HTML parses inline SVG without them.
  for (const char* open : {"<?xml", "<!DOCTYPE"}) {
    const auto a = s.find(open);
    if (a != std::string::npos) {
      const auto b = s.find('>', a);
      if (b != std::string::npos) s.erase(a, b - a + 1);
    }
  }
  // Namespace declarations are implied inside HTML (and name an outside address).
  for (const char* attr : {"xmlns:xlink=", "xmlns="}) {
    for (auto a = s.find(attr); a != std::string::npos; a = s.find(attr, a)) {
      const auto q = a + std::string(attr).size();
      if (q >= s.size() || (s[q] != '"' && s[q] != '\'')) { a = q; continue; }
      const auto end = s.find(s[q], q + 1);
      if (end == std::string::npos) break;
      s.erase(a, end - a + 1);
    }
  }
  // Collect ids, then prefix them and every local reference to them (#id in href or url()).
  std::set<std::string> ids;
  for (auto a = s.find("id="); a != std::string::npos; a = s.find("id=", a + 3)) {
    if (a == 0 || !std::isspace(static_cast<unsigned char>(s[a - 1]))) continue;
    const auto q = a + 3;
    if (q >= s.size() || (s[q] != '"' && s[q] != '\'')) continue;
    const auto end = s.find(s[q], q + 1);
    if (end == std::string::npos) break;
    ids.insert(s.substr(q + 1, end - q - 1));
  }
  std::string out;
  out.reserve(s.size() + ids.size() * 8);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const bool id_attr = i + 4 <= s.size() && s.compare(i, 3, "id=") == 0 && i > 0 &&
                         std::isspace(static_cast<unsigned char>(s[i - 1])) &&
                         (s[i + 3] == '"' || s[i + 3] == '\'');
    if (id_attr) {
      out += s.substr(i, 4) + id_prefix;
      i += 3;
      continue;
    }
    if (s[i] == '#' && i > 0 && (s[i - 1] == '"' || s[i - 1] == '\'' || s[i - 1] == '(')) {
      std::size_t j = i + 1;
      while (j < s.size() && IdChar(s[j])) ++j;
      if (ids.count(s.substr(i + 1, j - i - 1))) {
        out += "#" + id_prefix;
        continue;
      }
    }
    out += s[i];
  }
  return out;
}

namespace report_internal {

std::string RenderDocumentHtml(const Document& doc) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << Html(doc.title) << "</title>\n<style>\n" << kCss << "</style>\n</head>\n<body>\n<h1>"
    << Html(doc.title) << "</h1>\n";
  auto block = [&](const Block& b) {
    switch (b.kind) {
      case Block::kParagraph: o << "<p>" << Html(b.text) << "</p>\n"; break;
      case Block::kStrong: o << "<p class=\"verdict\">" << Html(b.text) << "</p>\n"; break;
      case Block::kWarning: o << "<p class=\"warning\">" << Html(b.text) << "</p>\n"; break;
      case Block::kHeading: o << "<h3>" << Html(b.text) << "</h3>\n"; break;
      case Block::kTable: HtmlTable(b.table, o); break;
      case Block::kFigure:
        o << "<figure id=\"fig" << b.figure_index << "\">\n"
          << InlineSvg(b.figure->svg, FigurePrefix(b.figure_index))
          << "\n<figcaption>Figure " << b.figure_index << ". " << Html(b.figure->title) << ". "
          << Html(b.figure->caption) << "</figcaption>\n</figure>\n";
        break;
    }
  };
  for (const Block& b : doc.preamble) block(b);
  o << "<p>Contents:";
  for (std::size_t i = 0; i < doc.sections.size(); ++i) {
    o << (i ? " · " : " ") << "<a href=\"#s" << i + 1 << "\">" << Html(doc.sections[i].title) << "</a>";
  }
  o << "</p>\n";
  for (std::size_t i = 0; i < doc.sections.size(); ++i) {
    o << "<h2 id=\"s" << i + 1 << "\">" << Html(doc.sections[i].title) << "</h2>\n";
    for (const Block& b : doc.sections[i].blocks) block(b);
  }
  o << "</body>\n</html>\n";
  return o.str();
}

std::string RenderDocumentMarkdown(const Document& doc) {
  std::ostringstream o;
  o << "# " << doc.title << "\n\n";
  auto block = [&](const Block& b) {
    switch (b.kind) {
      case Block::kParagraph: o << b.text << "\n\n"; break;
      case Block::kStrong: o << "**" << b.text << "**\n\n"; break;
      case Block::kWarning: o << "> **⚠ " << b.text << "**\n\n"; break;
      case Block::kHeading: o << "### " << b.text << "\n\n"; break;
      case Block::kTable: MdTable(b.table, o); break;
      case Block::kFigure:
        o << "![" << Md(b.figure->title) << "](plots/" << b.figure->name << ")\n\n*Figure "
          << b.figure_index << ". " << b.figure->title << ". " << b.figure->caption << "*\n\n";
        break;
    }
  };
  for (const Block& b : doc.preamble) block(b);
  for (const auto& s : doc.sections) {
    o << "## " << s.title << "\n\n";
    for (const Block& b : s.blocks) block(b);
  }
  return o.str();
}

}  // namespace report_internal

std::string RenderHtml(const FitSummary& result, const Ranking& ranking,
                       const std::vector<PlotFile>& plots) {
  return report_internal::RenderDocumentHtml(report_internal::BuildDocument(result, ranking, plots));
}

std::string RenderMarkdown(const FitSummary& result, const Ranking& ranking,
                           const std::vector<PlotFile>& plots) {
  return report_internal::RenderDocumentMarkdown(report_internal::BuildDocument(result, ranking, plots));
}

// The Bode, polar, cascade and centreline figures, measured against the best law, from the
// fit.h5 beside result.json; none (no error) when there is no fit.h5 or no ranked law.
bool AddDiagnosticPlots(const FitSummary& result, const Ranking& ranking, const std::string& out_dir,
                        const PlotOptions& options, std::vector<PlotFile>* plots, std::string* error) {
  const fs::path h5 = fs::path(out_dir) / "fit.h5";
  std::error_code ec;
  if (ranking.best.empty() || !fs::exists(h5, ec)) return true;
  std::vector<FitH5Sweep> curves;
  std::string why;
  if (!ReadFitH5Curves(h5.string(), &curves, &why)) {
    if (error) *error = "the diagnostic figures: " + why;
    return false;
  }
  const std::vector<DiagnosticGroup> groups = DiagnosticGroupsFromFit(result, ranking.best, curves);
  std::vector<PlotFile> more;
  if (!MakeDiagnosticPlots(groups, {std::begin(kAllDiagnosticKinds), std::end(kAllDiagnosticKinds)}, options,
                           PlotFormat::kSvg, &more, error))
    return false;
  for (PlotFile& p : more) {
    p.caption = "Measured (markers) against the " + ranking.best + " fit (lines). " + p.caption;
    plots->push_back(std::move(p));
  }
  return true;
}

bool WriteReport(const FitSummary& result, const std::string& out_dir, const ReportOptions& options,
                 ReportFiles* files, std::string* error) {
  if (!options.IsValid(error)) return false;
  Ranking ranking;
  if (!RankFitSummary(result, &ranking, error)) return false;
  std::vector<PlotFile> plots;
  if (!MakePlots(result, options.plots, &plots, error)) return false;
  if (!AddDiagnosticPlots(result, ranking, out_dir, options.plots, &plots, error)) return false;
  if (!AddBifurcationPlots(result, ranking, options.plots, &plots, error)) return false;
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    if (error) *error = "cannot create " + out_dir + ": " + ec.message();
    return false;
  }
  ReportFiles written;
  if (options.markdown) {
    const fs::path dir = fs::path(out_dir) / "plots";
    fs::create_directories(dir, ec);
    if (ec) {
      if (error) *error = "cannot create " + dir.string() + ": " + ec.message();
      return false;
    }
    std::set<std::string> names;
    for (const PlotFile& p : plots) {
      const std::string path = (dir / p.name).string();
      if (!WriteFileAtomic(path, p.svg, error)) return false;
      names.insert(p.name);
      written.plots.push_back(path);
    }
    // Figures of an earlier report that this one no longer has (only our own file names).
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      const std::string n = entry.path().filename().string();
      const bool ours = entry.path().extension() == ".svg" &&
                        (n.rfind("pkpk-", 0) == 0 || n.rfind("residuals-", 0) == 0 || n.rfind("orbit-", 0) == 0 ||
                         n.rfind("bode-", 0) == 0 || n.rfind("polar-", 0) == 0 || n.rfind("cascade-", 0) == 0 ||
                         n.rfind("centreline-", 0) == 0 || n.rfind("bifurcation-", 0) == 0);
      if (ours && !names.count(n)) fs::remove(entry.path(), ec);
    }
    written.markdown = (fs::path(out_dir) / "report.md").string();
    if (!WriteFileAtomic(written.markdown, RenderMarkdown(result, ranking, plots), error)) return false;
  }
  if (options.html) {
    written.html = (fs::path(out_dir) / "report.html").string();
    if (!WriteFileAtomic(written.html, RenderHtml(result, ranking, plots), error)) return false;
  }
  if (files) *files = std::move(written);
  return true;
}

bool WriteReportForResultFile(const std::string& result_json, const ReportOptions& options,
                              ReportFiles* files, std::string* error) {
  FitSummary result;
  if (!ReadFitSummary(result_json, &result, error)) return false;
  fs::path dir = fs::path(result_json).parent_path();
  if (dir.empty()) dir = ".";
  return WriteReport(result, dir.string(), options, files, error);
}

bool WriteReportForRun(const FitRun& run, const std::string& out_dir, const ReportOptions& options,
                       ReportFiles* files, std::string* error) {
  FitSummary result;
  if (!FitSummaryFromRun(run, (fs::path(out_dir) / "result.json").string(), &result, error)) return false;
  return WriteReport(result, out_dir, options, files, error);
}

}  // namespace rubid
