#include "rubid/fit/config.h"
#include "rubid/util/format.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "rubid/fit/problem.h"
#include "rubid/util/units.h"

namespace rubid {

std::string_view LossName(LossKind loss) {
  switch (loss) {
    case LossKind::kTrivial: return "trivial";
    case LossKind::kHuber: return "huber";
    case LossKind::kCauchy: return "cauchy";
  }
  return "unknown";
}

std::string_view DerivativesName(Derivatives d) {
  return d == Derivatives::kAutomatic ? "automatic" : "numeric";
}

ParameterSetting DefaultParameterSetting(const std::string& name) {
  ParameterSetting s;
  auto set = [&](std::optional<double> v, double lo, double hi) {
    s.value = v;
    s.lower = lo;
    s.upper = hi;
  };
  const Model def;
  if (name == "m") set(std::nullopt, 0.3, 5.0);
  else if (name == "c") set(std::nullopt, 0.5, 100.0);
  else if (name == "k") set(std::nullopt, 5e3, 5e5);
  else if (name == "d") set(std::nullopt, 10e-6, 2e-3);
  else if (name == "e") set(def.e, 2e-6, 500e-6);
  else if (name == "beta") set(def.beta, -kPi, kPi);
  else if (name == "db") set(def.db, 0.0, 200e-6);
  else if (name == "Rs") set(def.Rs, 1e-3, 50e-3);
  else if (name == "Kc") set(def.Kc, 3.5e5, 3.5e9);
  else if (name == "mu") set(def.mu, 0.0, 0.8);
  else if (name == "nu") set(def.nu, 0.0, 1.0);
  else if (name == "Kh") set(def.Kh, 7e7, 7e13);
  else if (name == "hc_alpha") set(def.hc_alpha, 1e-3, 100.0);
  else if (name == "Cc") set(def.Cc, 1.0, 1e5);  // 5e-5 to 5 of critical at Kc = 2000k
  else if (name == "W") set(def.W, 0.0, 1000.0);
  else if (name == "W_angle") set(def.W_angle, -kPi, kPi);
  return s;
}

bool ParameterIsLog(const std::string& name, double* offset) {
  *offset = name == "db" ? 1e-6 : 0.0;  // db may be 0: log(db + 1 um)
  return !(name == "beta" || name == "mu" || name == "nu" || name == "W" || name == "W_angle");
}

double DefaultSigmaFloor(const std::string& feature) {
  return feature.rfind("phase", 0) == 0 ? 1.0 : 0.5e-6;
}

std::map<std::string, ParameterSetting> DefaultParameterSettings() {
  std::map<std::string, ParameterSetting> m;
  for (const std::string& n : ParameterNames()) m[n] = DefaultParameterSetting(n);
  return m;
}

std::vector<FeatureSetting> DefaultFeatureSettings() {
  std::vector<FeatureSetting> v;
  for (const char* f : {"pp_x", "pp_y"}) {
    FeatureSetting s;
    s.name = f;
    s.floor = DefaultSigmaFloor(f);
    v.push_back(s);
  }
  return v;
}

FitConfig DefaultFitConfig() { return FitConfig{}; }

bool LawUsesParameter(const FitConfig& config, ContactLaw law, const std::string& name) {
  if (!LawHasParameter(law, name)) return false;
  return !(law == ContactLaw::kRebound && name == "mu" && !config.rebound_friction);
}

namespace {

std::string LawList(const std::vector<ContactLaw>& laws) {
  std::string s;
  for (ContactLaw l : laws) s += (s.empty() ? "" : ", ") + std::string(LawName(l));
  return s;
}

bool Known(const std::string& name) {
  const auto& names = ParameterNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

// The checks of FitConfig::IsValid, one group each; each returns the problem ("" if none).
std::string CheckLaws(const FitConfig& c) {
  if (c.data.empty()) return "no data: give measurement files (data = [...] or --data)";
  if (c.laws.empty()) return "no contact law to fit (laws = [...] or --laws)";
  for (size_t i = 0; i < c.laws.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (c.laws[i] == c.laws[j]) return "law '" + std::string(LawName(c.laws[i])) + "' listed twice";
    }
  }
  return "";
}

// Free parameters: known, not twice, acting in at least one law; each law has 1-12 of them.
std::string CheckFreeParameters(const FitConfig& c) {
  std::set<std::string> seen;
  for (const std::string& n : c.free) {
    if (!Known(n)) {
      return "free parameter '" + n + "' is unknown (names: m c k e beta db d Rs Kc mu nu Kh hc_alpha Cc W W_angle)";
    }
    if (!seen.insert(n).second) return "free parameter '" + n + "' listed twice";
    bool used = false;
    for (ContactLaw l : c.laws) used = used || LawUsesParameter(c, l, n);
    if (!used) {
      if (n == "mu" && std::find(c.laws.begin(), c.laws.end(), ContactLaw::kRebound) != c.laws.end()) {
        return "free parameter 'mu': the rebound law has friction only with "
               "rebound_friction = true, and no other law (" + LawList(c.laws) + ") is fitted";
      }
      return "free parameter '" + n + "': none of the laws (" + LawList(c.laws) + ") has it";
    }
  }
  for (ContactLaw l : c.laws) {
    int n = 0;
    for (const std::string& f : c.free) n += LawUsesParameter(c, l, f);
    if (n == 0) return "law '" + std::string(LawName(l)) + "' has no free parameter";
    if (n > 12) return "law '" + std::string(LawName(l)) + "': more than 12 free parameters";
  }
  return "";
}

// Bounds and start value of a free parameter: a non-empty interval, positive in log scale,
// the physical ranges of mu and nu.
std::string CheckFreeBounds(const std::string& name, const ParameterSetting& p) {
  if (!(std::isfinite(p.lower) && std::isfinite(p.upper) && p.lower < p.upper)) {
    return "parameters." + name + ": bounds [" + FormatG(p.lower) + ", " + FormatG(p.upper) +
           "] " + std::string(ParameterUnit(name)) + " are empty (need lower < upper)";
  }
  double offset;
  if (ParameterIsLog(name, &offset) && !(p.lower + offset > 0)) {
    return "parameters." + name + ": fitted in log scale, so the lower bound must be > " +
           FormatG(offset > 0 ? -offset : 0.0) + " " + std::string(ParameterUnit(name)) +
           ", not " + FormatG(p.lower);
  }
  if ((name == "mu" || name == "nu") && p.lower < 0) {
    return "parameters." + name + ": lower bound " + FormatG(p.lower) + " is negative";
  }
  if (name == "nu" && p.upper > 1) {
    return "parameters.nu: upper bound " + FormatG(p.upper) + " exceeds 1 (restitution)";
  }
  if (p.value && (*p.value < p.lower || *p.value > p.upper)) {
    return "parameters." + name + ": start value " + FormatG(*p.value) + " " +
           std::string(ParameterUnit(name)) + " lies outside its bounds [" + FormatG(p.lower) +
           ", " + FormatG(p.upper) + "]";
  }
  return "";
}

// Parameter settings: fixed values only for parameters some law has; consistent bounds.
std::string CheckParameterSettings(const FitConfig& c) {
  const std::set<std::string> free(c.free.begin(), c.free.end());
  for (const auto& [name, p] : c.parameters) {
    if (!Known(name)) return "parameters." + name + ": unknown parameter";
    const bool is_free = free.count(name) > 0;
    if (p.value_given && !is_free) {
      bool used = false;
      for (ContactLaw l : c.laws) used = used || LawHasParameter(l, name);
      if (!used) {
        return "fixed parameter '" + name + "' is set, but none of the laws (" +
               LawList(c.laws) + ") has it";
      }
    }
    if (p.value && !std::isfinite(*p.value)) return "parameters." + name + ": value is not finite";
    if (!is_free) continue;
    if (std::string w = CheckFreeBounds(name, p); !w.empty()) return w;
  }
  return "";
}

// Sweeps: none twice, and the held-out ones are never fitted.
std::string CheckSweeps(const FitConfig& c) {
  std::set<std::string> fit_names;
  for (const std::string& s : c.sweeps) {
    if (!fit_names.insert(s).second) return "sweep '" + s + "' listed twice in sweeps";
  }
  std::set<std::string> held;
  for (const std::string& s : c.heldout) {
    if (!held.insert(s).second) return "sweep '" + s + "' listed twice in heldout";
    if (fit_names.count(s)) return "sweep '" + s + "' is both fitted (sweeps) and held out (heldout)";
  }
  return "";
}

std::string CheckFeatures(const FitConfig& c) {
  if (c.features.empty()) return "no residual features";
  std::set<std::string> fnames;
  for (const FeatureSetting& f : c.features) {
    FeatureId id;
    if (!FindFeature(f.name, &id)) return "features." + f.name + ": unknown feature";
    if (!fnames.insert(f.name).second) return "features." + f.name + ": listed twice";
    if (!(f.weight > 0 && std::isfinite(f.weight))) {
      return "features." + f.name + ": weight must be > 0, not " + FormatG(f.weight);
    }
    if (!f.sigma_auto && !(f.sigma > 0 && std::isfinite(f.sigma))) {
      return "features." + f.name + ": sigma must be > 0 or \"auto\"";
    }
    if (!(f.floor >= 0 && std::isfinite(f.floor))) return "features." + f.name + ": floor must be >= 0";
  }
  return "";
}

// The scalar settings of the fit and of its solver.
std::string CheckSettings(const FitConfig& c) {
  if (!(c.loss_scale > 0 && std::isfinite(c.loss_scale))) return "loss_scale must be > 0";
  if (std::string w; !c.bins.IsValid(&w)) return w;
  if (c.starts < 1) return "starts must be >= 1";
  if (c.threads < 1) return "threads must be >= 1";
  if (c.screen_points < 0) return "screen_points must be >= 0 (0: off)";
  if (c.orbit_revs < 0) return "orbit_revs must be >= 0";
  if (c.noise_bias_draws < 1) return "noise_bias_draws must be >= 1";
  if (c.replay_spread_draws < 0) return "replay_spread_draws must be >= 0 (0: off)";
  if (!(c.replay_spread_perturbation > 0 && c.replay_spread_perturbation < 1e-3)) {
    return "replay_spread_perturbation must be in (0, 1e-3)";
  }
  if (!(c.irregular_scatter >= 0)) return "irregular_scatter must be >= 0 (0: off)";
  if (c.speed_smoothing_revs < 1) return "binning.speed_smoothing_revs must be >= 1";
  if (c.min_revs_per_bin < 1) return "binning.min_revs_per_bin must be >= 1";
  const auto& s = c.solver;
  if (s.max_iterations < 0) return "solver.max_iterations must be >= 0";
  if (s.start_iterations < 0) return "solver.start_iterations must be >= 0 (0: off)";
  if (s.contact_scan_points < 0 || s.contact_scan_points == 1) {
    return "solver.contact_scan_points must be 0 (off) or >= 2";
  }
  if (!(s.contact_scan_margin >= 0.0)) return "solver.contact_scan_margin must be >= 0";
  if (s.contact_scan_restarts < 0) return "solver.contact_scan_restarts must be >= 0";
  if (s.rescue_points < 0) return "solver.rescue_points must be >= 0 (0: off)";
  if (s.rescue_starts < 0) return "solver.rescue_starts must be >= 0";
  if (s.rescue_iterations < 0) return "solver.rescue_iterations must be >= 0 (0: max_iterations)";
  if (!(s.cross_law_ratio == 0.0 || s.cross_law_ratio >= 1.0)) {
    return "solver.cross_law_ratio must be 0 (off) or >= 1";
  }
  if (!(s.function_tolerance > 0 && s.gradient_tolerance > 0 && s.parameter_tolerance > 0 &&
        s.initial_trust_region_radius > 0)) {
    return "solver tolerances and initial_trust_region_radius must be > 0";
  }
  return "";
}

std::string CheckUncertainty(const UncertaintySettings& u) {
  if (!(u.max_relative_stderr > 0 && u.null_space_tolerance > 0 && u.null_space_tolerance < 1 &&
        u.null_space_share > 0 && u.null_space_share < 1 && u.bound_tolerance >= 0 &&
        u.bound_tolerance < 0.5)) {
    return "uncertainty: max_relative_stderr > 0, null_space_tolerance and null_space_share "
           "in (0, 1), bound_tolerance in [0, 0.5)";
  }
  if (!(u.profile_threshold > 0) || u.profile_max_steps < 1 || u.profile_max_iterations < 1 ||
      u.profile_refine < 0) {
    return "uncertainty: profile_threshold > 0, profile_max_steps and profile_max_iterations >= 1, "
           "profile_refine >= 0";
  }
  if (u.profile_restarts < 0) return "uncertainty: profile_restarts >= 0 (0: never)";
  if (u.profile_scan < 0) return "uncertainty: profile_scan >= 0 (0: none)";
  if (u.profile_local_scan < 0) return "uncertainty: profile_local_scan >= 0 (0: none)";
  if (!(u.profile_local_span > 0)) return "uncertainty: profile_local_span > 0";
  if (!(u.max_rms > 0)) return "uncertainty: max_rms > 0";
  // A profiled parameter that is not free (e.g. --free e on a config profiling Kc) is skipped.
  for (const std::string& n : u.profile) {
    if (!Known(n)) return "uncertainty.profile: unknown parameter '" + n + "'";
  }
  return "";
}

}  // namespace

bool FitConfig::IsValid(std::string* why) const {
  std::string w;
  for (auto check : {CheckLaws, CheckFreeParameters, CheckParameterSettings, CheckSweeps,
                     CheckFeatures, CheckSettings}) {
    if (w = check(*this); !w.empty()) break;
  }
  if (w.empty()) w = CheckUncertainty(uncertainty);
  if (w.empty() && !forward.IsValid(&w)) w = "simulation: " + w;
  if (w.empty()) return true;
  if (why) *why = (source.empty() ? std::string() : source + ": ") + w;
  return false;
}

namespace {

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s + ",") {
    if (ch == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else if (ch != ' ') {
      cur += ch;
    }
  }
  return out;
}

}  // namespace

