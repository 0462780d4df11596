#include "rubid/fit/config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <toml.hpp>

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
  return s;
}

bool ParameterIsLog(const std::string& name, double* offset) {
  *offset = name == "db" ? 1e-6 : 0.0;  // db may be 0: log(db + 1 um)
  return !(name == "beta" || name == "mu" || name == "nu");
}

double DefaultSigmaFloor(const std::string& feature) {
  return feature.rfind("phase", 0) == 0 ? 1.0 : 0.5e-6;
}

FitConfig DefaultFitConfig() {
  FitConfig c;
  for (const std::string& n : ParameterNames()) c.parameters[n] = DefaultParameterSetting(n);
  for (const char* f : {"pp_x", "pp_y"}) {
    FeatureSetting s;
    s.name = f;
    s.floor = DefaultSigmaFloor(f);
    c.features.push_back(s);
  }
  return c;
}

bool LawUsesParameter(const FitConfig& config, ContactLaw law, const std::string& name) {
  if (!LawHasParameter(law, name)) return false;
  return !(law == ContactLaw::kRebound && name == "mu" && !config.rebound_friction);
}

namespace {

std::string Fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string LawList(const std::vector<ContactLaw>& laws) {
  std::string s;
  for (ContactLaw l : laws) s += (s.empty() ? "" : ", ") + std::string(LawName(l));
  return s;
}

bool Known(const std::string& name) {
  const auto& names = ParameterNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

bool FitConfig::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = (source.empty() ? std::string() : source + ": ") + m;
    return false;
  };
  if (data.empty()) return bad("no data: give measurement files (data = [...] or --data)");
  if (laws.empty()) return bad("no contact law to fit (laws = [...] or --laws)");
  for (size_t i = 0; i < laws.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (laws[i] == laws[j]) return bad("law '" + std::string(LawName(laws[i])) + "' listed twice");
    }
  }
  // Free parameters: known, not twice, and acting in at least one law.
  std::set<std::string> seen;
  for (const std::string& n : free) {
    if (!Known(n)) {
      return bad("free parameter '" + n + "' is unknown (names: m c k e beta db d Rs Kc mu nu Kh hc_alpha)");
    }
    if (!seen.insert(n).second) return bad("free parameter '" + n + "' listed twice");
    bool used = false;
    for (ContactLaw l : laws) used = used || LawUsesParameter(*this, l, n);
    if (!used) {
      if (n == "mu" && std::find(laws.begin(), laws.end(), ContactLaw::kRebound) != laws.end()) {
        return bad("free parameter 'mu': the rebound law has friction only with "
                   "rebound_friction = true, and no other law (" + LawList(laws) + ") is fitted");
      }
      return bad("free parameter '" + n + "': none of the laws (" + LawList(laws) + ") has it");
    }
  }
  for (ContactLaw l : laws) {
    int n = 0;
    for (const std::string& f : free) n += LawUsesParameter(*this, l, f);
    if (n == 0) return bad("law '" + std::string(LawName(l)) + "' has no free parameter");
    if (n > 12) return bad("law '" + std::string(LawName(l)) + "': more than 12 free parameters");
  }
  // Parameter settings: fixed values only for parameters some law has; consistent bounds.
  for (const auto& [name, p] : parameters) {
    if (!Known(name)) return bad("parameters." + name + ": unknown parameter");
    const bool is_free = seen.count(name) > 0;
    if (p.value_given && !is_free) {
      bool used = false;
      for (ContactLaw l : laws) used = used || LawHasParameter(l, name);
      if (!used) {
        return bad("fixed parameter '" + name + "' is set, but none of the laws (" +
                   LawList(laws) + ") has it");
      }
    }
    if (p.value && !std::isfinite(*p.value)) return bad("parameters." + name + ": value is not finite");
    if (!is_free) continue;
    if (!(std::isfinite(p.lower) && std::isfinite(p.upper) && p.lower < p.upper)) {
      return bad("parameters." + name + ": bounds [" + Fmt(p.lower) + ", " + Fmt(p.upper) +
                 "] " + std::string(ParameterUnit(name)) + " are empty (need lower < upper)");
    }
    double offset;
    if (ParameterIsLog(name, &offset) && !(p.lower + offset > 0)) {
      return bad("parameters." + name + ": fitted in log scale, so the lower bound must be > " +
                 Fmt(offset > 0 ? -offset : 0.0) + " " + std::string(ParameterUnit(name)) +
                 ", not " + Fmt(p.lower));
    }
    if ((name == "mu" || name == "nu") && p.lower < 0) {
      return bad("parameters." + name + ": lower bound " + Fmt(p.lower) + " is negative");
    }
    if (name == "nu" && p.upper > 1) {
      return bad("parameters.nu: upper bound " + Fmt(p.upper) + " exceeds 1 (restitution)");
    }
    if (p.value && (*p.value < p.lower || *p.value > p.upper)) {
      return bad("parameters." + name + ": start value " + Fmt(*p.value) + " " +
                 std::string(ParameterUnit(name)) + " lies outside its bounds [" + Fmt(p.lower) +
                 ", " + Fmt(p.upper) + "]");
    }
  }
  // Sweeps: the held-out ones are never fitted.
  std::set<std::string> fit_names;
  for (const std::string& s : sweeps) {
    if (!fit_names.insert(s).second) return bad("sweep '" + s + "' listed twice in sweeps");
  }
  std::set<std::string> held;
  for (const std::string& s : heldout) {
    if (!held.insert(s).second) return bad("sweep '" + s + "' listed twice in heldout");
    if (fit_names.count(s)) {
      return bad("sweep '" + s + "' is both fitted (sweeps) and held out (heldout)");
    }
  }
  if (features.empty()) return bad("no residual features");
  std::set<std::string> fnames;
  for (const FeatureSetting& f : features) {
    FeatureId id;
    if (!FindFeature(f.name, &id)) return bad("features." + f.name + ": unknown feature");
    if (!fnames.insert(f.name).second) return bad("features." + f.name + ": listed twice");
    if (!(f.weight > 0 && std::isfinite(f.weight))) {
      return bad("features." + f.name + ": weight must be > 0, not " + Fmt(f.weight));
    }
    if (!f.sigma_auto && !(f.sigma > 0 && std::isfinite(f.sigma))) {
      return bad("features." + f.name + ": sigma must be > 0 or \"auto\"");
    }
    if (!(f.floor >= 0 && std::isfinite(f.floor))) return bad("features." + f.name + ": floor must be >= 0");
  }
  if (!(loss_scale > 0 && std::isfinite(loss_scale))) return bad("loss_scale must be > 0");
  if (starts < 1) return bad("starts must be >= 1");
  if (threads < 1) return bad("threads must be >= 1");
  if (orbit_revs < 0) return bad("orbit_revs must be >= 0");
  if (noise_bias_draws < 1) return bad("noise_bias_draws must be >= 1");
  if (speed_smoothing_revs < 1) return bad("binning.speed_smoothing_revs must be >= 1");
  if (min_revs_per_bin < 1) return bad("binning.min_revs_per_bin must be >= 1");
  if (solver.max_iterations < 0) return bad("solver.max_iterations must be >= 0");
  if (!(solver.function_tolerance > 0 && solver.gradient_tolerance > 0 &&
        solver.parameter_tolerance > 0 && solver.initial_trust_region_radius > 0)) {
    return bad("solver tolerances and initial_trust_region_radius must be > 0");
  }
  const UncertaintySettings& u = uncertainty;
  if (!(u.max_relative_stderr > 0 && u.null_space_tolerance > 0 && u.null_space_tolerance < 1 &&
        u.null_space_share > 0 && u.null_space_share < 1 && u.bound_tolerance >= 0 &&
        u.bound_tolerance < 0.5)) {
    return bad("uncertainty: max_relative_stderr > 0, null_space_tolerance and null_space_share "
               "in (0, 1), bound_tolerance in [0, 0.5)");
  }
  std::string w;
  if (!forward.IsValid(&w)) return bad("simulation: " + w);
  return true;
}

