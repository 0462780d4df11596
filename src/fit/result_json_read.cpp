// The reader of result.json (docs/result-schema.md, "Reading result.json").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "result_json_internal.h"
#include "rubid/fit/result_json.h"
#include "rubid/util/atomic_write.h"

namespace rubid {
namespace {

using json = result_internal::json;

// Thrown with the field path; caught once in ReadResultDocument, which adds the source.
struct FieldError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw FieldError(where + ": " + what);
}

const json* Get(const json& obj, const char* key) {
  auto it = obj.find(key);
  return it == obj.end() || it->is_null() ? nullptr : &*it;
}

double Number(const json& obj, const char* key, const std::string& where) {
  const json* v = Get(obj, key);
  if (!v) Fail(where, std::string("\"") + key + "\" missing");
  if (!v->is_number()) Fail(where + "." + key, "not a number");
  return v->get<double>();
}

std::optional<double> OptNumber(const json& obj, const char* key, const std::string& where) {
  if (!Get(obj, key)) return std::nullopt;
  return Number(obj, key, where);
}

int Integer(const json& obj, const char* key, const std::string& where, std::optional<int> fallback) {
  const json* v = Get(obj, key);
  if (!v && !fallback) Fail(where, std::string("\"") + key + "\" missing");
  if (!v) return *fallback;
  if (!v->is_number_integer()) Fail(where + "." + key, "not an integer");
  return v->get<int>();
}

std::string String(const json& obj, const char* key, const std::string& where,
                   const std::string& fallback, bool required = false) {
  const json* v = Get(obj, key);
  if (!v) {
    if (required) Fail(where, std::string("\"") + key + "\" missing");
    return fallback;
  }
  if (!v->is_string()) Fail(where + "." + key, "not a string");
  return v->get<std::string>();
}

bool Bool(const json& obj, const char* key, const std::string& where, bool fallback) {
  const json* v = Get(obj, key);
  if (!v) return fallback;
  if (!v->is_boolean()) Fail(where + "." + key, "not true/false");
  return v->get<bool>();
}

// null entries (a speed bin the simulation could not produce) become NaN: gnuplot skips them.
std::vector<double> Numbers(const json& obj, const char* key, const std::string& where) {
  std::vector<double> out;
  const json* v = Get(obj, key);
  if (!v) return out;
  if (!v->is_array()) Fail(where + "." + key, "not an array");
  for (std::size_t i = 0; i < v->size(); ++i) {
    const json& x = (*v)[i];
    if (x.is_null()) {
      out.push_back(std::nan(""));
    } else if (x.is_number()) {
      out.push_back(x.get<double>());
    } else {
      Fail(where + "." + key + "[" + std::to_string(i) + "]", "not a number");
    }
  }
  return out;
}

// Every array of an object, by key, in file order (the other values are not columns).
NamedColumns Columns(const json& obj, const std::string& where) {
  NamedColumns out;
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (it.value().is_array()) out.push_back({it.key(), Numbers(obj, it.key().c_str(), where)});
  }
  return out;
}

SpeedCurve ReadCurve(const json& c, const std::string& where, const std::string& sweep) {
  if (!c.is_object()) Fail(where, "expected an object");
  SpeedCurve curve;
  curve.columns = Columns(c, where);
  curve.sweep = String(c, "sweep", where, sweep);
  curve.speed_rpm = Numbers(c, "speed_rpm", where);
  curve.pp_x_um = Numbers(c, "pp_x_um", where);
  curve.pp_y_um = Numbers(c, "pp_y_um", where);
  const std::size_t n = curve.speed_rpm.size();
  if (curve.pp_x_um.size() != n || curve.pp_y_um.size() != n) {
    Fail(where, "speed_rpm, pp_x_um and pp_y_um differ in length (" + std::to_string(n) + ", " +
                    std::to_string(curve.pp_x_um.size()) + ", " +
                    std::to_string(curve.pp_y_um.size()) + ")");
  }
  return curve;
}

