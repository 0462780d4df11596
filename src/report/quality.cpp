#include "rubid/report/quality.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <toml.hpp>

#include "rubid/model/model.h"
#include "rubid/report/user_units.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

// toml11 names the file and line of a value; our own text says what is wrong with it.
// std::map keeps the keys in a fixed (sorted) order, so that messages and checks are stable.
using Toml = toml::basic_value<toml::discard_comments, std::map, std::vector>;

std::string At(const Toml& v, const std::string& msg) {
  return toml::format_error(msg, v, "here");
}

bool NormaliseLaw(const std::string& text, std::string* law) {
  ContactLaw l;
  if (!ParseLaw(text, &l)) return false;
  *law = std::string(LawName(l));
  return true;
}

bool KnownParameter(const std::string& name) {
  const auto& names = ParameterNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

// A range bound as text: a TOML number is SI, a string may carry a unit.
bool BoundText(const Toml& v, std::string* text) {
  if (v.is_string()) {
    *text = v.as_string().str;
    return true;
  }
  if (v.is_floating() || v.is_integer()) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v.is_floating() ? v.as_floating() : double(v.as_integer()));
    *text = buf;
    return true;
  }
  return false;
}

std::string Names(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

}  // namespace

int QualityOutcome::failed() const {
  return static_cast<int>(std::count_if(checks.begin(), checks.end(),
                                        [](const ThresholdOutcome& c) { return !c.passed; }));
}

bool ReadQualityThresholds(const std::string& path, QualityThresholds* out, std::string* error) {
  auto fail = [&](const std::string& msg) {
    if (error) *error = msg;
    return false;
  };
  Toml doc;
  try {
    doc = toml::parse<toml::discard_comments, std::map, std::vector>(path);
  } catch (const std::exception& e) {
    return fail(std::string(e.what()));  // toml11 names the file and line; a missing file too
  }
  QualityThresholds t;
  t.source = path;
  const std::string f = path + ": ";
  try {
    for (const auto& [key, v] : doc.as_table()) {
      if (key == "best_law" || key == "law") {
        if (!v.is_string()) return fail(f + At(v, "'" + key + "' must be a law name in quotes"));
        std::string law;
        if (!NormaliseLaw(v.as_string().str, &law)) {
          return fail(f + At(v, "'" + key + "': unknown law '" + v.as_string().str +
                                    "' (piecewise, rebound, hunt-crossley, kelvin-voigt)"));
        }
        (key == "law" ? t.law : t.best_law) = law;
      } else if (key == "max_rms" || key == "max_heldout_rms") {
        if (!v.is_floating() && !v.is_integer()) return fail(f + At(v, "'" + key + "' must be a number"));
        const double x = v.is_floating() ? v.as_floating() : double(v.as_integer());
        if (!(std::isfinite(x) && x > 0)) return fail(f + At(v, "'" + key + "' must be > 0"));
        (key == "max_rms" ? t.max_rms : t.max_heldout_rms) = x;
      } else if (key == "expect_unidentifiable") {
        if (!v.is_array()) return fail(f + At(v, "'expect_unidentifiable' must be a list of parameter names"));
        for (const auto& n : v.as_array()) {
          if (!n.is_string() || !KnownParameter(n.as_string().str)) {
            return fail(f + At(n, "'expect_unidentifiable': not a parameter name (names: " +
                                      Names(ParameterNames()) + ")"));
          }
          t.expect_unidentifiable.push_back(n.as_string().str);
        }
      } else if (key == "parameters") {
        if (!v.is_table()) return fail(f + At(v, "'parameters' must be a table: [parameters]"));
        for (const auto& [name, range] : v.as_table()) {
          const std::string k = "parameters." + name;
          if (!KnownParameter(name)) {
            return fail(f + At(range, "'" + k + "': unknown parameter (names: " + Names(ParameterNames()) + ")"));
          }
          if (!range.is_array() || range.as_array().size() != 2) {
            return fail(f + At(range, "'" + k + "' must be a range [lo, hi], e.g. ['30um', '42um']"));
          }
          ParameterRange pr{name, "", ""};
          if (!BoundText(range.as_array()[0], &pr.lo_text) || !BoundText(range.as_array()[1], &pr.hi_text)) {
            return fail(f + At(range, "'" + k + "': bounds must be numbers (SI) or strings with a unit"));
          }
          // Units and order checked now, against Table 1's k: "2000k" scales the same either way.
          double lo, hi;
          std::string why;
          if (!ParseParameterValue(name, pr.lo_text, Model().k, &lo, &why) ||
              !ParseParameterValue(name, pr.hi_text, Model().k, &hi, &why)) {
            return fail(f + At(range, "'" + k + "': " + why));
          }
          if (lo > hi) return fail(f + At(range, "'" + k + "': lower bound above upper bound"));
          t.parameters.push_back(pr);
        }
      } else {
        return fail(f + At(v, "unknown key '" + key +
                                  "' (keys: best_law, law, max_rms, max_heldout_rms, "
                                  "expect_unidentifiable, [parameters])"));
      }
    }
  } catch (const std::exception& e) {
    return fail(f + e.what());
  }
  if (!t.best_law && !t.max_rms && !t.max_heldout_rms && t.parameters.empty() &&
      t.expect_unidentifiable.empty()) {
    return fail(f + "no thresholds set (keys: best_law, max_rms, max_heldout_rms, "
                    "expect_unidentifiable, [parameters])");
  }
  *out = std::move(t);
  return true;
}

