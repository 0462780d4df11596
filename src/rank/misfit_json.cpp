#include "misfit_json.h"

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace rubid::rank_internal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

struct FieldError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

const json* Get(const json& obj, const char* key) {
  if (!obj.is_object()) return nullptr;
  auto it = obj.find(key);
  return it == obj.end() || it->is_null() ? nullptr : &*it;
}

double NumberOr(const json& obj, const char* key, double fallback) {
  const json* v = Get(obj, key);
  return v && v->is_number() ? v->get<double>() : fallback;
}

// Entry b of obj[key] (an array of numbers, null for none); NaN where there is none.
double At(const json* obj, const std::string& key, std::size_t b, const std::string& where) {
  if (!obj) return kNaN;
  const json* a = Get(*obj, key.c_str());
  if (!a) return kNaN;
  if (!a->is_array()) throw FieldError(where + "." + key + ": not an array");
  if (b >= a->size() || (*a)[b].is_null()) return kNaN;
  if (!(*a)[b].is_number()) throw FieldError(where + "." + key + "[" + std::to_string(b) + "]: not a number");
  return (*a)[b].get<double>();
}

std::size_t Length(const json* obj, const std::string& key) {
  const json* a = obj ? Get(*obj, key.c_str()) : nullptr;
  return a && a->is_array() ? a->size() : 0;
}

bool IsPhase(const std::string& column) { return column.rfind("phase", 0) == 0; }

// A feature's sigma and weight from the settings, when sigma is a number (um or deg) rather
// than "auto" (then the per-bin sigma is not in the file).
struct FeatureSigma {
  std::string column;
  double sigma = 0, weight = 1;
};
std::vector<FeatureSigma> NumericSigmas(const json& doc) {
  std::vector<FeatureSigma> out;
  const json* s = Get(doc, "settings");
  const json* fs = s ? Get(*s, "features") : nullptr;
  if (!fs || !fs->is_object()) return out;
  for (auto it = fs->begin(); it != fs->end(); ++it) {
    const json* sigma = Get(it.value(), "sigma");
    if (!sigma || !sigma->is_number()) continue;
    FeatureSigma f;
    f.column = it.key() + (IsPhase(it.key()) ? "_deg" : "_um");
    f.sigma = std::max(sigma->get<double>(), NumberOr(it.value(), "floor", 0.0));
    f.weight = NumberOr(it.value(), "weight", 1.0);
    if (f.sigma > 0) out.push_back(f);
  }
  return out;
}

std::optional<double> CriticalRpm(const json& model, const json* first_sweep) {
  double m = kNaN, k = kNaN;
  if (const json* p = Get(model, "parameters")) {
    if (const json* q = Get(*p, "m")) m = q->is_number() ? q->get<double>() : NumberOr(*q, "value", kNaN);
    if (const json* q = Get(*p, "k")) k = q->is_number() ? q->get<double>() : NumberOr(*q, "value", kNaN);
  }
  if (!(m > 0 && k > 0) && first_sweep) {
    if (const json* rig = Get(*first_sweep, "rig")) {
      m = NumberOr(*rig, "m_kg", kNaN);
      k = NumberOr(*rig, "k_N_per_m", kNaN);
    }
  }
  if (!(m > 0 && k > 0)) return std::nullopt;
  return std::sqrt(k / m) * 60.0 / (2.0 * kPi);
}

// One sweep of one law: residuals from the file, else measured against the curve.
bool ReadSweep(const json& ms, const json& sweep, const json* curve, const std::vector<FeatureSigma>& sigmas,
               const std::string& where, MisfitSweepInput* out) {
  const json* measured = Get(sweep, "measured");
  const json* res = Get(ms, "residuals");
  if (res && !res->is_object()) throw FieldError(where + ".residuals: expected {COLUMN: [...]}");
  std::vector<double> scale;
  std::size_t n = Length(measured, "speed_rpm");
  if (res) {
    for (auto it = res->begin(); it != res->end(); ++it) {
      if (!it.value().is_array()) throw FieldError(where + ".residuals." + it.key() + ": not an array");
      out->features.push_back(it.key());
      n = std::max(n, it.value().size());
    }
  } else {
    for (const FeatureSigma& f : sigmas) {
      if (!Length(measured, f.column) || !Length(curve, f.column)) continue;
      out->features.push_back(f.column);
      scale.push_back(std::sqrt(f.weight) / f.sigma);
    }
  }
  if (out->features.empty()) return false;
  const double d_um = NumberOr(sweep, "clearance_m", 0.0) * 1e6;
  const double tol = std::max(3e6 * NumberOr(sweep, "noise_m", 0.0), 0.02 * d_um);
  const std::string mw = where + " measured", cw = where + " curve";
  for (std::size_t b = 0; b < n; ++b) {
    MisfitBin bin;
    bin.bin = static_cast<int>(b);
    bin.speed_rpm = At(measured, "speed_rpm", b, mw);
    if (!std::isfinite(bin.speed_rpm)) bin.speed_rpm = At(curve, "speed_rpm", b, cw);
    bin.rubbing = RubbingBin(At(measured, "mean_y_um", b, mw), At(measured, "pp_y_um", b, mw), d_um, tol) ||
                  RubbingBin(At(curve, "mean_y_um", b, cw), At(curve, "pp_y_um", b, cw), d_um, tol);
    for (std::size_t i = 0; i < out->features.size(); ++i) {
      const std::string& c = out->features[i];
      bin.measured.push_back(At(measured, c, b, mw));
      bin.model.push_back(At(curve, c, b, cw));
      if (res) {
        bin.residual.push_back(At(res, c, b, where + ".residuals"));
      } else {
        double d = bin.model.back() - bin.measured.back();
        if (IsPhase(c)) d -= 360.0 * std::round(d / 360.0);  // the short way round, as the fit
        bin.residual.push_back(d * scale[i]);
      }
    }
    out->bins.push_back(std::move(bin));
  }
  return true;
}