OrbitSamples ReadOrbit(const json& o, const std::string& where, const std::string& sweep) {
  if (!o.is_object()) Fail(where, "expected an object");
  OrbitSamples orbit;
  orbit.sweep = String(o, "sweep", where, sweep, sweep.empty());
  orbit.bin = Integer(o, "bin", where, -1);
  orbit.revolutions = Integer(o, "revolutions", where, 0);
  orbit.speed_rpm = Number(o, "speed_rpm", where);
  orbit.x_um = Numbers(o, "x_um", where);
  orbit.y_um = Numbers(o, "y_um", where);
  if (orbit.x_um.size() != orbit.y_um.size() || orbit.x_um.empty()) {
    Fail(where, "x_um and y_um must be non-empty and of equal length");
  }
  if (orbit.revolutions < 0 || (orbit.revolutions > 0 && orbit.x_um.size() % orbit.revolutions != 0)) {
    orbit.revolutions = 0;  // not whole revolutions: no keyphasor marks rather than wrong ones
  }
  return orbit;
}

const json* Array(const json& obj, const char* key, const std::string& where) {
  const json* v = Get(obj, key);
  if (v && !v->is_array()) Fail(where + "." + key, "not an array");
  return v;
}

// Older files have no bin_selection: nothing flagged, nothing left out.
void ReadBinSelection(const json& s, const std::string& where, SweepSummary* sw) {
  const json* sel = Get(s, "bin_selection");
  if (!sel) return;
  const std::string w = where + ".bin_selection";
  for (const char* list : {"flagged", "left_out"}) {
    const json* a = Array(*sel, list, w);
    if (!a) continue;
    for (std::size_t i = 0; i < a->size(); ++i) {
      const std::string wi = w + "." + list + "[" + std::to_string(i) + "]";
      SweepSummary::BinNote n;
      n.speed_rpm = Number((*a)[i], "speed_rpm", wi);
      n.reason = String((*a)[i], "reason", wi, "");
      n.action = String((*a)[i], "action", wi, "left out");
      (std::string(list) == "flagged" ? sw->flagged_bins : sw->left_out_bins).push_back(n);
    }
  }
}

SweepSummary ReadSweep(const json& s, const std::string& where) {
  if (!s.is_object()) Fail(where, "expected an object");
  SweepSummary sw;
  sw.name = String(s, "name", where, "", true);
  sw.file = String(s, "file", where, "");
  sw.direction = String(s, "direction", where, "up");
  sw.synthetic = Bool(s, "synthetic", where, false);
  sw.heldout = Bool(s, "heldout", where, false);
  sw.clearance_m = Number(s, "clearance_m", where);
  sw.noise_m = OptNumber(s, "noise_m", where);
  if (const json* rig = Get(s, "rig")) {
    if (!rig->is_object()) Fail(where + ".rig", "expected an object");
    sw.rig_m_kg = OptNumber(*rig, "m_kg", where + ".rig");
    sw.rig_k_N_per_m = OptNumber(*rig, "k_N_per_m", where + ".rig");
  }
  if (const json* m = Get(s, "measured")) sw.measured = ReadCurve(*m, where + ".measured", sw.name);
  sw.measured.sweep = sw.name;
  const auto& speeds = sw.measured.speed_rpm;
  sw.n_bins = Integer(s, "n_bins", where, static_cast<int>(speeds.size()));
  double lo = speeds.empty() ? 0.0 : speeds.front(), hi = lo;
  for (double v : speeds) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  sw.speed_min_rpm = OptNumber(s, "speed_min_rpm", where).value_or(lo);
  sw.speed_max_rpm = OptNumber(s, "speed_max_rpm", where).value_or(hi);
  if (const json* orbits = Array(s, "orbits", where)) {
    for (std::size_t i = 0; i < orbits->size(); ++i) {
      sw.orbits.push_back(ReadOrbit((*orbits)[i], where + ".orbits[" + std::to_string(i) + "]", sw.name));
    }
  }
  ReadBinSelection(s, where, &sw);
  return sw;
}

