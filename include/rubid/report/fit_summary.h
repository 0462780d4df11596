// result.json as the report and the quality gate read it: the result reader's view
// (rubid/fit/result_json.h; docs/result-schema.md), from the file or from a FitRun in memory,
// and its ranking (rubid/rank/result_file.h) with the options the file was ranked with.
// Values are SI, as in the file; the report converts to user units (user_units.h).
#pragma once

#include <string>

#include "rubid/fit/result_json.h"
#include "rubid/rank/rank.h"

namespace rubid {

using FitSummary = FitResult;

// ParseFitResult, and the file's "ranked_by" must name a criterion. Errors name the source and
// the field (e.g. "models[1] (rebound): parameters.Kc.value: not a number").
bool ParseFitSummary(const std::string& json_text, const std::string& source, FitSummary* result,
                    std::string* error);
bool ReadFitSummary(const std::string& path, FitSummary* result, std::string* error);
// The same from a run in memory; source names the result.json the run would be written to.
bool FitSummaryFromRun(const FitRun& run, const std::string& source, FitSummary* result,
                       std::string* error);

// The ranking of the fitted laws (by the file's "ranked_by", default rms, and its fit-quality
// thresholds), with the misfit analyses in rank order. Laws without a fit or with a failed
// replay are left out; when that leaves none, the ranking is empty and its verdict says why
// (not an error).
bool RankFitSummary(const FitSummary& result, Ranking* ranking, std::string* error);

}  // namespace rubid
