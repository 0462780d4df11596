// A study drawn (rubid report STUDY_DIR, docs/studies.md "Drawing a study"): from DIR/results.h5
// (and the study file it records, where it can still be read), an HTML page with its figures
// inline and the same as Markdown with plots/*.svg — sweep studies over two grid parameters as
// colour maps of chosen result columns; synthetic-fit studies as the calibration coverage table,
// estimate against truth per parameter and, with several laws fitted, the confusion table; fit
// studies as a table of stores by laws. Failed tasks are listed with their error.
#pragma once

#include <string>
#include <vector>

#include "rubid/report/plots.h"
#include "rubid/study/results.h"

namespace rubid {

struct StudyReportOptions {
  PlotOptions plots;
  // Sweep studies: the columns drawn as colour maps, a number column of results.csv or one of
  // StudyDerivedMapColumns(); empty: peak pk-pk, hysteresis, largest jump, motion class.
  std::vector<std::string> map_columns;
  bool IsValid(std::string* why) const;
};

// Map columns computed from a sweep's per-speed columns: "hysteresis_pp_x_um" (largest
// |up - down| pk-pk x at one speed, µm), "max_jump_pp_x_um_up"/"_down" (largest change of
// pk-pk x between neighbouring speeds, µm), "motion_class_up"/"_down" (period 1, period 2,
// period 3+ or not periodic, the worst over the leg's speeds).
const std::vector<std::string>& StudyDerivedMapColumns();

// Calibration coverage: per generating law and free parameter, over the tasks whose fit of the
// generating law ran: how many flag the parameter identifiable and, of those, how often the
// 95 % interval holds the truth (the .identifiable and .covered columns).
struct CoverageRow {
  std::string law, parameter;  // parameter: a ParameterNames() entry
  int fits = 0, identifiable = 0, covered = 0;
};
bool StudyCoverage(const StudyResults& results, std::vector<CoverageRow>* rows, std::string* error);

// Confusion: per generating law, its records, how often each fitted law ranks first, and how
// many are told apart (the confusion.* columns, rubid/rank/confusion.h).
struct ConfusionRow {
  std::string law;
  int records = 0;
  std::vector<int> first;  // per ConfusionTable::fitted
  int generating_first = 0, told_apart = 0;
  // With the generating law's fit replaced by its replay at the truth (confusion.truth_told_apart):
  // what a perfect optimizer would tell apart; and the records whose fit stopped above the truth
  // by more than ConfusionTable::above_truth_limit in -2 log L (confusion.fit_above_truth).
  int told_apart_at_truth = 0, fit_above_truth = 0;
};
struct ConfusionTable {
  std::vector<std::string> fitted;  // laws, in the order of ContactLaw
  std::vector<ConfusionRow> rows;   // generating laws in order of first appearance
  bool has_truth = false;           // the results have the at-the-truth columns
  double above_truth_limit = 3.84;  // -2 log L: chi^2(1) at 95 %, the fit's noise-level precision
};
// False (no table, no error) when the study fitted one law or its file has no confusion columns.
bool StudyConfusion(const StudyResults& results, ConfusionTable* table, std::string* error);

struct StudyReportFiles {
  std::string html, markdown;
  std::vector<std::string> figures;   // plots/*.svg
  std::vector<std::string> map_data;  // plots/map-N.csv: each map's cells as drawn (x, y, value)
  std::string coverage_markdown;      // the coverage table as printed in report.md ("" if none)
};

// Reads study_dir/results.h5 (a folder, or the file itself) and writes out_dir/report.html,
// out_dir/report.md and out_dir/plots/. Fails before writing anything on a missing or unreadable
// results.h5, a file of an unknown kind, an unknown map column, or gnuplot failing.
bool WriteStudyReport(const std::string& study_dir, const std::string& out_dir,
                      const StudyReportOptions& options, StudyReportFiles* files, std::string* error);

}  // namespace rubid