ReportedParameter ReadParameter(const std::string& name, const json& p, const std::string& where) {
  ReportedParameter e;
  e.name = name;
  if (p.is_number()) {  // a bare value: a fixed parameter written compactly
    e.value = p.get<double>();
    e.free = false;
    return e;
  }
  if (!p.is_object()) Fail(where, "expected an object or a number");
  e.value = Number(p, "value", where);
  e.std_error = OptNumber(p, "stderr", where);
  if (const json* ci = Get(p, "ci95")) {
    if (!ci->is_array() || ci->size() != 2 || !(*ci)[0].is_number() || !(*ci)[1].is_number()) {
      Fail(where + ".ci95", "expected [lo, hi]");
    }
    e.ci95 = std::make_pair((*ci)[0].get<double>(), (*ci)[1].get<double>());
  }
  e.ci95_clipped = Bool(p, "ci95_clipped", where, false);
  e.unit = String(p, "unit", where, "");
  e.free = Bool(p, "free", where, !Bool(p, "fixed", where, false));
  e.identifiable = Bool(p, "identifiable", where, true);
  e.reason = String(p, "reason", where, "");
  if (const json* pr = Get(p, "profile")) {
    if (!pr->is_object()) Fail(where + ".profile", "expected an object");
    const std::string w = where + ".profile";
    ReportedParameter::Profile q;
    q.ok = Bool(*pr, "ok", w, false);
    if (const json* ci = Get(*pr, "ci95")) {
      if (!ci->is_array() || ci->size() != 2) Fail(w + ".ci95", "expected [lo, hi] (null: open)");
      for (int i = 0; i < 2; ++i) {
        const json& v = (*ci)[i];
        if (v.is_null()) continue;
        if (!v.is_number()) Fail(w + ".ci95", "expected numbers or null");
        (i == 0 ? q.lower : q.upper) = v.get<double>();
      }
    }
    q.threshold = OptNumber(*pr, "threshold", w).value_or(3.84);
    if (const json* pts = Array(*pr, "points", w)) q.points = static_cast<int>(pts->size());
    q.message = String(*pr, "message", w, "");
    if (Bool(*pr, "lower_cost_found", w, false)) q.best_value = OptNumber(*pr, "best_value", w);
    e.profile = q;
  }
  return e;
}

StartsSummary ReadStarts(const json& m, const std::string& where) {
  StartsSummary s;
  const json* starts = Array(m, "starts", where);
  if (!starts) return s;
  s.total = static_cast<int>(starts->size());
  for (const json& st : *starts) {
    if (!st.is_object()) continue;
    // The status string, else the converged and failed flags (files with only those).
    const std::string status = st.contains("status") && st["status"].is_string()
                                   ? st["status"].get<std::string>() : "";
    const bool failed = status == "failed" || (st.contains("failed") && st["failed"] == true);
    const bool converged = status == "converged" ||
                           (status.empty() && st.contains("converged") && st["converged"] == true);
    if (failed) ++s.failed;
    else if (converged) ++s.converged;
  }
  return s;
}

// One law's fit of one sweep (models[].sweeps[]).
SweepMisfit ReadSweepMisfit(const json& sj, const std::string& w) {
  if (!sj.is_object()) Fail(w, "expected an object");
  SweepMisfit sm;
  sm.sweep = String(sj, "name", w, "", true);
  sm.heldout = Bool(sj, "heldout", w, false);
  sm.ok = Bool(sj, "ok", w, true);
  sm.message = String(sj, "message", w, "");
  sm.rms = OptNumber(sj, "rms", w);
  if (const json* fr = Get(sj, "feature_rms")) {
    if (!fr->is_object()) Fail(w + ".feature_rms", "expected {COLUMN: value}");
    for (auto it = fr->begin(); it != fr->end(); ++it) {
      if (!it.value().is_number()) continue;  // null: the feature could not be computed
      sm.feature_rms.push_back({it.key(), it.value().get<double>()});
    }
  }
  if (const json* res = Get(sj, "residuals")) {
    if (!res->is_object()) Fail(w + ".residuals", "expected {COLUMN: [...]}");
    for (auto it = res->begin(); it != res->end(); ++it) {
      if (!it.value().is_array()) Fail(w + ".residuals." + it.key(), "not an array");
    }
    sm.residuals = Columns(*res, w + ".residuals");
  }
  return sm;
}