// ---- TOML ----------------------------------------------------------------------------------

namespace {

// Reads one config, throwing std::runtime_error("file:line: key: problem") on the first error.
class Reader {
 public:
  Reader(std::string name, FitConfig* c) : name_(std::move(name)), c_(c) {}

  void Read(const toml::value& root) {
    for (const auto& [key, v] : root.as_table()) {
      if (key == "data") c_->data = Strings(v, key);
      else if (key == "sweeps") c_->sweeps = Strings(v, key);
      else if (key == "heldout") c_->heldout = Strings(v, key);
      else if (key == "laws") Laws(v);
      else if (key == "free") c_->free = Strings(v, key);
      else if (key == "starts") c_->starts = Int(v, key);
      else if (key == "threads") c_->threads = Int(v, key);
      else if (key == "loss") Loss(v);
      else if (key == "loss_scale") c_->loss_scale = Number(v, key);
      else if (key == "derivatives") Deriv(v);
      else if (key == "rebound_friction") c_->rebound_friction = Bool(v, key);
      else if (key == "orbit_revs") c_->orbit_revs = Int(v, key);
      else if (key == "noise_bias") c_->noise_bias = Bool(v, key);
      else if (key == "noise_bias_draws") c_->noise_bias_draws = Int(v, key);
      else if (key == "parameters") Parameters(v);
      else if (key == "features") Features(v);
      else if (key == "simulation") Simulation(v);
      else if (key == "binning") Binning(v);
      else if (key == "solver") Solver(v);
      else if (key == "uncertainty") Uncertainty(v);
      else Fail(v, key, "unknown setting (see docs/fit-config.md)");
    }
  }

