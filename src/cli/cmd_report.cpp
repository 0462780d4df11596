// rubid report: rank the laws in DIR/result.json and rebuild DIR/report.html and DIR/report.md
// from it, without refitting; or, for a folder of rubid study (DIR/results.h5), draw the study.
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "cli_common.h"
#include "commands.h"
#include "rubid/rank/result_file.h"
#include "rubid/report/report.h"
#include "rubid/study/report.h"

namespace rubid::cli {
namespace {

// A study's folder (results.h5 and no result.json) or its results.h5 itself.
bool IsStudyResults(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec))
    return fs::exists(fs::path(path) / "results.h5", ec) && !fs::exists(fs::path(path) / "result.json", ec);
  return fs::path(path).filename() == "results.h5";
}

void DrawStudy(const std::string& path, const std::string& out, const std::vector<std::string>& maps,
               const std::string& gnuplot) {
  namespace fs = std::filesystem;
  StudyReportOptions options;
  options.plots.gnuplot = gnuplot;
  options.map_columns = maps;
  std::error_code ec;
  std::string dir = out;
  if (dir.empty()) dir = fs::is_directory(path, ec) ? path : fs::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  StudyReportFiles files;
  std::string error;
  if (!WriteStudyReport(path, dir, options, &files, &error)) throw std::runtime_error(error);
  if (!files.coverage_markdown.empty()) std::cerr << files.coverage_markdown;
  std::cerr << "rubid report: " << files.figures.size() << " figures -> " << files.markdown << "\n";
  std::cout << files.html << "\n";
}

}  // namespace

void RegisterReport(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "report", "Rank the laws in DIR/result.json and (re)build DIR/report.html and DIR/report.md "
                "(figures in DIR/plots/) without refitting");
  struct Opts {
    std::string result;
    std::string gnuplot = "gnuplot";
    std::string rank_by = "rms";
    double within_noise_rms = RankOptions{}.within_noise_rms, far_rms = RankOptions{}.far_rms;
    bool no_rank_update = false;
    std::string out;                // a study's report folder
    std::vector<std::string> maps;  // a sweep study's map columns
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("result", o->result,
                  "The fit's result.json, or its folder (the report goes beside it); or a study's "
                  "folder (DIR/results.h5 of rubid study: maps, calibration and confusion tables)")
      ->required();
  auto* out = cmd->add_option("-o,--output", o->out, "A study's report folder (default: the study's folder)");
  auto* maps = cmd->add_option("--map", o->maps,
                               "A sweep study: a column of results.csv drawn as a colour map over the two grid "
                               "parameters (repeatable; also hysteresis_pp_x_um, max_jump_pp_x_um_up, "
                               "motion_class_up, ...; default: peak pk-pk, hysteresis, largest jump, motion class)");
  cmd->add_option("--gnuplot", o->gnuplot, "gnuplot program (draws the figures)")->capture_default_str();
  auto* rank_by = cmd->add_option("--rank-by", o->rank_by,
                                  "Ranking criterion: rms, heldout_rms, aic, aicc, bic")
                       ->capture_default_str();
  auto* within = cmd->add_option("--within-noise-rms", o->within_noise_rms,
                  "Best weighted rms up to which a law explains the data to within the noise; "
                  "above it the ranking is relative only")
      ->capture_default_str();
  auto* far = cmd->add_option("--far-rms", o->far_rms, "Best weighted rms above which the fit is far from the noise")
      ->capture_default_str();
  cmd->add_flag("--no-rank-update", o->no_rank_update,
                "Leave result.json as it is (rank in memory only)");
  auto* no_update = cmd->get_option("--no-rank-update");
  cmd->callback([o, rank_by, within, far, out, maps, no_update]() {
    if (IsStudyResults(o->result)) {
      for (const CLI::Option* fit_only : {rank_by, within, far, no_update}) {
        if (fit_only->count() > 0)
          throw std::invalid_argument(fit_only->get_name() + " applies to a fit's result.json, not to a study (" + o->result + ")");
      }
      DrawStudy(o->result, o->out, o->maps, o->gnuplot);
      return;
    }
    {
      namespace fs = std::filesystem;
      std::error_code ec;
      if (fs::is_directory(o->result, ec) && !fs::exists(fs::path(o->result) / "result.json", ec))
        throw std::runtime_error(o->result + ": neither result.json (of rubid fit) nor results.h5 (of rubid study) "
                                 "is in this folder");
    }
    if (out->count() + maps->count() > 0)
      throw std::invalid_argument(std::string(out->count() ? "--output" : "--map") + " applies to a study's folder (" +
                                  "DIR/results.h5 of rubid study); " + o->result + " is not one");
    o->result = ResultJsonPath(o->result);
    RankOptions rank;
    if (!ParseCriterion(o->rank_by, &rank.criterion)) {
      throw std::invalid_argument("--rank-by '" + o->rank_by + "': expected rms, heldout_rms, aic, aicc or bic");
    }
    rank.within_noise_rms = o->within_noise_rms;
    rank.far_rms = o->far_rms;
    if (!(rank.within_noise_rms > 0) || !(rank.far_rms >= rank.within_noise_rms)) {
      throw std::invalid_argument("--within-noise-rms must be > 0 and --far-rms at least as large (got " +
                                  FormatSignificant(rank.within_noise_rms) + " and " +
                                  FormatSignificant(rank.far_rms) + ")");
    }
    std::string error;
    Ranking ranking;
    if (!o->no_rank_update && !RankResultFile(o->result, rank, &ranking, &error)) {
      throw std::runtime_error(error);
    }
    ReportOptions options;
    options.plots.gnuplot = o->gnuplot;
    FitSummary summary;
    if (!ReadFitSummary(o->result, &summary, &error)) throw std::runtime_error(error);
    if (rank_by->count() > 0) summary.ranked_by = std::string(CriterionName(rank.criterion));  // also with --no-rank-update
    if (within->count() + far->count() > 0) {  // the thresholds decide which bins are diagnosed
      summary.within_noise_rms = rank.within_noise_rms;
      summary.far_rms = rank.far_rms;
    }
    std::filesystem::path dir = std::filesystem::path(o->result).parent_path();
    if (dir.empty()) dir = ".";
    ReportFiles files;
    if (!WriteReport(summary, dir.string(), options, &files, &error)) throw std::runtime_error(error);
    if (!o->no_rank_update) {
      std::cerr << "rubid report: " << ranking.verdict << "\n";
      if (!ranking.misfit.empty()) std::cerr << MisfitSummary(*ranking.BestMisfit(), "rubid report: ");
    }
    std::cerr << "rubid report: " << files.plots.size() << " figures -> " << files.markdown << "\n";
    std::cout << files.html << "\n";
  });
}

}  // namespace rubid::cli