LawSummary ReadLaw(const json& m, const std::string& where0) {
  if (!m.is_object()) Fail(where0, "expected an object");
  LawSummary law;
  law.law = String(m, "law", where0, "", true);
  const std::string where = where0 + " (" + law.law + ")";
  // A null cost is the writer's mark of a law whose every start failed.
  law.fitted = Bool(m, "fitted", where, true) && !(m.contains("cost") && m["cost"].is_null());
  law.message = String(m, "message", where, "");
  if (law.fitted) {
    law.cost = Number(m, "cost", where);
    law.n_residuals = Integer(m, "n_residuals", where, std::nullopt);
    law.n_parameters = Integer(m, "n_parameters", where, std::nullopt);
    law.rms = OptNumber(m, "rms", where)
                  .value_or(law.n_residuals > 0 && law.cost >= 0 ? std::sqrt(2 * law.cost / law.n_residuals) : 0.0);
  } else {
    law.n_parameters = Integer(m, "n_parameters", where, 0);
  }
  law.heldout_rms = OptNumber(m, "heldout_rms", where);
  law.model_error_penalty = OptNumber(m, "model_error_penalty", where).value_or(0.0);
  law.converged = Bool(m, "converged", where, law.fitted);
  if (const json* ps = Get(m, "parameters")) {
    if (!ps->is_object()) Fail(where + ".parameters", "expected an object {NAME: {...}}");
    for (auto it = ps->begin(); it != ps->end(); ++it) {
      law.parameters.push_back(ReadParameter(it.key(), it.value(), where + ".parameters." + it.key()));
    }
  }
  law.starts = ReadStarts(m, where);
  if (const json* sweeps = Array(m, "sweeps", where)) {
    for (std::size_t i = 0; i < sweeps->size(); ++i) {
      const std::string w = where + ".sweeps[" + std::to_string(i) + "]";
      law.sweep_misfits.push_back(ReadSweepMisfit((*sweeps)[i], w));
    }
  }
  if (const json* curves = Array(m, "curves", where)) {
    for (std::size_t i = 0; i < curves->size(); ++i) {
      const std::string w = where + ".curves[" + std::to_string(i) + "]";
      const json& c = (*curves)[i];
      if (!c.is_object() || !Get(c, "sweep")) Fail(w, "\"sweep\" missing");
      law.curves.push_back(ReadCurve(c, w, ""));
    }
  }
  if (const json* orbits = Array(m, "orbits", where)) {
    for (std::size_t i = 0; i < orbits->size(); ++i) {
      law.orbits.push_back(ReadOrbit((*orbits)[i], where + ".orbits[" + std::to_string(i) + "]", ""));
    }
  }
  law.singular_values = Numbers(m, "singular_values", where);
  if (const json* corr = Get(m, "correlation")) {
    const std::string w = where + ".correlation";
    if (!corr->is_object()) Fail(w, "expected {\"names\": [...], \"matrix\": [[...]]}");
    const json* names = Array(*corr, "names", w);
    const json* matrix = Array(*corr, "matrix", w);
    if (!names || !matrix) Fail(w, "\"names\" and \"matrix\" are both needed");
    for (const json& n : *names) {
      if (!n.is_string()) Fail(w + ".names", "not a list of strings");
      law.correlation_names.push_back(n.get<std::string>());
    }
    for (std::size_t i = 0; i < matrix->size(); ++i) {
      json row = json{{"r", (*matrix)[i]}};
      law.correlation.push_back(Numbers(row, "r", w + ".matrix[" + std::to_string(i) + "]"));
      if (law.correlation.back().size() != law.correlation_names.size()) {
        Fail(w + ".matrix[" + std::to_string(i) + "]", "row length differs from the names");
      }
    }
    if (law.correlation.size() != law.correlation_names.size()) Fail(w, "matrix is not square");
  }
  return law;
}