 private:
  [[noreturn]] void Fail(const toml::value& v, const std::string& key, const std::string& m) {
    throw std::runtime_error(name_ + ":" + std::to_string(v.location().line()) + ": " + key +
                             ": " + m);
  }
  const toml::table& Table(const toml::value& v, const std::string& key) {
    if (!v.is_table()) Fail(v, key, "expected a table");
    return v.as_table();
  }
  std::vector<std::string> Strings(const toml::value& v, const std::string& key) {
    if (!v.is_array()) Fail(v, key, "expected an array of strings");
    std::vector<std::string> out;
    for (const auto& e : v.as_array()) {
      if (!e.is_string()) Fail(e, key, "expected an array of strings");
      out.push_back(e.as_string().str);
    }
    return out;
  }
  int Int(const toml::value& v, const std::string& key) {
    if (!v.is_integer()) Fail(v, key, "expected an integer");
    const auto i = v.as_integer();
    if (i < -1000000000 || i > 1000000000) Fail(v, key, "out of range");
    return static_cast<int>(i);
  }
  double Number(const toml::value& v, const std::string& key) {
    if (v.is_integer()) return static_cast<double>(v.as_integer());
    if (!v.is_floating()) Fail(v, key, "expected a number");
    return v.as_floating();
  }
  bool Bool(const toml::value& v, const std::string& key) {
    if (!v.is_boolean()) Fail(v, key, "expected true or false");
    return v.as_boolean();
  }
  std::string String(const toml::value& v, const std::string& key) {
    if (!v.is_string()) Fail(v, key, "expected a string");
    return v.as_string().str;
  }
  // A number (SI) or a string with a unit of the given dimension.
  double Quantity(const toml::value& v, const std::string& key, const std::string& dimension) {
    if (!v.is_string()) return Number(v, key);
    double out;
    std::string why;
    if (!ParseQuantity(v.as_string().str, dimension, &out, &why)) Fail(v, key, why);
    return out;
  }
  double ParameterValue(const toml::value& v, const std::string& key, const std::string& name) {
    double out;
    std::string why;
    if (v.is_string()) {
      if (!ParseParameterValue(name, v.as_string().str, ShaftK(), &out, &why)) Fail(v, key, why);
      return out;
    }
    return Number(v, key);
  }
  double ShaftK() const {
    const auto it = c_->parameters.find("k");
    return it != c_->parameters.end() && it->second.value ? *it->second.value : Model{}.k;
  }
  void Laws(const toml::value& v) {
    c_->laws.clear();
    for (const std::string& s : Strings(v, "laws")) {
      ContactLaw law;
      if (!ParseLaw(s, &law)) Fail(v, "laws", "unknown law '" + s + "' (piecewise, rebound, hunt-crossley)");
      c_->laws.push_back(law);
    }
  }
  void Loss(const toml::value& v) {
    const std::string s = String(v, "loss");
    if (s == "trivial" || s == "none") c_->loss = LossKind::kTrivial;
    else if (s == "huber") c_->loss = LossKind::kHuber;
    else if (s == "cauchy") c_->loss = LossKind::kCauchy;
    else Fail(v, "loss", "unknown loss '" + s + "' (trivial, huber, cauchy)");
  }
  void Deriv(const toml::value& v) {
    const std::string s = String(v, "derivatives");
    if (s == "automatic") c_->derivatives = Derivatives::kAutomatic;
    else if (s == "numeric") c_->derivatives = Derivatives::kNumeric;
    else Fail(v, "derivatives", "expected \"automatic\" or \"numeric\", not '" + s + "'");
  }
  void Parameters(const toml::value& v) {
    // k first, so that "2000k" means a multiple of the k given in the same file.
    const toml::table& t = Table(v, "parameters");
    std::vector<std::string> order;
    if (t.count("k")) order.push_back("k");
    for (const auto& [name, pv] : t) {
      if (name != "k") order.push_back(name);
    }
    for (const std::string& name : order) {
      const toml::value& pv = t.at(name);
      const std::string key = "parameters." + name;
      if (!Known(name)) Fail(pv, key, "unknown parameter (names: m c k e beta db d Rs Kc mu nu Kh hc_alpha)");
      ParameterSetting& p = c_->parameters[name];
      for (const auto& [field, fv] : Table(pv, key)) {
        const std::string fkey = key + "." + field;
        if (field == "value") {
          p.value = ParameterValue(fv, fkey, name);
          p.value_given = true;
        } else if (field == "lower") {
          p.lower = ParameterValue(fv, fkey, name);
        } else if (field == "upper") {
          p.upper = ParameterValue(fv, fkey, name);
        } else {
          Fail(fv, fkey, "unknown field (value, lower, upper)");
        }
      }
    }
  }
  void Features(const toml::value& v) {
    c_->features.clear();
    const toml::table& t = Table(v, "features");
    for (FeatureId id : AllFeatures()) {  // a canonical order, whatever the file's
      const std::string name(FeatureName(id));
      if (!t.count(name)) continue;
      const toml::value& fv = t.at(name);
      const std::string key = "features." + name;
      FeatureSetting f;
      f.name = name;
      f.floor = DefaultSigmaFloor(name);
      const std::string dim = IsPhase(id) ? "angle" : "length";
      const double to_si = IsPhase(id) ? 180.0 / kPi : 1.0;  // phases are kept in deg
      for (const auto& [field, x] : Table(fv, key)) {
        const std::string fkey = key + "." + field;
        if (field == "weight") {
          f.weight = Number(x, fkey);
        } else if (field == "sigma") {
          if (x.is_string() && x.as_string().str == "auto") {
            f.sigma_auto = true;
          } else {
            f.sigma_auto = false;
            f.sigma = Quantity(x, fkey, dim) * to_si;
          }
        } else if (field == "floor") {
          f.floor = Quantity(x, fkey, dim) * to_si;
        } else {
          Fail(x, fkey, "unknown field (weight, sigma, floor)");
        }
      }
      c_->features.push_back(f);
    }
    for (const auto& [name, fv] : t) {
      FeatureId id;
      if (!FindFeature(name, &id)) {
        Fail(fv, "features." + name, "unknown feature (pp_x pp_y mean_x mean_y amp_1x_x amp_1x_y "
                                     "phase_1x_x phase_1x_y amp_2x_x amp_2x_y amp_half_x amp_half_y)");
      }
    }
  }
  void Simulation(const toml::value& v) {
    ForwardOptions& f = c_->forward;
    for (const auto& [field, x] : Table(v, "simulation")) {
      const std::string key = "simulation." + field;
      if (field == "start_state") {
        const std::string s = String(x, key);
        if (s == "linear") f.start = StartState::kLinear;
        else if (s == "rest") f.start = StartState::kRest;
        else Fail(x, key, "expected \"linear\" or \"rest\"");
      } else if (field == "settle_revs") f.settle_revs = Int(x, key);
      else if (field == "samples_per_rev") f.samples_per_rev = Int(x, key);
      else if (field == "rtol") f.integrator.rtol = Number(x, key);
      else if (field == "atol_position") f.integrator.atol_position = Quantity(x, key, "length");
      else if (field == "atol_velocity") f.integrator.atol_velocity = Number(x, key);
      else if (field == "max_step_revs") f.integrator.max_step_revs = Number(x, key);
      else if (field == "max_steps_per_rev") f.integrator.max_steps_per_rev = Int(x, key);
      else if (field == "max_events_per_rev") f.integrator.max_events_per_rev = Int(x, key);
      else if (field == "closed_form") f.integrator.closed_form = Bool(x, key);
      else if (field == "smooth_marks_revs") f.smooth_marks_revs = Int(x, key);
      else if (field == "sensitivity_limit") f.sensitivity_limit = Number(x, key);
      else Fail(x, key, "unknown setting");
    }
  }
  void Binning(const toml::value& v) {
    for (const auto& [field, x] : Table(v, "binning")) {
      const std::string key = "binning." + field;
      if (field == "speed_smoothing_revs") c_->speed_smoothing_revs = Int(x, key);
      else if (field == "min_revs_per_bin") c_->min_revs_per_bin = Int(x, key);
      else Fail(x, key, "unknown setting");
    }
  }
  void Solver(const toml::value& v) {
    SolverSettings& s = c_->solver;
    for (const auto& [field, x] : Table(v, "solver")) {
      const std::string key = "solver." + field;
      if (field == "max_iterations") s.max_iterations = Int(x, key);
      else if (field == "function_tolerance") s.function_tolerance = Number(x, key);
      else if (field == "gradient_tolerance") s.gradient_tolerance = Number(x, key);
      else if (field == "parameter_tolerance") s.parameter_tolerance = Number(x, key);
      else if (field == "initial_trust_region_radius") s.initial_trust_region_radius = Number(x, key);
      else if (field == "bounds_line_search") s.bounds_line_search = Bool(x, key);
      else Fail(x, key, "unknown setting");
    }
  }
  void Uncertainty(const toml::value& v) {
    UncertaintySettings& u = c_->uncertainty;
    for (const auto& [field, x] : Table(v, "uncertainty")) {
      const std::string key = "uncertainty." + field;
      if (field == "scale_by_residual") u.scale_by_residual = Bool(x, key);
      else if (field == "max_relative_stderr") u.max_relative_stderr = Number(x, key);
      else if (field == "null_space_tolerance") u.null_space_tolerance = Number(x, key);
      else if (field == "null_space_share") u.null_space_share = Number(x, key);
      else if (field == "bound_tolerance") u.bound_tolerance = Number(x, key);
      else Fail(x, key, "unknown setting");
    }
  }

