// What the report says, independent of HTML or Markdown: sections of paragraphs, tables and
// figures. Both renderers walk the same document, so the two reports cannot disagree.
#pragma once

#include <string>
#include <vector>

#include "rubid/rank/rank.h"
#include "rubid/report/fit_summary.h"
#include "rubid/report/plots.h"

namespace rubid::report_internal {

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<bool> numeric;        // per column: right-aligned
  std::vector<bool> flagged_rows;   // per row: shown highlighted (a non-identifiable parameter)
};

struct Block {
  enum Kind { kParagraph, kStrong, kWarning, kTable, kFigure, kHeading } kind = kParagraph;
  std::string text;                // paragraph, warning or heading text
  Table table;
  const PlotFile* figure = nullptr;
  int figure_index = 0;
};

struct Section {
  std::string title;
  std::vector<Block> blocks;
};

struct Document {
  std::string title;
  std::vector<Block> preamble;     // the synthetic-data warning and the verdict
  std::vector<Section> sections;
};

// The document as a self-contained HTML page (figures inline) or as Markdown (figures as
// plots/<name>); the fit report and the study report (rubid/study/report.h) share them.
std::string RenderDocumentHtml(const Document& doc);
std::string RenderDocumentMarkdown(const Document& doc);

Document BuildDocument(const FitSummary& result, const Ranking& ranking,
                       const std::vector<PlotFile>& plots);

}  // namespace rubid::report_internal