// Settings as a reader wants them: floats to 6 significant digits (5e-06, not 4.9999999999999996e-06).
std::string ScalarText(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
    return buf;
  }
  return v.dump();
}

void Flatten(const json& v, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>* out) {
  // A nested object of scalars (one parameter's value, bounds, scale) is one row.
  const auto scalar = [](const json& x) {
    return x.is_primitive() ||
           (x.is_array() && std::all_of(x.begin(), x.end(), [](const json& y) { return y.is_primitive(); }));
  };
  if (v.is_object() && !prefix.empty() && !v.empty() &&
      std::all_of(v.begin(), v.end(), scalar)) {
    std::string row;
    for (auto it = v.begin(); it != v.end(); ++it) {
      std::string text;
      if (it.value().is_array()) {
        for (const json& y : it.value()) text += (text.empty() ? "" : ", ") + ScalarText(y);
        text = "[" + text + "]";
      } else {
        text = ScalarText(it.value());
      }
      row += (row.empty() ? "" : "; ") + it.key() + " = " + text;
    }
    out->push_back({prefix, row});
    return;
  }
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it) {
      Flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
    }
    return;
  }
  // Arrays of scalars are one line ("piecewise, rebound"); anything else as compact JSON.
  if (v.is_array() && std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_primitive(); })) {
    std::string s;
    for (const json& x : v) s += (s.empty() ? "" : ", ") + ScalarText(x);
    out->push_back({prefix, s.empty() ? "(none)" : s});
    return;
  }
  out->push_back({prefix, ScalarText(v)});
}

// settings.features: {NAME: {"sigma": number or "auto", "floor", "weight"}}; other shapes are
// left to the flattened settings.
std::vector<FeatureSettingSummary> ReadFeatureSettings(const json& settings) {
  std::vector<FeatureSettingSummary> out;
  const json* fs = Get(settings, "features");
  if (!fs || !fs->is_object()) return out;
  for (auto it = fs->begin(); it != fs->end(); ++it) {
    if (!it.value().is_object()) continue;
    const std::string w = "settings.features." + it.key();
    FeatureSettingSummary f;
    f.name = it.key();
    if (const json* sigma = Get(it.value(), "sigma"); sigma && sigma->is_number()) f.sigma = sigma->get<double>();
    f.floor = OptNumber(it.value(), "floor", w).value_or(0.0);
    f.weight = OptNumber(it.value(), "weight", w).value_or(1.0);
    out.push_back(f);
  }
  return out;
}

}  // namespace

const ReportedParameter* LawSummary::Find(const std::string& name) const {
  for (const auto& p : parameters)
    if (p.name == name) return &p;
  return nullptr;
}

std::string LawSummary::FailedSweep() const {
  for (const auto& m : sweep_misfits)
    if (!m.ok) return m.sweep;
  return "";
}

const SpeedCurve* LawSummary::CurveFor(const std::string& sweep) const {
  for (const auto& c : curves)
    if (c.sweep == sweep) return &c;
  return nullptr;
}

const LawSummary* FitResult::Find(const std::string& law) const {
  for (const auto& l : laws)
    if (l.law == law) return &l;
  return nullptr;
}

bool FitResult::AnySynthetic() const {
  for (const auto& s : sweeps)
    if (s.synthetic) return true;
  return false;
}

