// The ranking inside result.json: read the per-law fits from "models", write "ranking", "best"
// and "verdict" back (schema: docs/result-schema.md, docs/ranking.md).
#pragma once

#include <string>
#include <vector>

#include "rubid/rank/rank.h"

namespace rubid {

// Reads the per-law fits from the "models" array of a result.json text. Errors name the source
// (file name or "result.json"), the model index and the field: missing, wrong type, bad value.
bool RankInputsFromResultJson(const std::string& json_text, const std::string& source,
                           std::vector<RankInput>* fits, std::string* error);

// Ranks the laws in the result.json text and returns it with "ranking": [{"law", "rank", "rms",
// "aic", "aicc", "bic", "heldout_rms", "akaike_weight", "delta_aic", "delta_bic", "n_parameters",
// "n_residuals", "converged"}], "ranked_by", "best" and "verdict" set (replacing earlier ones).
// Non-finite numbers (an infinite AICc, no held-out rms) are written as null.
bool AddRankingToResultJson(const std::string& json_text, const std::string& source,
                            const RankOptions& options, std::string* updated, Ranking* ranking,
                            std::string* error);

// The same on a file, rewritten atomically (temporary file in the same folder, then rename).
// ranking may be null.
bool RankResultFile(const std::string& path, const RankOptions& options, Ranking* ranking,
                    std::string* error);

}  // namespace rubid