namespace {

// "[SWEEP=]SPEC": the sweep's own choice, or every sweep's.
SweepBinChoice* ChoiceFor(const std::string& arg, BinSelectionSettings* b, std::string* spec) {
  const auto eq = arg.rfind('=');
  *spec = eq == std::string::npos ? arg : arg.substr(eq + 1);
  return eq == std::string::npos ? &b->all : &b->per_sweep[arg.substr(0, eq)];
}

bool ApplyBinOverrides(const FitOverrides& o, BinSelectionSettings* b, std::string* error) {
  std::string spec, why;
  for (const std::string& arg : o.speed_ranges) {
    SweepBinChoice* c = ChoiceFor(arg, b, &spec);
    SpeedInterval r;
    bool single;
    if (!ParseSpeedInterval(spec, &r, &single, &why) || single) {
      *error = "--speed-range '" + arg + "': " + (single ? "expected LO:HI (rpm)" : why);
      return false;
    }
    c->range = r;
  }
  for (const std::string& arg : o.excludes) {
    SweepBinChoice* c = ChoiceFor(arg, b, &spec);
    SpeedInterval r;
    bool single;
    if (!ParseSpeedInterval(spec, &r, &single, &why)) {
      *error = "--exclude '" + arg + "': " + why;
      return false;
    }
    c->exclude.push_back(r);
    c->exclude_single.push_back(single);
  }
  if (!o.non_stationary.empty() && !ParseNonStationary(o.non_stationary, &b->non_stationary)) {
    *error = "--non-stationary '" + o.non_stationary + "': expected keep, downweight or exclude";
    return false;
  }
  return true;
}

}  // namespace