std::string LawSummary::Exclusion() const {
  if (!fitted) return "no successful start (cost is null)" + (message.empty() ? "" : ": " + message);
  if (const std::string bad = FailedSweep(); !bad.empty())
    return "the replay at the best parameters failed on sweep " + bad;
  return "";
}

const SweepSummary* FitResult::FindSweep(const std::string& name) const {
  for (const auto& s : sweeps)
    if (s.name == name) return &s;
  return nullptr;
}

const std::vector<double>* FindColumn(const NamedColumns& columns, const std::string& name) {
  for (const auto& [n, values] : columns)
    if (n == name) return &values;
  return nullptr;
}

namespace result_internal {

bool ReadResultDocument(const json& doc, const std::string& source, FitResult* result,
                        std::string* error) {
  try {
    if (!doc.is_object()) Fail("top level", "expected a JSON object");
    FitResult r;
    r.source = source;
    r.rubid_version = String(doc, "rubid_version", "top level", "unknown");
    if (const json* s = Get(doc, "settings")) {
      Flatten(*s, "", &r.settings);
      r.features = ReadFeatureSettings(*s);
    } else if (const json* c = Get(doc, "config")) {
      Flatten(*c, "", &r.settings);
    }
    if (const json* sweeps = Array(doc, "sweeps", "top level")) {
      for (std::size_t i = 0; i < sweeps->size(); ++i) {
        r.sweeps.push_back(ReadSweep((*sweeps)[i], "sweeps[" + std::to_string(i) + "]"));
      }
    }
    const json* models = Array(doc, "models", "top level");
    if (!models) Fail("top level", "no \"models\" array");
    for (std::size_t i = 0; i < models->size(); ++i) {
      r.laws.push_back(ReadLaw((*models)[i], "models[" + std::to_string(i) + "]"));
    }
    r.ranked_by = String(doc, "ranked_by", "top level", "rms");
    if (const json* q = Get(doc, "fit_quality")) {
      if (!q->is_object()) Fail("fit_quality", "expected an object");
      r.within_noise_rms = OptNumber(*q, "within_noise_rms", "fit_quality");
      r.far_rms = OptNumber(*q, "far_rms", "fit_quality");
    }
    *result = std::move(r);
  } catch (const FieldError& e) {
    if (error) *error = source + ": " + e.what();
    return false;
  } catch (const json::exception& e) {
    if (error) *error = source + ": " + e.what();
    return false;
  }
  return true;
}

bool ParseDocument(const std::string& json_text, const std::string& source, json* doc,
                   std::string* error) {
  try {
    *doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    if (error) *error = source + ": not valid JSON: " + e.what();
    return false;
  }
  return true;
}

}  // namespace result_internal

bool ParseFitResult(const std::string& json_text, const std::string& source, FitResult* result,
                    std::string* error) {
  json doc;
  return result_internal::ParseDocument(json_text, source, &doc, error) &&
         result_internal::ReadResultDocument(doc, source, result, error);
}

bool ReadFitResult(const std::string& path, FitResult* result, std::string* error) {
  std::string text;
  if (!ReadWholeFile(path, &text, error)) return false;
  return ParseFitResult(text, path, result, error);
}

bool FitResultFromRun(const FitRun& run, FitResult* result, std::string* error) {
  return result_internal::ReadResultDocument(result_internal::ResultDocument(run),
                                             "the fit in memory", result, error);
}

bool SetResultSections(const std::string& json_text, const std::string& source,
                       const std::vector<std::pair<std::string, std::string>>& sections,
                       std::string* updated, std::string* error) {
  json doc;
  if (!result_internal::ParseDocument(json_text, source, &doc, error)) return false;
  if (!doc.is_object()) {
    if (error) *error = source + ": top level: expected a JSON object";
    return false;
  }
  for (const auto& [name, value] : sections) {
    json v;
    if (!result_internal::ParseDocument(value, source + ": section " + name, &v, error)) return false;
    doc[name] = std::move(v);
  }
  *updated = doc.dump(2) + "\n";
  return true;
}

}  // namespace rubid