const json* FindByName(const json* list, const char* key, const std::string& name) {
  if (!list || !list->is_array()) return nullptr;
  for (const json& x : *list) {
    const json* v = Get(x, key);
    if (v && v->is_string() && v->get<std::string>() == name) return &x;
  }
  return nullptr;
}

bool ReadLaw(const json& doc, const json& m, const std::string& where, const std::vector<FeatureSigma>& sigmas,
             MisfitInput* in) {
  const json* law = Get(m, "law");
  if (!law || !law->is_string() || (m.contains("cost") && m["cost"].is_null())) return false;
  in->law = law->get<std::string>();
  const json* sweeps = Get(doc, "sweeps");
  const json* msweeps = Get(m, "sweeps");
  if (!msweeps || !msweeps->is_array()) return false;
  in->critical_rpm = CriticalRpm(m, sweeps && sweeps->is_array() && !sweeps->empty() ? &(*sweeps)[0] : nullptr);
  for (std::size_t j = 0; j < msweeps->size(); ++j) {
    const json& ms = (*msweeps)[j];
    const json* name = Get(ms, "name");
    if (!name || !name->is_string()) continue;
    if (ms.contains("ok") && ms["ok"] == false) return false;  // not ranked: its rms means nothing
    const std::string n = name->get<std::string>();
    const json* sweep = FindByName(sweeps, "name", n);
    if (!sweep) continue;
    MisfitSweepInput s;
    s.name = n;
    s.heldout = ms.contains("heldout") && ms["heldout"] == true;
    s.clearance_m = NumberOr(*sweep, "clearance_m", 0.0);
    const std::string w = where + " (" + in->law + ").sweeps[" + std::to_string(j) + "]";
    if (ReadSweep(ms, *sweep, FindByName(Get(m, "curves"), "sweep", n), sigmas, w, &s))
      in->sweeps.push_back(std::move(s));
  }
  return !in->sweeps.empty();
}

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

bool ReadMisfitInputs(const json& doc, const std::string& source, std::vector<MisfitInput>* inputs,
                      std::string* error) {
  inputs->clear();
  const json* models = Get(doc, "models");
  if (!models || !models->is_array()) return true;  // the ranking reports that
  const std::vector<FeatureSigma> sigmas = NumericSigmas(doc);
  try {
    for (std::size_t i = 0; i < models->size(); ++i) {
      MisfitInput in;
      if (ReadLaw(doc, (*models)[i], "models[" + std::to_string(i) + "]", sigmas, &in))
        inputs->push_back(std::move(in));
    }
  } catch (const FieldError& e) {
    if (error) *error = source + ": " + e.what();
    return false;
  }
  return true;
}

json MisfitJson(const MisfitAnalysis& a) {
  json j;
  j["law"] = a.law;
  j["rms"] = NumberOrNull(a.rms);
  j["n_residuals"] = a.n_residuals;
  j["within_noise"] = a.within_noise;
  json sweeps = json::array(), features = json::array(), worst = json::array(), causes = json::array();
  for (const MisfitSweepStats& s : a.sweeps) {
    sweeps.push_back({{"name", s.sweep}, {"heldout", s.heldout}, {"rms", NumberOrNull(s.rms)},
                      {"n_residuals", s.n_residuals}});
  }
  for (const MisfitFeatureStats& f : a.features) {
    features.push_back({{"feature", f.feature}, {"rms", NumberOrNull(f.rms)}, {"n_residuals", f.n_residuals}});
  }
  for (const MisfitWorstBin& w : a.worst) {
    worst.push_back({{"sweep", w.sweep}, {"bin", w.bin}, {"speed_rpm", NumberOrNull(w.speed_rpm)},
                     {"feature", w.feature}, {"residual", NumberOrNull(w.residual)},
                     {"measured", NumberOrNull(w.measured)}, {"model", NumberOrNull(w.model)},
                     {"rubbing", w.rubbing}});
  }
  for (const MisfitDiagnosis& d : a.causes) {
    causes.push_back({{"id", d.id}, {"cause", d.cause}, {"basis", d.basis},
                      {"suggestion", d.suggestion}, {"share", NumberOrNull(d.share)}});
  }
  j["sweeps"] = sweeps;
  j["features"] = features;
  j["worst_bins"] = worst;
  j["causes"] = causes;
  return j;
}

}  // namespace rubid::rank_internal

namespace rubid {

bool MisfitFromResultJson(const std::string& json_text, const std::string& source,
                          const MisfitOptions& options, double within_noise_rms,
                          std::vector<MisfitAnalysis>* analyses, std::string* error) {
  const rank_internal::json doc = rank_internal::json::parse(json_text, nullptr, false);
  if (doc.is_discarded()) {
    if (error) *error = source + ": not valid JSON";
    return false;
  }
  std::vector<MisfitInput> inputs;
  if (!rank_internal::ReadMisfitInputs(doc, source, &inputs, error)) return false;
  analyses->clear();
  for (const MisfitInput& in : inputs) {
    MisfitAnalysis a;
    std::string why;
    if (!AnalyseMisfit(in, options, within_noise_rms, &a, &why)) {
      if (error) *error = source + ": " + why;
      return false;
    }
    analyses->push_back(std::move(a));
  }
  return true;
}

}  // namespace rubid
