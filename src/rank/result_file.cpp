#include "rubid/rank/result_file.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "misfit_json.h"
#include "rubid/util/atomic_write.h"

namespace rubid {
namespace {

using json = rank_internal::json;

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json RankingRows(const Ranking& r) {
  json rows = json::array();
  for (const RankEntry& e : r.entries) {
    rows.push_back({{"law", e.law},
                    {"rank", e.rank},
                    {"rms", NumberOrNull(e.rms)},
                    {"heldout_rms", e.heldout_rms ? NumberOrNull(*e.heldout_rms) : json(nullptr)},
                    {"aic", NumberOrNull(e.aic)},
                    {"aicc", NumberOrNull(e.aicc)},
                    {"bic", NumberOrNull(e.bic)},
                    {"delta_aic", NumberOrNull(e.delta_aic)},
                    {"delta_bic", NumberOrNull(e.delta_bic)},
                    {"akaike_weight", NumberOrNull(e.akaike_weight)},
                    {"n_parameters", e.n_parameters},
                    {"n_residuals", e.n_residuals},
                    {"converged", e.converged}});
  }
  return rows;
}

// The sections the ranking adds to result.json, in the order they are written.
std::vector<std::pair<std::string, std::string>> RankingSections(
    const Ranking& r, const std::vector<RankExclusion>& excluded, const RankOptions& options) {
  json ex = json::array();
  for (const RankExclusion& e : excluded) ex.push_back({{"law", e.law}, {"reason", e.reason}});
  // "fit_quality": how well the best law explains the data; "misfit": where each ranked law's
  // misfit sits, in rank order (docs/ranking.md).
  const json quality = r.entries.empty()
      ? json(nullptr)
      : json{{"best_rms", NumberOrNull(r.entries[0].rms)},
             {"level", std::string(FitQualityName(r.quality))},
             {"relative_only", r.RelativeOnly()},
             {"within_noise_rms", options.within_noise_rms},
             {"far_rms", options.far_rms}};
  json misfit = json::array();
  for (const MisfitAnalysis& a : r.misfit) misfit.push_back(rank_internal::MisfitJson(a));
  // "nested_test": the likelihood-ratio test of a nested first pair, which names "best"
  // (docs/ranking.md, "Nested laws"); null when the first two are not nested.
  json nested(nullptr);
  if (r.nested) {
    const NestedTest& t = *r.nested;
    nested = {{"narrower", t.narrower},
              {"wider", t.wider},
              {"parameter", t.parameter},
              {"extra_parameters", t.degrees},
              {"likelihood_ratio", NumberOrNull(t.likelihood_ratio)},
              {"limit", t.limit},
              {"wider_needed", t.wider_needed},
              {"preferred", t.Preferred()}};
  }
  return {{"ranking", RankingRows(r).dump()},
          {"ranked_by", json(std::string(CriterionName(r.criterion))).dump()},
          {"best", (r.best.empty() ? json(nullptr) : json(r.best)).dump()},
          {"verdict", json(r.verdict).dump()},
          {"nested_test", nested.dump()},
          {"ranking_excluded", ex.dump()},
          {"fit_quality", quality.dump()},
          {"misfit", misfit.dump()}};
}

}  // namespace

void RankInputsFromResult(const FitResult& result, std::vector<RankInput>* fits,
                          std::vector<RankExclusion>* excluded) {
  fits->clear();
  for (const LawSummary& l : result.laws) {
    if (const std::string why = l.Exclusion(); !why.empty()) {
      if (excluded) excluded->push_back({l.law, why});
      continue;
    }
    fits->push_back({l.law, l.cost, l.n_residuals, l.n_parameters, l.rms, l.heldout_rms, l.converged,
                     l.model_error_penalty});
  }
}

bool RankOptionsOfResult(const FitResult& result, RankOptions* options, std::string* error) {
  RankOptions o;
  if (!ParseCriterion(result.ranked_by, &o.criterion)) {
    if (error) *error = result.source + ": ranked_by: '" + result.ranked_by +
                        "' is not one of rms, heldout_rms, aic, aicc, bic";
    return false;
  }
  o.within_noise_rms = result.within_noise_rms.value_or(o.within_noise_rms);
  o.far_rms = result.far_rms.value_or(o.far_rms);
  *options = o;
  return true;
}

bool MisfitFromResult(const FitResult& result, const MisfitOptions& options, double within_noise_rms,
                      std::vector<MisfitAnalysis>* analyses, std::string* error) {
  analyses->clear();
  for (const MisfitInput& in : rank_internal::MisfitInputs(result)) {
    MisfitAnalysis a;
    std::string why;
    if (!AnalyseMisfit(in, options, within_noise_rms, &a, &why)) {
      if (error) *error = result.source + ": " + why;
      return false;
    }
    analyses->push_back(std::move(a));
  }
  return true;
}

bool RankFitResult(const FitResult& result, const RankOptions& options, Ranking* ranking,
                   std::vector<RankExclusion>* excluded, std::string* error) {
  std::vector<RankInput> fits;
  std::vector<RankExclusion> left_out;
  RankInputsFromResult(result, &fits, &left_out);
  Ranking r;
  std::string why;
  if (fits.empty() && !left_out.empty()) {
    // Nothing to rank, but the result is still worth a report that says why.
    r.criterion = options.criterion;
    r.verdict = "no law could be ranked:";
    for (const RankExclusion& e : left_out) r.verdict += " " + e.law + " (" + e.reason + ")";
  } else if (!RankLaws(fits, options, &r, &why)) {
    if (error) *error = result.source + ": cannot rank: " + why;
    return false;
  }
  std::vector<MisfitAnalysis> analyses;
  if (!MisfitFromResult(result, options.misfit, options.within_noise_rms, &analyses, error)) return false;
  for (const RankEntry& e : r.entries)
    for (MisfitAnalysis& a : analyses)
      if (a.law == e.law) r.misfit.push_back(std::move(a));
  *ranking = std::move(r);
  if (excluded) *excluded = std::move(left_out);
  return true;
}

bool RankFitRun(const FitRun& run, const RankOptions& options, Ranking* ranking, std::string* error) {
  FitResult result;
  return FitResultFromRun(run, &result, error) && RankFitResult(result, options, ranking, nullptr, error);
}

bool RankInputsFromResultJson(const std::string& json_text, const std::string& source,
                              std::vector<RankInput>* fits, std::string* error) {
  FitResult result;
  if (!ParseFitResult(json_text, source, &result, error)) return false;
  RankInputsFromResult(result, fits, nullptr);
  return true;
}

bool AddRankingToResultJson(const std::string& json_text, const std::string& source,
                            const RankOptions& options, std::string* updated, Ranking* ranking,
                            std::string* error) {
  FitResult result;
  Ranking r;
  std::vector<RankExclusion> excluded;
  if (!ParseFitResult(json_text, source, &result, error) ||
      !RankFitResult(result, options, &r, &excluded, error) ||
      !SetResultSections(json_text, source, RankingSections(r, excluded, options), updated, error)) {
    return false;
  }
  if (ranking) *ranking = std::move(r);
  return true;
}

bool RankResultFile(const std::string& path, const RankOptions& options, Ranking* ranking,
                    std::string* error) {
  std::string text, updated;
  if (!ReadWholeFile(path, &text, error)) return false;
  if (!AddRankingToResultJson(text, path, options, &updated, ranking, error)) return false;
  if (updated == text) return true;  // already ranked: leave the file (and its mtime) alone
  return WriteFileAtomic(path, updated, error);
}

}  // namespace rubid
