// The ranking of a fit's result: the per-law fits read from it (rubid/fit/result_json.h, the one
// reader of result.json), ranked, and "ranking", "best", "verdict", "ranking_excluded",
// "fit_quality" and "misfit" written back (schema: docs/result-schema.md, docs/ranking.md).
// The same ranking is had from the file and, without one, from the FitRun in memory.
#pragma once

#include <string>
#include <vector>

#include "rubid/fit/result_json.h"
#include "rubid/rank/rank.h"

namespace rubid {

// A law left out of the ranking and the misfit analysis, and why (LawSummary::Exclusion).
struct RankExclusion {
  std::string law, reason;
};

// The per-law fits of a result, in file order; the laws left out go to excluded (may be null).
void RankInputsFromResult(const FitResult& result, std::vector<RankInput>* fits,
                          std::vector<RankExclusion>* excluded);

// The options a result was ranked with ("ranked_by", the "fit_quality" thresholds) over the
// defaults. False, naming the source, on an unknown criterion.
bool RankOptionsOfResult(const FitResult& result, RankOptions* options, std::string* error);

// The misfit analyses of the laws that are not excluded and have residuals (or curves and
// numeric sigmas), in file order. Errors name the source.
bool MisfitFromResult(const FitResult& result, const MisfitOptions& options, double within_noise_rms,
                      std::vector<MisfitAnalysis>* analyses, std::string* error);

// Ranks the laws of a result, with the misfit of each ranked law in rank order (options.misfit,
// options.within_noise_rms). Laws left out are listed in excluded (may be null); when that
// leaves none, the ranking is empty and its verdict says why (not an error).
bool RankFitResult(const FitResult& result, const RankOptions& options, Ranking* ranking,
                   std::vector<RankExclusion>* excluded, std::string* error);

// The same on a run in memory: what RankResultFile gives on the run's result.json.
bool RankFitRun(const FitRun& run, const RankOptions& options, Ranking* ranking, std::string* error);

// Reads the per-law fits from a result.json text. Errors name the source (file name or
// "result.json"), the model index and the field: missing, wrong type, bad value.
bool RankInputsFromResultJson(const std::string& json_text, const std::string& source,
                              std::vector<RankInput>* fits, std::string* error);

// Ranks the laws in the result.json text and returns it with "ranking": [{"law", "rank", "rms",
// "aic", "aicc", "bic", "heldout_rms", "akaike_weight", "delta_aic", "delta_bic", "n_parameters",
// "n_residuals", "converged"}], "ranked_by", "best" and "verdict" set (replacing earlier ones).
// Non-finite numbers (an infinite AICc, no held-out rms) are written as null.
bool AddRankingToResultJson(const std::string& json_text, const std::string& source,
                            const RankOptions& options, std::string* updated, Ranking* ranking,
                            std::string* error);

// The same on a file, rewritten atomically (temporary file in the same folder, then rename):
// the file read, then RankFitResult. ranking may be null.
bool RankResultFile(const std::string& path, const RankOptions& options, Ranking* ranking,
                    std::string* error);

}  // namespace rubid
