// rubid report: rank the laws in DIR/result.json and rebuild DIR/report.html and DIR/report.md
// from it, without refitting.
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "cli_common.h"
#include "commands.h"
#include "rubid/rank/result_file.h"
#include "rubid/report/report.h"

namespace rubid::cli {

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
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("result", o->result, "The fit's result.json, or its folder (the report goes beside it)")
      ->required();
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
  cmd->callback([o, rank_by, within, far]() {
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
      if (!ranking.misfit.empty()) std::cerr << MisfitSummary(ranking.misfit.front(), "rubid report: ");
    }
    std::cerr << "rubid report: " << files.plots.size() << " figures -> " << files.markdown << "\n";
    std::cout << files.html << "\n";
  });
}

}  // namespace rubid::cli