std::vector<std::string> IgnoreUnusedParameters(FitConfig* c, bool prune_free) {
  auto used = [&](const std::string& n) {
    for (ContactLaw l : c->laws) {
      if (LawUsesParameter(*c, l, n)) return true;
    }
    return false;
  };
  const std::string laws = c->laws.size() == 1 ? "law (" + LawList(c->laws) + ")"
                                               : "laws (" + LawList(c->laws) + ")";
  std::vector<std::string> notes;
  if (prune_free) {
    std::vector<std::string> kept;
    for (const std::string& n : c->free) {
      if (!Known(n) || used(n)) {
        kept.push_back(n);  // an unknown name stays, for IsValid to refuse by name
      } else {
        notes.push_back("free parameter '" + n + "' ignored: the fitted " + laws + " do" +
                        (c->laws.size() == 1 ? "es" : "") + " not have it");
      }
    }
    c->free = kept;
  }
  for (auto& [name, p] : c->parameters) {
    if (!p.in_config || used(name)) continue;  // --set values are checked by IsValid
    bool had = false;  // a shared parameter (mu) that some law has keeps its fixed value
    for (ContactLaw l : c->laws) had = had || LawHasParameter(l, name);
    if (had) continue;
    p.value_given = false;
    notes.push_back("[parameters." + name + "] ignored: the fitted " + laws + " do" +
                    (c->laws.size() == 1 ? "es" : "") + " not have " + name);
  }
  return notes;
}