bool CheckQuality(const FitSummary& result, const QualityThresholds& t, QualityOutcome* outcome,
                  std::string* error) {
  const std::string src = result.source + ": ";
  Ranking ranking;
  if (!RankFitSummary(result, &ranking, error)) return false;
  QualityOutcome out;
  auto add = [&](const std::string& name, bool passed, const std::string& measured,
                 const std::string& limit, const std::string& line) {
    out.checks.push_back({name, passed, measured, limit, name + ": " + line});
  };
  const std::string best = ranking.best.empty() ? "(none)" : ranking.best;
  if (t.best_law) {
    add("best_law", ranking.best == *t.best_law, best, *t.best_law,
        "best law " + best + ", expected " + *t.best_law + " (" + ranking.verdict + ")");
  }
  const std::string law_name = t.law ? *t.law : t.best_law ? *t.best_law : ranking.best;
  const bool needs_law = t.max_rms || t.max_heldout_rms || !t.parameters.empty() ||
                         !t.expect_unidentifiable.empty();
  if (needs_law && law_name.empty()) {
    // Nothing was ranked and no law is named: the fit failed, which is a failed gate.
    add("law", false, "(none)", "a ranked law", "no law to check: " + ranking.verdict);
    *outcome = std::move(out);
    return true;
  }
  const LawSummary* law = result.Find(law_name);
  if (needs_law && law && !law->fitted) {
    // In the result but every start failed: the fit failed, which is a failed gate (not an
    // unusable result): say so, with the fit's reason, instead of checking numbers it has not.
    add("law", false, "not fitted", "fitted",
        law_name + " was not fitted" + (law->message.empty() ? "" : ": " + law->message));
    *outcome = std::move(out);
    return true;
  }
  if (needs_law && !law) {
    if (error) {
      *error = src + "models: no fitted law '" + law_name + "', which " + t.source +
               " checks (rms / parameters)";
    }
    return false;
  }
  const std::string failed_sweep = law->FailedSweep();
  if (t.max_rms && !failed_sweep.empty()) {
    add("max_rms", false, "none", FormatSignificant(*t.max_rms),
        "rms of " + law_name + " unknown: the replay at the best parameters failed on sweep " + failed_sweep);
  } else if (t.max_rms) {
    const std::string v = FormatSignificant(law->rms), lim = FormatSignificant(*t.max_rms);
    add("max_rms", law->rms <= *t.max_rms, v, lim,
        "rms of " + law_name + " = " + v + (law->rms <= *t.max_rms ? " <= " : " > ") + "limit " + lim);
  }
  if (t.max_heldout_rms) {
    if (!law->heldout_rms) {
      if (error) {
        *error = src + "models (" + law_name + "): no \"heldout_rms\", but " + t.source +
                 " sets max_heldout_rms (does the fit config name held-out sweeps?)";
      }
      return false;
    }
    const double h = *law->heldout_rms;
    const std::string v = FormatSignificant(h), lim = FormatSignificant(*t.max_heldout_rms);
    add("max_heldout_rms", h <= *t.max_heldout_rms, v, lim,
        "held-out rms of " + law_name + " = " + v + (h <= *t.max_heldout_rms ? " <= " : " > ") + "limit " + lim);
  }
  const ReportedParameter* kp = law ? law->Find("k") : nullptr;
  const double shaft_k = kp && kp->value > 0 ? kp->value : Model().k;
  for (const ParameterRange& r : t.parameters) {
    const ReportedParameter* p = law->Find(r.name);
    if (!p) {
      if (error) {
        *error = src + "models (" + law_name + "): no parameter \"" + r.name + "\", which " +
                 t.source + " checks (parameters." + r.name + ")";
      }
      return false;
    }
    double lo = 0, hi = 0;
    std::string why;
    ParseParameterValue(r.name, r.lo_text, shaft_k, &lo, &why);  // validated when read
    ParseParameterValue(r.name, r.hi_text, shaft_k, &hi, &why);
    const UserUnit u = UserUnitFor(r.name, shaft_k, p->unit);
    const std::string unit = u.suffix.empty() && u.label != "-" ? " " + u.label : "";
    const std::string v = FormatUser(u, p->value) + unit;
    const std::string lim = "[" + FormatUser(u, lo) + ", " + FormatUser(u, hi) + "]" + unit;
    const bool inside = p->value >= lo && p->value <= hi;
    std::string line = r.name + " of " + law_name + " = " + v;
    // With a profile-likelihood interval, it decides identifiability: bounded on both sides
    // means the data determine the parameter, whatever the Jacobian's curvature said; an open
    // end means they do not (however narrow the Wald interval).
    const ReportedParameter::Profile* prof = p->profile ? &*p->profile : nullptr;
    const bool identified = prof ? prof->Bounded() : p->identifiable;
    bool ok = inside && p->free && identified;
    if (!p->free) line += ", fixed in the fit (not identified); range " + lim;
    else if (prof && !prof->Bounded()) {
      line += ", NOT identifiable (profile-likelihood interval " +
              (prof->ok ? std::string("[") + (prof->lower ? FormatUser(u, *prof->lower) : "open") +
                              ", " + (prof->upper ? FormatUser(u, *prof->upper) : "open") + "]" + unit
                        : std::string("failed")) +
              (prof->message.empty() ? "" : ": " + prof->message) + "); range " + lim;
    } else if (!identified) {
      line += ", NOT identifiable" + (p->reason.empty() ? "" : " (" + p->reason + ")") + "; range " + lim;
    } else {
      line += inside ? " inside " + lim : " outside " + lim;
      if (prof) {
        line += "; profile 95 % [" + FormatUser(u, *prof->lower) + ", " + FormatUser(u, *prof->upper) +
                "]" + unit;
      }
    }
    add("parameters." + r.name, ok, v, lim, line);
  }
  for (const std::string& name : t.expect_unidentifiable) {
    const ReportedParameter* p = law->Find(name);
    if (!p) {
      if (error) {
        *error = src + "models (" + law_name + "): no parameter \"" + name + "\", which " +
                 t.source + " names in expect_unidentifiable";
      }
      return false;
    }
    const bool flagged = p->free && !p->identifiable;
    add("expect_unidentifiable." + name, flagged, flagged ? "not identifiable" : "identifiable",
        "not identifiable",
        name + " of " + law_name +
            (flagged ? " is flagged not identifiable, as expected"
                     : p->free ? " is reported identifiable; expected the fit to flag it"
                               : " is fixed in the fit; expected it free and flagged"));
  }
  *outcome = std::move(out);
  return true;
}

}  // namespace rubid
