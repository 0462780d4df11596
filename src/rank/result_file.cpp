#include "rubid/rank/result_file.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "misfit_json.h"
#include "rubid/util/atomic_write.h"

namespace rubid {
namespace {

// ordered_json keeps the fit's key order when the file is rewritten.
using json = nlohmann::ordered_json;

// A model whose every start failed has a null cost: it is left out of the ranking, and listed.
bool HasNoFit(const json& m) { return m.contains("cost") && m["cost"].is_null(); }

// A law whose replay failed on a sweep at its best parameters has no valid rms there: it is left
// out too, naming the sweep. Returns "" when every sweep replayed.
std::string FailedSweep(const json& m) {
  if (!m.contains("sweeps") || !m["sweeps"].is_array()) return "";
  for (const json& s : m["sweeps"]) {
    if (s.is_object() && s.contains("ok") && s["ok"] == false) {
      return s.contains("name") && s["name"].is_string() ? s["name"].get<std::string>() : "?";
    }
  }
  return "";
}

bool ReadModels(const json& doc, const std::string& source, std::vector<RankInput>* fits,
                std::vector<std::pair<std::string, std::string>>* excluded, std::string* error) {
  auto fail = [&](const std::string& where, const std::string& msg) {
    if (error) *error = source + ": " + where + ": " + msg;
    return false;
  };
  if (!doc.is_object()) return fail("top level", "expected a JSON object");
  if (!doc.contains("models")) return fail("top level", "no \"models\" array");
  const json& models = doc["models"];
  if (!models.is_array()) return fail("\"models\"", "expected an array");
  fits->clear();
  for (std::size_t i = 0; i < models.size(); ++i) {
    const json& m = models[i];
    std::string where = "models[" + std::to_string(i) + "]";
    if (!m.is_object()) return fail(where, "expected an object");
    if (!m.contains("law") || !m["law"].is_string()) return fail(where, "\"law\" missing or not a string");
    RankInput f;
    f.law = m["law"].get<std::string>();
    where += " (" + f.law + ")";
    if (HasNoFit(m)) {
      std::string why = "no successful start (cost is null)";
      if (m.contains("message") && m["message"].is_string() && !m["message"].get<std::string>().empty())
        why += ": " + m["message"].get<std::string>();
      if (excluded) excluded->push_back({f.law, why});
      continue;
    }
    if (const std::string bad = FailedSweep(m); !bad.empty()) {
      if (excluded) excluded->push_back({f.law, "the replay at the best parameters failed on sweep " + bad});
      continue;
    }
    auto number = [&](const char* key, double* out) {
      if (!m.contains(key)) return fail(where, std::string("\"") + key + "\" missing");
      if (!m[key].is_number()) return fail(where, std::string("\"") + key + "\" is not a number");
      *out = m[key].get<double>();
      return true;
    };
    auto integer = [&](const char* key, int* out) {
      if (!m.contains(key)) return fail(where, std::string("\"") + key + "\" missing");
      if (!m[key].is_number_integer()) return fail(where, std::string("\"") + key + "\" is not an integer");
      *out = m[key].get<int>();
      return true;
    };
    if (!number("cost", &f.cost) || !integer("n_residuals", &f.n_residuals) ||
        !integer("n_parameters", &f.n_parameters)) {
      return false;
    }
    if (m.contains("rms") && !m["rms"].is_null()) {
      if (!number("rms", &f.rms)) return false;
    } else if (f.n_residuals > 0 && f.cost >= 0) {
      f.rms = std::sqrt(2.0 * f.cost / f.n_residuals);
    }
    if (m.contains("heldout_rms") && !m["heldout_rms"].is_null()) {
      double h;
      if (!number("heldout_rms", &h)) return false;
      f.heldout_rms = h;
    }
    if (m.contains("model_error_penalty") && !m["model_error_penalty"].is_null()) {
      if (!number("model_error_penalty", &f.model_error_penalty)) return false;
    }
    if (m.contains("converged")) {
      if (!m["converged"].is_boolean()) return fail(where, "\"converged\" is not true/false");
      f.converged = m["converged"].get<bool>();
    }
    fits->push_back(f);
  }
  return true;
}

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// "fit_quality" (how well the best law explains the data) and "misfit" (where each ranked law's
// misfit sits, in rank order; docs/ranking.md).
bool AddMisfit(const RankOptions& options, Ranking* ranking, const std::string& source, json* doc,
               std::string* error) {
  Ranking& r = *ranking;
  r.misfit.clear();
  std::vector<MisfitInput> inputs;
  if (!rank_internal::ReadMisfitInputs(*doc, source, &inputs, error)) return false;
  json rows = json::array();
  for (const RankEntry& e : r.entries) {
    for (const MisfitInput& in : inputs) {
      if (in.law != e.law) continue;
      MisfitAnalysis a;
      std::string why;
      if (!AnalyseMisfit(in, options.misfit, options.within_noise_rms, &a, &why)) {
        if (error) *error = source + ": " + why;
        return false;
      }
      rows.push_back(rank_internal::MisfitJson(a));
      r.misfit.push_back(std::move(a));
    }
  }
  (*doc)["fit_quality"] = r.entries.empty()
      ? json(nullptr)
      : json{{"best_rms", NumberOrNull(r.entries[0].rms)},
             {"level", std::string(FitQualityName(r.quality))},
             {"relative_only", r.RelativeOnly()},
             {"within_noise_rms", options.within_noise_rms},
             {"far_rms", options.far_rms}};
  (*doc)["misfit"] = rows;
  return true;
}

}  // namespace

bool RankInputsFromResultJson(const std::string& json_text, const std::string& source,
                           std::vector<RankInput>* fits, std::string* error) {
  json doc = json::parse(json_text, nullptr, false);
  if (doc.is_discarded()) {
    if (error) *error = source + ": not valid JSON";
    return false;
  }
  return ReadModels(doc, source, fits, nullptr, error);
}

bool AddRankingToResultJson(const std::string& json_text, const std::string& source,
                            const RankOptions& options, std::string* updated, Ranking* ranking,
                            std::string* error) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    if (error) *error = source + ": not valid JSON: " + e.what();
    return false;
  }
  std::vector<RankInput> fits;
  std::vector<std::pair<std::string, std::string>> excluded;
  if (!ReadModels(doc, source, &fits, &excluded, error)) return false;
  Ranking r;
  std::string why;
  if (fits.empty() && !excluded.empty()) {
    // Nothing to rank, but the result is still worth a report that says why.
    r.criterion = options.criterion;
    r.verdict = "no law could be ranked:";
    for (const auto& [law, reason] : excluded) r.verdict += " " + law + " (" + reason + ")";
  } else if (!RankLaws(fits, options, &r, &why)) {
    if (error) *error = source + ": cannot rank: " + why;
    return false;
  }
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
  doc["ranking"] = rows;
  doc["ranked_by"] = std::string(CriterionName(r.criterion));
  doc["best"] = r.best.empty() ? json(nullptr) : json(r.best);
  doc["verdict"] = r.verdict;
  json ex = json::array();
  for (const auto& [law, reason] : excluded) ex.push_back({{"law", law}, {"reason", reason}});
  doc["ranking_excluded"] = ex;
  if (!AddMisfit(options, &r, source, &doc, error)) return false;
  *updated = doc.dump(2) + "\n";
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