namespace {

// "Kc, mu" for the piecewise law: the contact parameters a setting may name besides the rig's.
std::string LawOwnParameters(ContactLaw law) {
  std::string list;
  for (const char* name : {"Kc", "Cc", "mu", "nu", "Kh", "hc_alpha"}) {
    if (LawHasParameter(law, name)) list += (list.empty() ? "" : ", ") + std::string(name);
  }
  return list;
}

std::string ParameterList() {
  std::string list;
  for (const std::string& n : ParameterNames()) list += (list.empty() ? "" : " ") + n;
  return list;
}

}  // namespace

bool ParseParameterAssignment(const std::string& text, const AssignmentRules& rules,
                              ParameterAssignment* out, std::string* why) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) {
    *why = rules.bounds ? "expected NAME=VALUE (or NAME.lower=VALUE, NAME.upper=VALUE)"
                        : "expected NAME=VALUE";
    return false;
  }
  ParameterAssignment a;
  a.name = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  if (const auto dot = a.name.find('.'); rules.bounds && dot != std::string::npos) {
    a.field = a.name.substr(dot + 1);
    a.name = a.name.substr(0, dot);
  }
  const std::string law = rules.law ? std::string(LawName(*rules.law)) : "";
  if (a.name == "rebound_friction") {
    if (rules.law && *rules.law != ContactLaw::kRebound) {
      *why = "rebound_friction belongs to the rebound law, not to " + law;
      return false;
    }
    if (value != "0" && value != "1" && value != "true" && value != "false") {
      *why = "rebound_friction takes 0/1 or true/false";
      return false;
    }
    a.value = value == "1" || value == "true" ? 1.0 : 0.0;
    *out = a;
    return true;
  }
  if (!Known(a.name)) {
    *why = "unknown parameter '" + a.name + "' (names: " + ParameterList() + ")";
    return false;
  }
  if (rules.law && !LawHasParameter(*rules.law, a.name)) {
    *why = "the " + law + " law has no parameter " + a.name + " (its contact parameters: " +
           LawOwnParameters(*rules.law) + "; choose the law with --law)";
    return false;
  }
  if (a.field != "value" && a.field != "lower" && a.field != "upper") {
    *why = "unknown field '" + a.field + "' (value, lower, upper)";
    return false;
  }
  if (!ParseParameterValue(a.name, value, rules.k, &a.value, why)) return false;
  *out = a;
  return true;
}

