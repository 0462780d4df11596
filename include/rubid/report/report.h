// The fit report: DIR/report.html (self-contained: figures inline as SVG, no external assets,
// opens from disk) and DIR/report.md (Markdown, figures as DIR/plots/*.svg beside it). Content:
// the data, the ranking with its verdict, the parameters in user units with intervals and
// identifiability, pk-pk and residuals against speed, orbits, the fit settings, the versions.
// Every file is written atomically; rebuilding from the same result.json gives the same bytes.
#pragma once

#include <string>
#include <vector>

#include "rubid/rank/rank.h"
#include "rubid/report/fit_summary.h"
#include "rubid/report/plots.h"

namespace rubid {

struct ReportOptions {
  PlotOptions plots;
  bool html = true;      // write report.html
  bool markdown = true;  // write report.md and plots/*.svg

  bool IsValid(std::string* why) const;
};

struct ReportFiles {
  std::string html, markdown;      // paths written (empty when not asked for)
  std::vector<std::string> plots;  // plots/*.svg paths
};

// Renders the documents from a result, its ranking and its figures (no files touched).
std::string RenderHtml(const FitSummary& result, const Ranking& ranking,
                       const std::vector<PlotFile>& plots);
std::string RenderMarkdown(const FitSummary& result, const Ranking& ranking,
                           const std::vector<PlotFile>& plots);

// An SVG document made fit to sit inside HTML: no XML prolog or namespace declarations, ids
// prefixed so that several figures on one page do not share them.
std::string InlineSvg(const std::string& svg, const std::string& id_prefix);

// Draws the figures and writes the report into out_dir (created if missing). Stale figures of
// an earlier report in out_dir/plots are removed.
bool WriteReport(const FitSummary& result, const std::string& out_dir, const ReportOptions& options,
                 ReportFiles* files, std::string* error);

// Reads result.json and writes the report beside it, without refitting: ReadFitSummary, then
// WriteReport.
bool WriteReportForResultFile(const std::string& result_json, const ReportOptions& options,
                              ReportFiles* files, std::string* error);
// The report of a run in memory, into out_dir: what WriteReportForResultFile writes from the
// run's out_dir/result.json once it is written and ranked with the default options.
bool WriteReportForRun(const FitRun& run, const std::string& out_dir, const ReportOptions& options,
                       ReportFiles* files, std::string* error);

}  // namespace rubid
