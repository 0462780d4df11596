#include "rubid/report/fit_summary.h"

#include "rubid/rank/result_file.h"
#include "rubid/util/atomic_write.h"

namespace rubid {

bool ParseFitSummary(const std::string& json_text, const std::string& source, FitSummary* result,
                     std::string* error) {
  FitSummary r;
  RankOptions options;
  if (!ParseFitResult(json_text, source, &r, error) || !RankOptionsOfResult(r, &options, error)) return false;
  *result = std::move(r);
  return true;
}

bool ReadFitSummary(const std::string& path, FitSummary* result, std::string* error) {
  std::string text;
  return ReadWholeFile(path, &text, error) && ParseFitSummary(text, path, result, error);
}

bool FitSummaryFromRun(const FitRun& run, const std::string& source, FitSummary* result,
                       std::string* error) {
  if (!FitResultFromRun(run, result, error)) return false;
  result->source = source;
  return true;
}

bool RankFitSummary(const FitSummary& result, Ranking* ranking, std::string* error) {
  RankOptions options;
  return RankOptionsOfResult(result, &options, error) &&
         RankFitResult(result, options, ranking, nullptr, error);
}

}  // namespace rubid