bool ApplyOverrides(const FitOverrides& o, FitConfig* c, std::string* error) {
  if (!o.data.empty()) c->data = o.data;
  if (!o.laws.empty()) {
    c->laws.clear();
    for (const std::string& s : SplitList(o.laws)) {
      ContactLaw law;
      if (!ParseLaw(s, &law)) {
        *error = "--laws: unknown law '" + s + "' (piecewise, rebound, hunt-crossley, kelvin-voigt)";
        return false;
      }
      c->laws.push_back(law);
    }
  }
  if (!o.free.empty()) {
    c->free = SplitList(o.free);
  } else if (!o.laws.empty()) {
    // Other laws than the file's: its free list and values stand for its laws, so keep the
    // free parameters the new laws have, and check only command-line values against them.
    std::vector<std::string> kept;
    for (const std::string& n : c->free) {
      bool used = false;
      for (ContactLaw l : c->laws) used = used || LawUsesParameter(*c, l, n);
      if (used) kept.push_back(n);
    }
    c->free = kept;
  }
  if (!o.laws.empty()) {
    for (auto& [name, p] : c->parameters) p.value_given = false;
  }
  if (o.starts > 0) c->starts = o.starts;
  if (!ApplyBinOverrides(o, &c->bins, error)) return false;
  // k first, so that Kc=2000k refers to a k set on the same command line.
  std::vector<std::string> sets;
  for (const std::string& s : o.sets) {
    if (s.rfind("k=", 0) == 0) sets.insert(sets.begin(), s); else sets.push_back(s);
  }
  for (const std::string& s : sets) {
    AssignmentRules rules;
    rules.bounds = true;
    const auto kit = c->parameters.find("k");
    if (kit != c->parameters.end() && kit->second.value) rules.k = *kit->second.value;
    ParameterAssignment a;
    std::string why;
    if (!ParseParameterAssignment(s, rules, &a, &why)) {
      *error = "--set '" + s + "': " + why;
      return false;
    }
    if (a.name == "rebound_friction") {
      c->rebound_friction = a.value != 0.0;
      continue;
    }
    ParameterSetting& p = c->parameters[a.name];
    p.in_config = false;  // the command line's now, checked against the laws as given
    if (a.field == "value") {
      p.value = a.value;
      p.value_given = true;
    } else if (a.field == "lower") {
      p.lower = a.value;
    } else {
      p.upper = a.value;
    }
  }
  return true;
}

}  // namespace rubid