  std::string name_;
  FitConfig* c_;
};

bool ParseStream(std::istream& is, const std::string& name, FitConfig* config, std::string* error) {
  FitConfig c = DefaultFitConfig();
  c.source = name;
  try {
    const toml::value root = toml::parse(is, name);
    Reader(name, &c).Read(root);
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  *config = std::move(c);
  return true;
}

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

bool ParseFitConfig(const std::string& text, const std::string& name, FitConfig* config,
                    std::string* error) {
  std::istringstream is(text);
  return ParseStream(is, name, config, error);
}

bool LoadFitConfig(const std::string& path, FitConfig* config, std::string* error) {
  namespace fs = std::filesystem;
  std::ifstream is(path, std::ios::binary);
  if (!is) {
    *error = path + ": cannot open the fit configuration";
    return false;
  }
  if (!ParseStream(is, path, config, error)) return false;
  // Data paths are relative to the config file.
  const fs::path dir = fs::path(path).parent_path();
  for (std::string& d : config->data) {
    if (fs::path(d).is_relative()) d = (dir / d).lexically_normal().string();
  }
  return true;
}

bool ApplyOverrides(const FitOverrides& o, FitConfig* c, std::string* error) {
  if (!o.data.empty()) c->data = o.data;
  if (!o.laws.empty()) {
    c->laws.clear();
    for (const std::string& s : SplitList(o.laws)) {
      ContactLaw law;
      if (!ParseLaw(s, &law)) {
        *error = "--laws: unknown law '" + s + "' (piecewise, rebound, hunt-crossley)";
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
  // k first, so that Kc=2000k refers to a k set on the same command line.
  std::vector<std::string> sets;
  for (const std::string& s : o.sets) {
    if (s.rfind("k=", 0) == 0) sets.insert(sets.begin(), s); else sets.push_back(s);
  }
  for (const std::string& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos) {
      *error = "--set '" + s + "': expected NAME=VALUE (or NAME.lower=VALUE, NAME.upper=VALUE)";
      return false;
    }
    std::string name = s.substr(0, eq), field = "value";
    const std::string text = s.substr(eq + 1);
    if (const auto dot = name.find('.'); dot != std::string::npos) {
      field = name.substr(dot + 1);
      name = name.substr(0, dot);
    }
    if (name == "rebound_friction") {
      if (text != "0" && text != "1" && text != "true" && text != "false") {
        *error = "--set '" + s + "': rebound_friction takes true/false";
        return false;
      }
      c->rebound_friction = text == "1" || text == "true";
      continue;
    }
    if (!Known(name)) {
      *error = "--set '" + s + "': unknown parameter '" + name +
               "' (names: m c k e beta db d Rs Kc mu nu Kh hc_alpha)";
      return false;
    }
    if (field != "value" && field != "lower" && field != "upper") {
      *error = "--set '" + s + "': unknown field '" + field + "' (value, lower, upper)";
      return false;
    }
    const auto kit = c->parameters.find("k");
    const double k = kit != c->parameters.end() && kit->second.value ? *kit->second.value : Model{}.k;
    double v;
    std::string why;
    if (!ParseParameterValue(name, text, k, &v, &why)) {
      *error = "--set '" + s + "': " + why;
      return false;
    }
    ParameterSetting& p = c->parameters[name];
    if (field == "value") {
      p.value = v;
      p.value_given = true;
    } else if (field == "lower") {
      p.lower = v;
    } else {
      p.upper = v;
    }
  }
  return true;
}

}  // namespace rubid
